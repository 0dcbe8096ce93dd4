"""Where the fuel-system components find their parameters: the engine parameter set.

Each component declares the engine-file parameters it uses under short local names
(``K0``, ``plunger_diameter``...), keeping the unit, bounds, meaning, grade and source
of the packaged file (``[fuel_pump] detailed.*``) or of a loaded ``params`` set.
"""
from __future__ import annotations

from engine_model.parameters.declare import lookup

PREFIX = "fuel_pump.detailed."

#: local name -> engine-file name of the fuel's properties, declared by every component
#: that converts between mass and pressure
FUEL_PROPERTIES = {
    "rho0": "injection.fuel_density",
    "K0": PREFIX + "fuel.bulk_modulus",
    "K1": PREFIX + "fuel.bulk_modulus_slope",
}


def declare_as(component, params, mapping):
    """Declare {local: engine-file name} on ``component``; returns the mapping."""
    for local, name in mapping.items():
        component.parameter(local, lookup(params, name), "")
    return mapping


def declare_fuel(component, params, cavitation=False):
    """Declare the fuel's properties (and, for volumes, the cavitation floor)."""
    declare_as(component, params, FUEL_PROPERTIES)
    if cavitation:
        component.parameter("p_vapour", 0.0, "Pa", (0.0, 1e5),
                            "pressure below which the fuel cavitates", "D",
                            "n-dodecane's vapour pressure is about 0.002 bar at 25 degC: "
                            "taken as zero")
        component.parameter("cavitation_width", 1e5, "Pa", (1.0, 1e6),
                            "smoothing width of the cavitation floor", "D", "numerical: 1 bar")
    return FUEL_PROPERTIES


def detailed(params, key):
    """The SI value of ``fuel_pump.detailed.<key>`` (from ``params`` or the packaged file)."""
    return lookup(params, PREFIX + key).value
