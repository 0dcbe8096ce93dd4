"""Default friction parameters (paper Eq. 11-32, Appendix B; engine-data.md sections 3-4).

Every constant of the friction sub-models as a :class:`Parameter`, SI value,
keyed by a dotted name.  Grades: P stated in the paper (Appendix B or the
text), D engineering default of the project's data sheet (reason in
``source``), L wider literature (source named), derived computed from others.
The module-level constants in the component modules repeat these values as
keyword defaults; a unit test keeps the two in step.
"""
from __future__ import annotations

import math

from engine_model.core.parameters import (
    Parameter,
    parameter_table,
    table_value,
    table_values,
)

_PAPER = "paper Appendix B"
_SHEET = "engine-data.md section 3"
_INF = math.inf


def _p(name, value, unit, bounds, meaning, grade, source):
    return name, Parameter(value=value, unit=unit, bounds=bounds, meaning=meaning,
                           grade=grade, source=source, name=name)


_BORE = 0.140
_STROKE = 0.180

_ENTRIES = [
    # engine geometry needed here (duplicated from the engine data; P)
    _p("geometry.bore", _BORE, "m", (0.05, 0.5), "cylinder bore D", "P", "paper, engine data"),
    _p("geometry.stroke", _STROKE, "m", (0.05, 0.5), "piston stroke S", "P", "paper, engine data"),
    _p("geometry.crank_radius", 0.5 * _STROKE, "m", (0.025, 0.25), "crank radius r = S/2", "P",
       _PAPER),
    _p("geometry.swept_volume", 0.25 * math.pi * _BORE**2 * _STROKE, "m^3", (1e-4, 0.1),
       "swept volume per cylinder V_d = A_pist 2 r", "derived", "pi/4 D^2 S"),

    # oil, Eq. 12
    _p("oil.vogel.C", 0.0246e-3, "Pa s", (1e-7, 1e-3), "Vogel constant C_oil (SAE 30)", "P",
       _PAPER),
    _p("oil.vogel.theta1", 1432.3, "K", (100.0, 5000.0),
       "Vogel constant Theta1 (a temperature difference)", "P", _PAPER),
    _p("oil.vogel.theta2", 132.9, "K", (0.0, 273.15),
       "Vogel constant Theta2; singular temperature is 273.15 K - Theta2", "P", _PAPER),
    _p("oil.temperature", 363.15, "K", (253.15, 433.15), "cycle-mean oil temperature (90 degC)",
       "P", _PAPER),

    # piston rings, Eq. 11-15
    _p("rings.compression.count", 3, "1", (0, 5), "number of compression rings", "P", _PAPER),
    _p("rings.oil.count", 2, "1", (0, 3), "number of oil rings", "P", _PAPER),
    _p("rings.compression.width", 3.5e-3, "m", (1e-3, 1e-2), "compression ring face width w_c",
       "P", _PAPER),
    _p("rings.oil.width", 6.0e-3, "m", (1e-3, 1.5e-2), "oil ring face width w_o", "P", _PAPER),
    _p("rings.compression.elastic_pressure", 0.17e6, "Pa", (0.05e6, 0.5e6),
       "elastic contact pressure of a compression ring", "D",
       _SHEET + ": 0.15-0.20 MPa typical, mid value"),
    _p("rings.oil.elastic_pressure", 1.2e6, "Pa", (0.3e6, 3.0e6),
       "contact pressure of an oil ring with expander", "D",
       _SHEET + ": 1.0-1.5 MPa typical, mid value"),
    _p("rings.compression.gas_factors", (1.0, 0.25, 0.05), "1", (0.0, 1.0),
       "fraction of p_cyl behind compression rings 1, 2, 3", "D",
       _SHEET + ": inter-ring pressures fall along the pack"),
    _p("rings.oil.gas_factor", 0.0, "1", (0.0, 1.0), "fraction of p_cyl behind the oil rings", "D",
       _SHEET + ": oil rings are vented"),
    _p("rings.active_length", math.pi * _BORE, "m", (0.1, 2.0),
       "active ring length L_ring = pi D", "derived", _SHEET + ": the bore circumference"),
    _p("rings.stribeck.C", 4.8, "1", (0.1, 50.0), "coefficient C of Eq. 13a", "D",
       _SHEET + ": Rezeka-Henein form inherited by Taraza's model"),
    _p("rings.stribeck.m", 0.5, "1", (0.1, 1.0), "exponent m of Eq. 13a", "D",
       _SHEET + ": Rezeka-Henein form"),
    _p("rings.stribeck.f0", 0.28, "1", (0.01, 1.0), "boundary friction coefficient f0, Eq. 13b",
       "P", "paper text after Eq. 13b (cast iron)"),
    _p("rings.stribeck.s_cr", 1e-5, "1", (1e-8, 1e-3), "critical duty parameter s_cr, Eq. 13",
       "P", "paper text after Eq. 13b (cast iron)"),
    _p("rings.stribeck.blend", 0.03, "1", (1e-3, 0.5),
       "width of the 13a/13b blend as a fraction of s_cr", "D",
       "numerical: removes the kink at s_cr, exact to 1e-8 outside +-0.3 s_cr"),
    _p("rings.velocity_smoothing", 0.05, "m/s", (1e-4, 1.0),
       "rounding width of |u_pist| and sign(u_pist)", "D",
       "numerical: about 0.2 deg CA at 1180 rpm around each dead centre"),
    _p("rings.film.h_min", 0.2e-6, "m", (0.0, 2e-6),
       "squeeze-film floor of Eq. 15 at the dead centres", "D",
       "paper says h_oil > 0 there without a value; 0.1-0.3 um typical"),
    _p("rings.film.h_smoothing", 0.05e-6, "m", (1e-9, 1e-6), "rounding of the film floor", "D",
       "numerical"),

    # skirt, Eq. 16-17
    _p("skirt.C_ps", 4.8, "1", (0.1, 50.0), "skirt coefficient C_ps, Eq. 16", "D",
       _SHEET + ": start value; calibrate to 15-30 % of piston-assembly friction"),
    _p("skirt.length", 0.1525, "m", (0.02, 0.5), "piston skirt length L_ps", "P", _PAPER),
    _p("skirt.velocity_smoothing", 0.05, "m/s", (1e-4, 1.0),
       "regularisation of sign(u) sqrt|u| in Eq. 16", "D", "numerical"),
    _p("skirt.force_smoothing", 1.0, "N", (1e-3, 100.0),
       "regularisation of sqrt|F_thr| in Eq. 16-17", "D",
       "numerical: error < 1 sqrt(N) where F_thr changes sign"),

    # bearings, Eq. 19-21
    _p("bearings.main.radius", 57.5e-3, "m", (0.01, 0.2), "main bearing radius R_jb", "P", _PAPER),
    _p("bearings.main.clearance", 0.135e-3, "m", (1e-5, 1e-3), "main bearing radial clearance c_jb",
       "P", _PAPER),
    _p("bearings.main.length", 52e-3, "m", (0.01, 0.2), "main bearing length L_jb", "P", _PAPER),
    _p("bearings.big_end.radius", 49.8e-3, "m", (0.01, 0.2), "big-end bearing radius R_cr", "P",
       _PAPER),
    _p("bearings.big_end.clearance", 0.135e-3, "m", (1e-5, 1e-3),
       "big-end bearing radial clearance c_cr", "P", _PAPER),
    _p("bearings.big_end.length", 62.0e-3, "m", (0.01, 0.2), "big-end bearing length L_cr", "P",
       _PAPER),
    _p("bearings.omega_smoothing", 1.0, "rad/s", (1e-3, 20.0),
       "omega floor in the load number and width of sign(omega)", "D",
       "numerical: keeps Eq. 20 finite at standstill, 3e-5 effect at 1000 rpm"),

    # valve train, Eq. 22-24
    _p("valves.per_cylinder", 2, "1", (1, 4), "valves (cams) per cylinder", "D",
       "engine-data.md section 2: 1 inlet + 1 exhaust"),
    _p("valves.spring.preload", 360.0, "N", (0.0, 2000.0), "valve spring preload F_o", "P", _PAPER),
    _p("valves.spring.stiffness", 25000.0, "N/m", (1e3, 2e5), "valve spring stiffness K_s", "P",
       _PAPER),
    _p("valves.spring.lift_factor", 0.5, "1", (0.0, 1.0),
       "factor on K_s L_valve in Eq. 23 (printed as L_valve/2)", "P", "paper Eq. 23 as printed"),
    _p("valves.max_lift", 12.5e-3, "m", (1e-3, 3e-2), "maximum valve lift", "P", _PAPER),
    _p("valves.arm_ratio", 1.0, "1", (0.5, 3.0), "rocker arm ratio A_R", "P", _PAPER),
    _p("valves.reduced_mass", 0.4, "kg", (0.05, 3.0), "reduced valve-train mass m_cam, Eq. 23",
       "D", _SHEET),
    _p("valves.cam.width", 33e-3, "m", (5e-3, 0.1), "cam width L_cam", "P", _PAPER),
    _p("valves.cam.base_radius", 22e-3, "m", (5e-3, 0.1),
       "cam base-circle radius R_cam (Eq. 24)", "D", _SHEET + ": cam base circle 22 mm"),
    _p("valves.cam.min_curvature_radius", 3e-3, "m", (1e-4, 0.05),
       "floor of the cam radius of curvature at the contact", "D",
       "numerical guard: lift profiles not made for a flat tappet give negative nose radii"),
    _p("valves.cam.curvature_smoothing", 0.5e-3, "m", (1e-5, 0.01), "rounding of that floor", "D",
       "numerical"),
    _p("valves.boundary_coefficient", 0.11, "1", (0.01, 0.5), "coefficient of Eq. 22a", "P",
       "paper Eq. 22a"),
    _p("valves.roughness", 0.4e-6, "m", (0.01e-6, 5e-6),
       "composite surface roughness sigma (xi = h_min/sigma)", "D", _SHEET),
    _p("valves.material.youngs_modulus", 210e9, "Pa", (50e9, 400e9),
       "Young's modulus of cam and tappet (steel)", "D", "steel handbook value"),
    _p("valves.material.poisson_ratio", 0.3, "1", (0.1, 0.5), "Poisson ratio of cam and tappet",
       "D", "steel handbook value"),
    _p("valves.oil.pressure_viscosity", 2e-8, "1/Pa", (0.5e-8, 4e-8),
       "pressure-viscosity coefficient alpha_p of the oil", "L",
       "Hamrock, Fundamentals of Fluid Film Lubrication (1994): mineral oils 1-3e-8 1/Pa"),
    _p("valves.xi_blend", 0.02, "1", (1e-3, 0.2),
       "width of the smooth join of Eq. 22a/22b at xi = 1", "D", "numerical"),
    _p("valves.velocity_smoothing", 0.01, "m/s", (1e-5, 0.5),
       "regularisation of |u_e| and sign(u_s)", "D", "numerical"),
    _p("valves.force_smoothing", 10.0, "N", (1e-2, 100.0),
       "rounding of the contact-force positive part", "D", "numerical"),

    # auxiliaries, Eq. 25
    _p("aux.water_pump.torque", 22.0, "N m", (0.0, 200.0),
       "water-pump torque at the reference speed (scales with N^2)", "D", _SHEET),
    _p("aux.water_pump.speed", 1500.0 * 2.0 * math.pi / 60.0, "rad/s", (10.0, 1000.0),
       "reference speed of the water-pump torque (1500 rpm)", "D", _SHEET),
    _p("aux.oil_pump.torque", 8.0, "N m", (0.0, 100.0), "oil-pump torque (constant)", "D",
       _SHEET + ": 4 bar, 100 cm^3/rev, efficiency 0.8"),
    _p("aux.fuel_pump.torque", 2.0, "N m", (0.0, 50.0), "low-pressure fuel-pump torque", "D",
       _SHEET),
    _p("aux.injection.torque", 16.0, "N m", (0.0, 200.0),
       "injection-pump torque spike per cylinder (at the crank)", "D", _SHEET),
    _p("aux.injection.duration", math.radians(12.0), "rad", (math.radians(1.0), math.radians(60.0)),
       "crank-angle duration of the injection spike", "D", _SHEET + ": 10-15 deg CA"),
    _p("aux.injection.start", math.radians(-10.0), "rad", (math.radians(-60.0), math.radians(30.0)),
       "start of the spike relative to the cylinder's firing TDC (when no fuel model supplies it)",
       "D", "typical static injection timing of a pump-line-nozzle heavy-duty diesel"),
    _p("aux.injection.edge", math.radians(1.0), "rad", (math.radians(0.05), math.radians(5.0)),
       "rise/fall width of the smooth spike", "D", "numerical"),
    _p("aux.omega_smoothing", 1.0, "rad/s", (1e-3, 20.0),
       "width of sign(omega) on the constant auxiliary torques", "D", "numerical"),

    # Chen-Flynn, Eq. 30
    _p("chen_flynn.alpha", 0.111e5, "Pa", (0.0, 1e6), "constant alpha of Eq. 30 (0.111 bar)", "P",
       _PAPER + "; unit per engine-data.md section 4"),
    _p("chen_flynn.beta", 0.004, "1", (0.0, 0.1), "coefficient beta of Eq. 30 (bar per bar)", "P",
       _PAPER + "; unit per engine-data.md section 4"),
    _p("chen_flynn.gamma", 0.1136e5, "Pa s/m", (0.0, 1e6),
       "coefficient gamma of Eq. 30 (0.1136 bar per m/s)", "P",
       _PAPER + "; unit per engine-data.md section 4"),
]

#: name -> Parameter
FRICTION_DEFAULTS: dict[str, Parameter] = parameter_table(_ENTRIES, "friction")


def value(name: str):
    """The default value of parameter ``name`` (SI)."""
    return table_value(FRICTION_DEFAULTS, name, "friction")


def values(overrides=None) -> dict:
    """name -> value for all friction parameters, with ``overrides`` checked and applied."""
    return table_values(FRICTION_DEFAULTS, overrides, "friction")
