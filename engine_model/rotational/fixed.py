"""Fixed support: a flange held at a constant angle."""
from engine_model.core.component import Component
from engine_model.core.connectors import Flange


class Fixed(Component):
    """phi = phi0, w = 0; the reaction torque is whatever the connection needs."""

    def __init__(self, name, phi0=0.0):
        super().__init__(name)
        self.parameter("phi0", phi0, "rad", meaning="angle of the support", grade="D")
        self.flange = self.port(Flange("flange"))

    def equations(self, s, eq):
        eq.define(s.flange.phi, s.phi0)
        eq.define(s.flange.w, 0.0)
