"""Orifice: a flow element that stores nothing."""
from __future__ import annotations

from engine_model.core.component import Component
from engine_model.core.connectors import GasPort
from engine_model.gas.flow import define_passthrough, restriction_flow


class Orifice(Component):
    """Fixed restriction between ports a and b, compressible, choked and reversible.

    The mass flow is :func:`~engine_model.gas.flow.compressible_mass_flow`
    with the effective area Cd * A; the gas leaving through either port has
    the state it had on arrival at the other (no storage, adiabatic).
    """

    def __init__(self, name, medium, area, Cd=0.8, eps_p=10.0, grade="D", source=""):
        super().__init__(name)
        self.medium = medium
        self.parameter("area", area, "m^2", (0.0, 10.0), "geometric flow area", grade, source)
        self.parameter("Cd", Cd, "1", (0.0, 1.0), "discharge coefficient", grade, source)
        self.parameter("eps_p", eps_p, "Pa", (1e-6, 1e4),
                       "smoothing width of the flow direction switch", "D", "numerical")
        self.variable("mdot", "kg/s", "mass flow from a to b", nominal=0.1)
        self.port_a = self.port(GasPort("port_a", medium))
        self.port_b = self.port(GasPort("port_b", medium))

    def equations(self, s, eq):
        med = self.medium
        a, b = s.port_a, s.port_b
        eq.define(s.mdot, restriction_flow(med, s.Cd * s.area, a, b, eps_p=s.eps_p))
        define_passthrough(eq, a, b, s.mdot)
