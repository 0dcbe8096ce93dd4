"""Fuel system: the pump's delivery map, and the pump-line-nozzle injection system.

* :mod:`.fuel_pump` -- the steady delivery map (``fuel_system = "map"``);
* :mod:`.properties`, :mod:`.hydraulics`, :mod:`.contact`, :mod:`.cam` -- the fuel's
  compressibility, the hydraulic port and orifice law, seats and stops, the pump cam;
* :mod:`.jerk_pump`, :mod:`.delivery_valve`, :mod:`.pipe`, :mod:`.fuel_volume`,
  :mod:`.injector_nozzle`, :mod:`.pump_line_nozzle` -- the detailed system's components;
* :mod:`.injection` -- :func:`~.injection.simulate_injection`: the system on its own,
  cycle by cycle, with the figures of each injection, and
  :class:`~.injection.InjectionSystems`, one system per cylinder integrated per injection
  beside the engine (``fuel_system = "detailed"``).
"""

#: fuel systems an engine can use (``ModelOptions.fuel_system``): the pump's steady delivery
#: map (rack, speed -> fuel per cycle), or the pump-line-nozzle system of each cylinder
#: integrated per injection beside the engine (:class:`.injection.InjectionSystems`)
FUEL_SYSTEMS = ("map", "detailed")
#: fuel systems named by the paper that are not built yet, with the reason given to the user
FUEL_SYSTEMS_NOT_BUILT = {}
