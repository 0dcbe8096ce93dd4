"""Loads: resisting torques that depend on speed, angle or time."""
import casadi as ca

from engine_model.core.component import Component
from engine_model.core.connectors import Flange, RealInput
from engine_model.core.smooth import smooth_sign


class SpeedDependentLoad(Component):
    """Paper Eq. 29: tau_L = C1 + C2 w^C3, resisting the motion.

    C3 = 1 is a linear load (generator, electric brake), C3 = 2 a quadratic one
    (hydraulic brake, propeller).  Written odd in w so it always opposes motion,
    smooth through w = 0 (width ``w_eps``).  With ``use_scale`` the torque is
    multiplied by the signal input ``scale`` (a load fraction).
    """

    def __init__(self, name, C1=0.0, C2=0.0, C3=2.0, w_eps=1e-3, use_scale=False,
                 grade="P", source="paper Eq. 29"):
        super().__init__(name)
        self.use_scale = use_scale
        self.parameter("C1", C1, "N m", (0.0, 1e6), "speed-independent load torque", grade, source)
        self.parameter("C2", C2, "N m (s/rad)^C3", (0.0, 1e6), "speed coefficient", grade, source)
        self.parameter("C3", C3, "1", (0.0, 4.0), "speed exponent (1 linear, 2 quadratic)",
                       grade, source)
        self.parameter("w_eps", w_eps, "rad/s", (1e-12, 10.0),
                       "smoothing width of the sign of w", "D", "numerical")
        self.variable("tau_load", "N m", "load torque", nominal=1e3)
        if use_scale:
            self.scale = self.port(RealInput("scale", "1"))
        self.flange = self.port(Flange("flange"))

    def equations(self, s, eq):
        w = s.flange.w
        mag = ca.sqrt(w * w + s.w_eps ** 2)
        tau = s.C1 * smooth_sign(w, s.w_eps) + s.C2 * w * mag ** (s.C3 - 1.0)
        if self.use_scale:
            tau = tau * s.scale.value
        eq.define(s.tau_load, tau)
        eq.define(s.flange.tau, tau)


class TorqueLaw(Component):
    """A resisting torque given by any smooth law ``law(phi, w, t)`` [N m].

    For angle-dependent loads (e.g. a compressor crank) or time profiles.
    """

    def __init__(self, name, law, meaning="user torque law"):
        super().__init__(name)
        self.law = law
        self.meaning = meaning
        self.variable("tau_load", "N m", meaning, nominal=1e3)
        self.flange = self.port(Flange("flange"))

    def equations(self, s, eq):
        tau = self.law(s.flange.phi, s.flange.w, s.time)
        eq.define(s.tau_load, tau)
        eq.define(s.flange.tau, tau)
