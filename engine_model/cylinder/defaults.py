"""Default cylinder parameters: combustion, injection, valves, heat transfer, turbulence, walls.

Every constant of the cylinder sub-models as a :class:`Parameter` (SI value),
keyed by a dotted name.  Grades: P stated in the paper, L wider literature
(source named), D engineering default chosen here (reason in ``source``),
derived computed from others.  The keyword defaults of the functions in this
package repeat some of these values; a unit test keeps the two in step.

Crank angles are absolute angles of the cylinder's own cycle with firing TDC at
0 rad (see :mod:`engine_model.cylinder.valves`).

Whitehouse-Way constants (grade D, to be calibrated at steady state as the
paper's authors did): K, K' and act were chosen with a closed-cycle check
(IVC to EVO at 1200 rpm, 2 bar and 340 K at IVC, compression ratio 17.7, 150 mg
injected from 12 deg BTDC over 25 deg CA, adiabatic, constant gamma = 1.35).
Compression gives about 840 K and 65 bar at the start of injection; with the
values below the burn rate reaches a quarter of the mean injection rate 6.4 deg CA
after the start of injection (6.1 at 1000 rpm, 6.8 at 1500 rpm; engine-data.md
expects 6-9 deg CA, and heat loss, absent from the check, lengthens it), 10 / 50 /
90 % burnt at -1 / 11 / 27 deg ATDC.  K' sets an e-folding reaction time of
1.0 ms at 840 K and 13.7 bar of oxygen, falling to 7 us at 1500 K:
ignition is kinetically delayed, the main burn mixing controlled -- the
behaviour Whitehouse and Way built the model for.
"""
from __future__ import annotations

import math

from engine_model.core.parameters import (
    Parameter,
    parameter_table,
    table_value,
    table_values,
)
from engine_model.cylinder import combustion

_PAPER = "paper, general process description"
_SHEET2 = "engine-data.md section 2"
_SHEET5 = "engine-data.md section 5"
_INF = math.inf
_DEG = math.pi / 180.0


def _p(name, value, unit, bounds, meaning, grade, source):
    return name, Parameter(value=value, unit=unit, bounds=bounds, meaning=meaning,
                           grade=grade, source=source, name=name)


# reference spray conditions for K = K_ref (SMD_ref / SMD)^2.5 (full load, start of injection)
_DP_REF = 50.0e6
_RHO_AIR_REF = 27.0
_FUEL_DENSITY = 750.0
_MASS_FULL_LOAD = 1.9e-4
_SMD_REF = combustion.sauter_mean_diameter(_DP_REF, _RHO_AIR_REF, _MASS_FULL_LOAD / _FUEL_DENSITY)

_BORE = 0.140
_CAST_IRON = "cast iron; " + _SHEET5
_ALUMINIUM = "aluminium alloy; " + _SHEET5


def _wall(part, thickness, k, rho, c, h_out, t_out, material, cooling_source):
    return [
        _p(f"wall.{part}.thickness", thickness, "m", (1e-3, 0.05), f"{part} wall thickness", "D",
           material),
        _p(f"wall.{part}.conductivity", k, "W/(m K)", (5.0, 400.0),
           f"{part} thermal conductivity", "D", material),
        _p(f"wall.{part}.density", rho, "kg/m^3", (1000.0, 10000.0), f"{part} density", "D",
           material),
        _p(f"wall.{part}.heat_capacity", c, "J/(kg K)", (200.0, 1500.0),
           f"{part} specific heat capacity", "D", material),
        _p(f"wall.{part}.h_out", h_out, "W/(m^2 K)", (100.0, 3.0e4),
           f"heat transfer coefficient, {part} outer surface to coolant", "D", cooling_source),
        _p(f"wall.{part}.t_out", t_out, "K", (273.15, 500.0),
           f"coolant temperature on the {part}'s outer side", "D", cooling_source),
        _p(f"wall.{part}.n_nodes", 6, "1", (2, 200), f"finite-volume nodes across the {part} wall",
           "D", "numerical: 5 equal cells resolve the 3.6-6.6 s wall time constants; "
                "in-cycle swings need grading"),
        _p(f"wall.{part}.grading", 1.0, "1", (0.2, 5.0),
           f"geometric mesh grading of the {part} (ratio of successive cells, gas side first)",
           "D", "numerical: uniform mesh"),
    ]


