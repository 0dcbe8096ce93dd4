"""Rigid rotating inertia."""
from engine_model.core.component import Component
from engine_model.core.connectors import Flange


class Inertia(Component):
    """J dw/dt = tau_a + tau_b (a rigid disc with a flange on each side).

    States: ``phi`` [rad], ``w`` [rad/s].  Paper Eq. 27a/27b are built from
    these plus shaft segments (:class:`SpringDamper`) and torque sources.
    """

    def __init__(self, name, J, phi0=0.0, w0=0.0, w_nominal=100.0, grade="D", meaning=None,
                 source=""):
        super().__init__(name)
        self.parameter("J", J, "kg m^2", (0.0, 1e5), meaning or "mass moment of inertia",
                       grade, source)
        self.state("phi", phi0, "rad", nominal=1.0, meaning="rotation angle")
        self.state("w", w0, "rad/s", nominal=w_nominal, meaning="angular speed")
        self.variable("tau_net", "N m", "net torque on the inertia", nominal=1e3)
        self.flange_a = self.port(Flange("flange_a"))
        self.flange_b = self.port(Flange("flange_b"))

    def equations(self, s, eq):
        for f in (s.flange_a, s.flange_b):
            eq.define(f.phi, s.phi)
            eq.define(f.w, s.w)
        eq.define(s.tau_net, s.flange_a.tau + s.flange_b.tau)
        eq.der(s.phi, s.w)
        eq.der(s.w, s.tau_net / s.J)
