"""Cylinder and crank geometry and masses, with their grades (engine-data.md section 2).

These are the numbers the slider-crank equations (paper Eq. 3-4b, 27a, 28)
need.  The bore and stroke are the paper's; the rest are engineering defaults
the data sheet proposes, to be confirmed or calibrated.
"""
from __future__ import annotations

from engine_model.core.parameters import Parameter

_SHEET2 = "engine-data.md section 2"


def _p(name, value, unit, bounds, meaning, grade, source):
    return name, Parameter(value, unit, bounds, meaning, grade, source, name=name)


GEOMETRY_DEFAULTS: dict[str, Parameter] = dict([
    _p("geometry.bore", 0.140, "m", (0.05, 0.5), "cylinder bore", "P", "paper Table 1"),
    _p("geometry.crank_radius", 0.090, "m", (0.02, 0.3), "crank radius (half the stroke)", "P",
       "paper Table 1 (stroke 180 mm) and Appendix B"),
    _p("geometry.rod_length", 0.340, "m", (0.05, 1.5), "connecting rod length (centre to centre)",
       "D", _SHEET2 + ": heavy-duty L/S about 1.9"),
    _p("geometry.compression_ratio", 17.7, "1", (1.5, 30.0), "geometric compression ratio", "D",
       _SHEET2 + ": unconfirmed; 16-17.5 typical"),
    _p("masses.piston", 5.0, "kg", (0.1, 100.0), "piston assembly mass (piston, pin, rings)",
       "D", _SHEET2),
    _p("masses.rod", 5.0, "kg", (0.1, 100.0), "connecting rod mass", "D", _SHEET2),
    _p("masses.rod_reciprocating", 1.5, "kg", (0.0, 100.0),
       "lumped rod mass reciprocating with the piston", "D", _SHEET2 + ": one-third rule"),
    _p("masses.rod_cg_from_crankpin", 0.102, "m", (0.0, 1.5),
       "rod centre of gravity from the crank pin, x_rod", "D", _SHEET2 + ": 0.30 L"),
    _p("masses.rod_inertia", 0.09, "kg m^2", (0.0, 10.0),
       "rod moment of inertia about its centre of gravity", "D", _SHEET2),
    _p("masses.crank_unbalance", 6.0, "kg", (0.0, 100.0),
       "unbalanced crank mass at pin radius (bearing loads only)", "D", _SHEET2),
    _p("ambient.crankcase_pressure", 1.013e5, "Pa", (5e4, 2e5),
       "pressure under the piston (crankcase), p_atm of the gas force", "D",
       "paper: F_g = (p_g - p_atm) A_pist"),
])
