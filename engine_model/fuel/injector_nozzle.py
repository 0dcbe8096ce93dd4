"""The injector: needle on its spring, seat and lift stop, and the flow through the holes."""
from __future__ import annotations

import math

import casadi as ca

from engine_model.core.component import Component
from engine_model.core.connectors import RealInput
from engine_model.core.smooth import positive_part
from engine_model.fuel import properties as fuel
from engine_model.fuel.contact import contact_force
from engine_model.fuel.hydraulics import HydraulicPort, orifice_flow
from engine_model.fuel.parameters import PREFIX, declare_as, declare_fuel


class InjectorNozzle(Component):
    """Multi-hole nozzle with a spring-loaded needle (lift y, speed v, mass m).

    Flow: the needle seat passage A_1 = pi d_s y+ sin(alpha) and the n holes
    A_2 = n pi d_h^2 / 4 in series (same discharge coefficient cd):

        A = A_1 A_2 / sqrt(A_1^2 + A_2^2),   mdot = cd A sqrt(2 rho (p - p_cyl))
        p_sac = p_cyl + (p - p_cyl) A_1^2 / (A_1^2 + A_2^2)   (continuity seat -> holes)

    Needle (guide area A_g, seat area A_s):

        m dv/dt = p (A_g - A_s) + p_sac A_s - F_0 - k y - c v + F_seat - F_stop
        F_0 = p_open (A_g - A_s)

    so the needle lifts when the pressure on its differential area reaches the opening
    pressure p_open (``injection.nozzle.opening_pressure``, set against atmosphere as on
    a nozzle tester; into the cylinder's gas it opens slightly earlier); once open, the
    sac pressure acts on the whole needle and it closes at a lower pressure.  Seat and
    lift stop are smooth penalty contacts (:func:`.contact.contact_force`).  Lifting,
    the needle gives the nozzle chamber A_g y (``inlet.dV``).

    The gas pressure p_cyl is the parameter ``p_cyl`` or, with ``use_input``, the signal
    input ``cylinder_pressure`` (the engine's cylinder).  Accumulator ``injected``: the
    fuel injected since the start.
    """

    def __init__(self, name, params=None, use_input=False, damping=10.0,
                 contact_stiffness=1e8, contact_smooth=1e-7, dp_smooth=1e5):
        super().__init__(name)
        self.use_input = use_input
        declare_fuel(self, params)
        declare_as(self, params, {
            "n": "injection.nozzle.holes", "d_h": "injection.nozzle.hole_diameter",
            "p_open": "injection.nozzle.opening_pressure",
            "cd": PREFIX + "nozzle.discharge_coefficient",
            "d_g": PREFIX + "needle.guide_diameter", "d_s": PREFIX + "needle.seat_diameter",
            "alpha": PREFIX + "needle.seat_half_angle", "y_max": PREFIX + "needle.max_lift",
            "m": PREFIX + "needle.mass", "k": PREFIX + "needle.spring_stiffness"})
        if use_input:
            self.cylinder_pressure = self.port(RealInput("cylinder_pressure", "Pa", nominal=5e6))
        else:
            declare_as(self, params, {"p_cyl": PREFIX + "nozzle.cylinder_pressure"})
        self.parameter("c", damping, "N s/m", (0.0, 1e4),
                       "viscous damping of the needle in the fuel", "D",
                       "not published: about 0.2 of critical with the spring")
        self.parameter("k_c", contact_stiffness, "N/m", (1e5, 1e11),
                       "stiffness of the seat and stop contacts", "D",
                       "numerical: penetration 1.5 um under the preload")
        self.parameter("eps", contact_smooth, "m", (1e-10, 1e-5),
                       "smoothing width of the contacts and of the seat passage", "D",
                       "numerical: 0.1 um")
        self.parameter("dp_smooth", dp_smooth, "Pa", (1.0, 1e7),
                       "pressure difference below which the nozzle flow is linear", "D",
                       "numerical: 1 bar")
        self.state("y", 0.0, "m", nominal=1e-4, meaning="needle lift")
        self.state("v", 0.0, "m/s", nominal=1.0, meaning="needle speed")
        self.state("injected", 0.0, "kg", nominal=1e-4, accumulator=True,
                   meaning="fuel injected since the start")
        self.variable("rate", "kg/s", "injection rate", nominal=0.05)
        self.variable("area", "m^2", "effective flow area of seat and holes", nominal=1e-7)
        self.variable("p_sac", "Pa", "pressure below the needle seat", nominal=1e7)
        self.inlet = self.port(HydraulicPort("inlet"))

    def equations(self, s, eq):
        p_cyl = s.cylinder_pressure.value if self.use_input else s.p_cyl
        a_g = math.pi / 4.0 * s.d_g ** 2
        a_s = math.pi / 4.0 * s.d_s ** 2
        a_1 = math.pi * s.d_s * positive_part(s.y, s.eps) * ca.sin(s.alpha)
        a_2 = s.n * math.pi / 4.0 * s.d_h ** 2
        share = a_1 * a_1 / (a_1 * a_1 + a_2 * a_2)
        eq.define(s.area, a_1 * a_2 / (a_1 * a_1 + a_2 * a_2) ** 0.5)
        eq.define(s.p_sac, p_cyl + (s.inlet.p - p_cyl) * share)
        rho = fuel.density(s.inlet.p, s.rho0, s.K0, s.K1)
        eq.define(s.rate, orifice_flow(s.cd, s.area, rho, s.inlet.p - p_cyl, s.dp_smooth))
        c_c = 2.0 * (s.k_c * s.m) ** 0.5  # critically damped contacts: no bounce
        seat = contact_force(-s.y, -s.v, s.k_c, c_c, s.eps)
        stop = contact_force(s.y - s.y_max, s.v, s.k_c, c_c, s.eps)
        preload = s.p_open * (a_g - a_s)
        force = (s.inlet.p * (a_g - a_s) + s.p_sac * a_s - preload - s.k * s.y - s.c * s.v
                 + seat - stop)
        eq.der(s.y, s.v)
        eq.der(s.v, force / s.m)
        eq.der(s.injected, s.rate)
        eq.define(s.inlet.mdot, s.rate)
        eq.define(s.inlet.dV, -a_g * s.y)
