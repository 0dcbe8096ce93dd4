"""Compliant shaft segment: linear torsional spring and damper in parallel."""
from engine_model.core.component import Component
from engine_model.core.connectors import Flange


class SpringDamper(Component):
    """tau = k (phi_b - phi_a) + d (w_b - w_a); flange_b.tau = tau, flange_a.tau = -tau.

    The twist ``phi_rel`` = phi_b - phi_a is the torsional deformation of the
    segment (the paper's phi - phi_L, Eq. 27, when a is the load side and b the
    engine side).  Stores potential energy 1/2 k phi_rel^2.
    """

    def __init__(self, name, k, d=0.0, grade="D", source=""):
        super().__init__(name)
        self.parameter("k", k, "N m/rad", (0.0, 1e10), "torsional stiffness", grade, source)
        self.parameter("d", d, "N m s/rad", (0.0, 1e7), "torsional damping", grade, source)
        self.variable("phi_rel", "rad", "twist phi_b - phi_a", nominal=1e-3)
        self.variable("w_rel", "rad/s", "twist rate w_b - w_a", nominal=1.0)
        self.variable("tau", "N m", "torque transmitted", nominal=1e3)
        self.variable("energy", "J", "stored elastic energy", nominal=1.0)
        self.flange_a = self.port(Flange("flange_a"))
        self.flange_b = self.port(Flange("flange_b"))

    def equations(self, s, eq):
        eq.define(s.phi_rel, s.flange_b.phi - s.flange_a.phi)
        eq.define(s.w_rel, s.flange_b.w - s.flange_a.w)
        eq.define(s.tau, s.k * s.phi_rel + s.d * s.w_rel)
        eq.define(s.flange_b.tau, s.tau)
        eq.define(s.flange_a.tau, -s.tau)
        eq.define(s.energy, 0.5 * s.k * s.phi_rel ** 2)