_COOLANT = _SHEET5 + ": coolant 353 K, h 3000-5000 W/(m^2 K); 4000 mid value"
_OIL = ("D: oil splash/jet under the crown; oil near the crown runs hotter than the 363 K "
        "sump mean, about 400 K; h 1500-3000 W/(m^2 K) for jet/splash cooling, 2000 mid value")

_ENTRIES = [
    # ---------------- Whitehouse-Way heat release -------------------------------------------
    _p("combustion.K", 1.0, "rad^-1 bar^-0.4", (1e-3, 1e3),
       "preparation constant K_ref at SMD_ref (unit holds for m = 0.4: rad^-1 bar^-m)", "D",
       "closed-cycle check (module docstring): preparation time 1/(K p_O2^m) of about 20 deg "
       "CA at TDC, 10-90 % burn in 28 deg CA; = 0.0175 per deg CA; calibrate [P]"),
    _p("combustion.K_prime", 3.0e9, "rpm K^0.5 bar^-1 rad^-1", (1e5, 1e13),
       "reaction constant K' of R = K' p_O2/(N sqrt T) exp(-act/T) m_r", "D",
       "closed-cycle check: ignition delay 6-7 deg CA at 1000-1500 rpm; = 5.2e7 per deg CA; "
       "calibrate [P]"),
    _p("combustion.act0", 1.0e4, "K", (2.0e3, 3.0e4), "activation temperature act0 (Eq. 1)", "L",
       _SHEET5 + ": act of order 1e4 K (Whitehouse & Way; Watson & Janota 1982)"),
    _p("combustion.x", 0.5, "1", (0.05, 0.95), "exponent x of the preparation rate", "L",
       _SHEET5 + ": x about 0.5 (Whitehouse & Way)"),
    _p("combustion.m", 0.4, "1", (0.0, 1.5), "oxygen partial-pressure exponent m", "L",
       _SHEET5 + ": m about 0.4 (Whitehouse & Way)"),
    _p("combustion.act_phi_exponent", 0.0, "1", (-5.0, 5.0), "exponent c of Eq. 1", "D",
       _SHEET5 + ": start with c = 0 until calibrated"),
    _p("combustion.phi_ref", 0.5, "1", (0.05, 1.5), "reference equivalence ratio Phi_0 of Eq. 1",
       "D", "full load: 190 mg fuel with about 6 g air per cycle (engine-data.md section 2)"),
    _p("combustion.phi_floor", 0.01, "1", (1e-4, 0.5), "smooth floor on Phi in Eq. 1", "D",
       "numerical guard for c < 0 when no fuel is injected"),
    _p("combustion.lhv", 42.5e6, "J/kg", (3.0e7, 5.0e7), "lower heating value of dodecane", "P",
       _PAPER),
    _p("combustion.mass_delta", 1.0e-9, "kg", (1e-15, 1e-6),
       "regularisation mass of m_i^(1-x), m_u^x", "D",
       "numerical: 1 ug, 5e-6 of a full-load injection; infinite slope of m_u^0.5 at 0"),
    _p("combustion.p_delta", 100.0, "Pa", (1e-3, 1e4), "regularisation pressure of p_O2^m", "D",
       "numerical: 1 mbar, far below any cylinder oxygen pressure"),
    _p("combustion.omega_floor", 1.0, "rad/s", (1e-3, 50.0),
       "smooth floor on omega in the per-angle reaction rate", "D",
       "numerical: per-angle rate is singular at standstill; the per-time form needs none"),

    # ---------------- injection and spray ---------------------------------------------------
    _p("injection.start", -12.0 * _DEG, "rad", (-60 * _DEG, 30 * _DEG),
       "start of injection (half height of the rising flank), from firing TDC", "D",
       "typical dynamic timing of a pump-line-nozzle heavy-duty engine, 10-15 deg BTDC"),
    _p("injection.duration", 25.0 * _DEG, "rad", (1 * _DEG, 90 * _DEG),
       "injection duration between half-height points", "D",
       "about 25 deg CA for 190 mg at full load with a jerk pump"),
    _p("injection.mass_full_load", _MASS_FULL_LOAD, "kg", (0.0, 1e-3),
       "fuel injected per cylinder and cycle at maximum torque", "derived",
       _SHEET2 + ": about 190 mg at 1520 N m, 1250 rpm"),
    _p("injection.flank_width", combustion.FLANK_WIDTH, "rad", (0.05 * _DEG, 10 * _DEG),
       "width of the rising and falling flanks (10-90 % in 2.2 widths)", "D",
       "pressure build-up and spill of a jerk pump, 10-90 % in 2.75 deg CA"),
    _p("injection.gate_width", 0.05, "1", (0.005, 0.3),
       "width of the periodic gate that removes the wrap copy of the pulse", "D",
       "numerical: gate error < 1e-15 within 60 deg CA of the pulse centre"),
    _p("injection.reset_width", 0.05, "1", (0.005, 0.3),
       "width of the reset of the in-cycle injected mass, 180 deg after the pulse", "D",
       "numerical: reset over about +-13 deg CA, well after combustion"),
    _p("injection.fuel_density", _FUEL_DENSITY, "kg/m^3", (600.0, 900.0),
       "liquid fuel density (n-dodecane)", "L", "n-dodecane about 750 kg/m^3 near 20 degC "
       "(standard property tables)"),
    _p("injection.nozzle.holes", 5, "1", (1, 12), "nozzle holes", "D", _SHEET2 + ": 4-5 holes"),
    _p("injection.nozzle.hole_diameter", 0.30e-3, "m", (0.1e-3, 1e-3), "nozzle hole diameter",
       "D", _SHEET2 + ": about 0.30 mm"),
    _p("injection.nozzle.opening_pressure", 200.0e5, "Pa", (50e5, 500e5),
       "nozzle opening pressure", "D", _SHEET2 + ": about 200 bar"),
    _p("injection.delta_p_ref", _DP_REF, "Pa", (1e6, 3e8),
       "reference injection pressure drop for SMD_ref", "D",
       "mean injection pressure of a pump-line-nozzle system at full load, 40-80 MPa"),
    _p("injection.rho_air_ref", _RHO_AIR_REF, "kg/m^3", (1.0, 100.0),
       "reference charge density at start of injection for SMD_ref", "derived",
       "closed-cycle check: 65 bar, 840 K"),
    _p("injection.smd_ref", _SMD_REF, "m", (1e-6, 2e-4),
       "reference Sauter mean diameter (Hiroyasu-Kadota at the reference conditions)", "derived",
       "sauter_mean_diameter(delta_p_ref, rho_air_ref, mass_full_load / fuel_density)"),
    _p("injection.delta_p_floor", 1.0e6, "Pa", (1e3, 1e7), "smooth floor on dp in the SMD", "D",
       "numerical guard for no delivery"),
    _p("injection.volume_floor", 1.0e-9, "m^3", (1e-13, 1e-7),
       "smooth floor on the fuel volume in the SMD", "D", "numerical guard: 1 mm^3"),

    # ---------------- valves --------------------------------------------------------------
    _p("valves.inlet.opens", 340.0 * _DEG, "rad", (0.0, 4 * math.pi),
       "inlet valve opening (IVO 20 deg BTDC of gas-exchange TDC at 360 deg)", "D",
       _SHEET2 + ": typical turbocharged heavy-duty timing"),
    _p("valves.inlet.closes", 580.0 * _DEG, "rad", (0.0, 8 * math.pi),
       "inlet valve closing (IVC 40 deg ABDC, BDC at 540 deg)", "D", _SHEET2),
    _p("valves.exhaust.opens", 130.0 * _DEG, "rad", (0.0, 4 * math.pi),
       "exhaust valve opening (EVO 50 deg BBDC, BDC at 180 deg)", "D", _SHEET2),
    _p("valves.exhaust.closes", 380.0 * _DEG, "rad", (0.0, 8 * math.pi),
       "exhaust valve closing (EVC 20 deg ATDC of gas-exchange TDC)", "D", _SHEET2),
    _p("valves.inlet.max_lift", 12.5e-3, "m", (1e-3, 0.03), "maximum inlet valve lift", "P",
       "paper Appendix B / " + _SHEET2),
    _p("valves.exhaust.max_lift", 12.5e-3, "m", (1e-3, 0.03), "maximum exhaust valve lift", "P",
       "paper Appendix B / " + _SHEET2),
    _p("valves.inlet.diameter", 0.050, "m", (0.01, 0.5 * _BORE), "inlet valve head diameter",
       "D", "0.36 of the 140 mm bore with one inlet and one exhaust valve"),
    _p("valves.exhaust.diameter", 0.045, "m", (0.01, 0.5 * _BORE),
       "exhaust valve head diameter", "D", "0.32 of the bore; exhaust valves run smaller"),
    _p("valves.inlet.port_diameter", 0.045, "m", (0.01, 0.5 * _BORE),
       "inlet port (throat) diameter", "D", "0.9 of the valve head diameter"),
    _p("valves.exhaust.port_diameter", 0.0405, "m", (0.01, 0.5 * _BORE),
       "exhaust port (throat) diameter", "D", "0.9 of the valve head diameter"),
    _p("valves.stem_diameter", 0.010, "m", (0.003, 0.02), "valve stem diameter", "D",
       "heavy-duty valves, 9-11 mm stems"),
    _p("valves.profile.beta", 1.5, "1", (0.1, 10.0), "fullness of the lift bump", "D",
       "area / (L_max x duration) = 0.53, near a cosine cam's 0.5, ramp-like flanks"),
    _p("valves.profile.edge", 0.1, "1", (0.01, 0.5), "edge regularisation of the lift bump", "D",
       "numerical: lift outside the window below 4e-13 of the maximum"),
    _p("valves.cd.low_lift", 0.70, "1", (0.3, 1.0), "discharge coefficient at low lift", "D",
       "attached flow regime, Heywood 1988 section 6.3"),
    _p("valves.cd.high_lift", 0.60, "1", (0.3, 1.0), "discharge coefficient at high lift", "D",
       "free-jet regime, Heywood 1988 section 6.3"),
    _p("valves.cd.ld_transition", 0.15, "1", (0.01, 0.5), "L/d of the Cd regime change", "D",
       "separation between L/d 0.1 and 0.2"),
    _p("valves.cd.ld_width", 0.04, "1", (0.005, 0.2), "width of the Cd regime change in L/d", "D",
       "smooth switch over about +-0.08 in L/d"),
    _p("valves.area.sharpness", 6, "1", (2, 20),
       "exponent n of the curtain/port smooth minimum", "D",
       "exact zero at zero lift; 11 % rounding at the crossover"),

    # ---------------- heat transfer (Annand, Eq. 2) ------------------------------------------
    _p("heat_transfer.a", 0.5, "1", (0.01, 5.0), "Annand convective constant a", "D",
       _SHEET5 + ": 0.1-0.8, calibrated (u from k-epsilon, not the mean piston speed)"),
    _p("heat_transfer.a_prime", 0.2, "1", (-1.0, 1.0), "Annand phase constant a'", "L",
       _SHEET5 + " (Annand & Ma 1970-71)"),
    _p("heat_transfer.b", 0.7, "1", (0.5, 0.9), "Reynolds exponent b", "L",
       _SHEET5 + " (Heywood 1988 ch. 12)"),
    _p("heat_transfer.c", 3.27e-8, "W/(m^2 K^4)", (0.0, 5.67e-8),
       "Annand radiation constant c (diesel)", "L", _SHEET5 + " (Heywood 1988 ch. 12)"),
    _p("heat_transfer.speed.mean_flow_weight", 0.0, "1", (0.0, 1.0),
       "weight of the mean-flow speed sqrt(2K) in the characteristic speed", "D",
       "u' = sqrt(2k/3) alone, as the paper's k-epsilon speed"),
    _p("heat_transfer.speed.piston_weight", 0.0, "1", (0.0, 2.0),
       "weight of the mean piston speed in the characteristic speed", "D",
       "u' = sqrt(2k/3) alone"),
    _p("heat_transfer.omega_floor", 1.0, "rad/s", (1e-3, 50.0), "smooth floor on omega in a'/omega",
       "D", "numerical guard at standstill"),

    # ---------------- turbulence (0-D K-k-epsilon) -------------------------------------------
    _p("turbulence.C1", 1.44, "1", (1.0, 2.0), "k-epsilon constant C1", "L",
       "Launder & Spalding 1974"),
    _p("turbulence.C2", 1.92, "1", (1.1, 2.5), "k-epsilon constant C2", "L",
       "Launder & Spalding 1974"),
    _p("turbulence.C_beta", 0.5, "1", (0.01, 5.0),
       "cascade constant of P = C_beta K sqrt(k) / L", "D",
       "Poulos & Heywood 1983 form; mean-flow decay time L/(C_beta sqrt k) of 20-45 ms "
       "for k = 10-50 m^2/s^2 and L = D/2, about one intake stroke; calibrate"),
    _p("turbulence.jet_fraction", 1.0, "1", (0.0, 1.0),
       "fraction of the jet kinetic energy fed into K", "L", "Poulos & Heywood 1983 take 1"),
    _p("turbulence.C_L", 1.0, "1", (0.0, 10.0),
       "length-scale limiter: relaxation of eps at C_L sqrt(k)/L when k^1.5/eps > L", "D",
       "keeps the integral scale within the chamber; u' at TDC about 0.9 S_p in a crude "
       "intake-compression run; 0 gives the plain Morel-Mansour equations"),
    _p("turbulence.limiter_width", 0.05, "1", (1e-3, 0.5),
       "softplus width of the limiter switch in ln(l/L)", "D",
       "numerical: limiter below 1e-10 of its rate once l < L/e"),
    _p("turbulence.length_limit_fraction", 0.5, "1", (0.05, 1.0),
       "length scale limit as a fraction of the bore", "D", "L = min(chamber height, D/2)"),
    _p("turbulence.length_smoothing", 1.0e-4, "m", (1e-6, 1e-2),
       "smoothing band of the length-scale minimum", "D", "numerical: 0.1 mm"),

    # ---------------- walls -----------------------------------------------------------------
    *_wall("liner", 0.010, 50.0, 7200.0, 460.0, 4000.0, 353.0, _CAST_IRON, _COOLANT),
    *_wall("head", 0.010, 50.0, 7200.0, 460.0, 4000.0, 353.0, _CAST_IRON, _COOLANT),
    *_wall("piston", 0.015, 150.0, 2700.0, 900.0, 2000.0, 400.0, _ALUMINIUM, _OIL),
]

#: name -> Parameter
CYLINDER_DEFAULTS: dict[str, Parameter] = parameter_table(_ENTRIES, "cylinder")


def value(name: str):
    """The default value of parameter ``name`` (SI)."""
    return table_value(CYLINDER_DEFAULTS, name, "cylinder")


def values(overrides=None) -> dict:
    """name -> value for all cylinder parameters, with ``overrides`` checked and applied."""
    return table_values(CYLINDER_DEFAULTS, overrides, "cylinder")
