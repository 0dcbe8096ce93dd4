"""The delivery valve: a spring-loaded valve with a retraction collar between pump and line."""
from __future__ import annotations

import math

from engine_model.core.component import Component
from engine_model.core.smooth import positive_part
from engine_model.fuel import properties as fuel
from engine_model.fuel.contact import contact_force
from engine_model.fuel.hydraulics import HydraulicPort, orifice_flow
from engine_model.fuel.parameters import PREFIX, declare_as, declare_fuel


class DeliveryValve(Component):
    """Delivery valve of diameter d_v with a retraction collar, spring, seat and stop.

    Motion of the valve (lift x, speed v, mass m):

        m dv/dt = (p_in - p_out) A_v - F_0 - k x - c v + F_seat - F_stop

    with the seat at x = 0 and the stop at x_max as smooth penalty contacts
    (:func:`.contact.contact_force`) and a viscous damping c of the fuel around the
    valve.  The collar (a piston of the valve's diameter) stays in its guide over the
    retraction stroke x_r and passes fuel only above it:

        A = pi d_v (x - x_r)+,    mdot = cd A sqrt(2 rho |dp|) sign(dp)

    so on closing the collar cuts the line off and then, sinking the last x_r onto its
    seat, withdraws the retraction volume A_v x_r from the line: the residual line
    pressure falls and the injector closes sharply.  Moving, the valve gives the pump
    chamber A_v x and takes as much from the valve holder (``dV`` of the ports).
    ``inlet`` is the pump chamber, ``outlet`` the valve holder.
    """

    def __init__(self, name, params=None, damping=5.0, contact_stiffness=1e8,
                 contact_smooth=1e-7, dp_smooth=1e5):
        super().__init__(name)
        declare_fuel(self, params)
        declare_as(self, params, {
            "d_v": PREFIX + "valve.diameter", "x_r": PREFIX + "valve.retraction_stroke",
            "x_max": PREFIX + "valve.max_lift", "m": PREFIX + "valve.mass",
            "F_0": PREFIX + "valve.spring_preload", "k": PREFIX + "valve.spring_stiffness",
            "cd": PREFIX + "valve.discharge_coefficient"})
        self.parameter("c", damping, "N s/m", (0.0, 1e4),
                       "viscous damping of the valve in the fuel", "D",
                       "not published: about 0.3 of critical with the spring")
        self.parameter("k_c", contact_stiffness, "N/m", (1e5, 1e11),
                       "stiffness of the seat and stop contacts", "D",
                       "numerical: penetration 1 um at 100 N")
        self.parameter("eps", contact_smooth, "m", (1e-10, 1e-5),
                       "smoothing width of the contacts and the collar edge", "D",
                       "numerical: 0.1 um")
        self.parameter("dp_smooth", dp_smooth, "Pa", (1.0, 1e7),
                       "pressure difference below which the valve flow is linear", "D",
                       "numerical: 1 bar")
        self.state("x", 0.0, "m", nominal=1e-3, meaning="delivery valve lift")
        self.state("v", 0.0, "m/s", nominal=1.0, meaning="delivery valve speed")
        self.variable("area", "m^2", "flow area past the collar", nominal=1e-6)
        self.variable("mdot", "kg/s", "flow from pump chamber to valve holder", nominal=0.05)
        self.inlet = self.port(HydraulicPort("inlet"))
        self.outlet = self.port(HydraulicPort("outlet"))

    def equations(self, s, eq):
        a_v = math.pi / 4.0 * s.d_v ** 2
        c_c = 2.0 * (s.k_c * s.m) ** 0.5  # critically damped contacts: no bounce
        seat = contact_force(-s.x, -s.v, s.k_c, c_c, s.eps)
        stop = contact_force(s.x - s.x_max, s.v, s.k_c, c_c, s.eps)
        force = ((s.inlet.p - s.outlet.p) * a_v - s.F_0 - s.k * s.x - s.c * s.v
                 + seat - stop)
        eq.der(s.x, s.v)
        eq.der(s.v, force / s.m)
        eq.define(s.area, math.pi * s.d_v * positive_part(s.x - s.x_r, s.eps))
        rho = 0.5 * (fuel.density(s.inlet.p, s.rho0, s.K0, s.K1)
                     + fuel.density(s.outlet.p, s.rho0, s.K0, s.K1))
        eq.define(s.mdot, orifice_flow(s.cd, s.area, rho, s.inlet.p - s.outlet.p, s.dp_smooth))
        eq.define(s.inlet.mdot, s.mdot)
        eq.define(s.outlet.mdot, -s.mdot)
        eq.define(s.inlet.dV, -a_v * s.x)
        eq.define(s.outlet.dV, a_v * s.x)
