"""Boost-controlled wastegate: a turbine bypass that opens when the boost is high enough."""
from __future__ import annotations

from engine_model.core.component import Component
from engine_model.core.connectors import GasPort, RealInput
from engine_model.core.smooth import logistic_step
from engine_model.gas.flow import define_passthrough, restriction_flow


class Wastegate(Component):
    """Bypass from the exhaust manifold (port_a) around the turbine (to port_b).

    A pneumatic actuator on the boost pressure opens the valve: the effective
    area is A_max * S((p_boost - p_open) / width) with S a logistic step, so
    it opens smoothly over about 4 widths around ``p_open``.  The flow is
    :func:`~engine_model.gas.flow.compressible_mass_flow`.  Grade D: the paper
    does not say whether its engine had one; a fixed-geometry turbine sized for
    boost at low speed needs it to keep the boost within its range at rated
    speed.
    """

    def __init__(self, name, medium, area_max=8e-4, p_open=2.45e5, width=0.05e5, Cd=0.8,
                 grade="D", source="engineering default: boost limit of a wastegated turbine"):
        super().__init__(name)
        self.medium = medium
        self.parameter("area_max", area_max, "m^2", (0.0, 0.05), "wastegate flow area, open",
                       grade, source)
        self.parameter("p_open", p_open, "Pa", (1e5, 6e5), "boost pressure at half opening",
                       grade, source)
        self.parameter("width", width, "Pa", (100.0, 1e5), "opening width of the actuator",
                       grade, source)
        self.parameter("Cd", Cd, "1", (0.1, 1.0), "discharge coefficient", grade, source)
        self.variable("opening", "1", "fraction of full opening")
        self.variable("mdot", "kg/s", "bypass mass flow", nominal=0.05)
        self.boost = self.port(RealInput("boost", "Pa", nominal=1e5))
        self.port_a = self.port(GasPort("port_a", medium))
        self.port_b = self.port(GasPort("port_b", medium))

    def equations(self, s, eq):
        med = self.medium
        a, b = s.port_a, s.port_b
        eq.define(s.opening, logistic_step(s.boost.value - s.p_open, s.width))
        eq.define(s.mdot, restriction_flow(med, s.Cd * s.area_max * s.opening, a, b))
        define_passthrough(eq, a, b, s.mdot)
