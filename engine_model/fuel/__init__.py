"""Fuel system: the pump's delivery map, and the pump-line-nozzle injection system.

* :mod:`.fuel_pump` -- the steady delivery map (``fuel_system = "map"``);
* :mod:`.properties`, :mod:`.hydraulics`, :mod:`.contact`, :mod:`.cam` -- the fuel's
  compressibility, the hydraulic port and orifice law, seats and stops, the pump cam;
* :mod:`.jerk_pump`, :mod:`.delivery_valve`, :mod:`.pipe`, :mod:`.fuel_volume`,
  :mod:`.injector_nozzle`, :mod:`.pump_line_nozzle` -- the detailed system's components;
* :mod:`.injection` -- :func:`~.injection.simulate_injection`: the system on its own,
  cycle by cycle, with the figures of each injection.
"""

#: fuel systems an engine can use (``ModelOptions.fuel_system``): the pump's steady delivery
#: map (rack, speed -> fuel per cycle)
FUEL_SYSTEMS = ("map",)
#: fuel systems named by the paper that are not built yet, with the reason given to the user
FUEL_SYSTEMS_NOT_BUILT = {"detailed": "the pump-line-nozzle model (paper section 'Fuel pump "
                                      "operation') is built and runs on its own "
                                      "(engine_model.fuel.injection.simulate_injection) but "
                                      "is not coupled to the engine yet; use 'map'"}
