"""Fuel system: the fuel pump (components only)."""

#: fuel systems an engine can use (``ModelOptions.fuel_system``): the pump's steady delivery
#: map (rack, speed -> fuel per cycle)
FUEL_SYSTEMS = ("map",)
#: fuel systems named by the paper that are not built yet, with the reason given to the user
FUEL_SYSTEMS_NOT_BUILT = {"detailed": "the pump-line-nozzle model (paper section 'Fuel pump "
                                      "operation') is not built yet; use 'map'"}
