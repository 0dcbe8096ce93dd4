"""Mean fmep friction (Chen and Flynn, paper Eq. 30-31) with the previous cycle's peak pressure."""
from __future__ import annotations

import math

from engine_model.core.component import Component
from engine_model.core.connectors import Flange, RealInput
from engine_model.core.constants import DEG
from engine_model.core.smooth import positive_part, smooth_sign
from engine_model.cylinder.valves import valve_lift
from engine_model.friction import chen_flynn
from engine_model.friction import params as _params
from engine_model.friction.params import value


class MeanFmepFriction(Component):
    """fmep = alpha + beta p_max + gamma u_p,mean (Eq. 30); tau = fmep V_d / (4 pi) (Eq. 31).

    Summed over the cylinders (V_d the total swept volume), constant over each
    cycle but for the speed in the mean piston speed.

    p_max is the previous cycle's peak cylinder pressure (paper).  That is a
    discrete event; here it is a smooth sample-and-hold, so the model stays
    differentiable:

    * a peak detector per cylinder, P' = k_up (p - P)^+ - g_r(phi) k_r (P - p),
      follows the pressure upwards and forgets during the reset window g_r
      (intake stroke, 380-560 deg after firing TDC);
    * a hold per cylinder, H' = g_s(phi) k_s (P - H), copies the detected peak
      during the sampling window g_s (exhaust stroke, 200-340 deg after firing
      TDC, after the peak and before the reset) and holds it otherwise;
    * the Chen-Flynn p_max is the mean of the cylinders' held peaks.

    With k_up = 2000 1/s the detected peak is within about 0.1 % of the true
    one (the pressure is flat at its maximum); the windows are smooth periodic
    bumps.  Gradients through it are ordinary derivatives of a smooth ODE.

    ``n_throws`` = 0 (rigid and two-mass shafts): the whole torque acts on the
    flange ``crank``.  ``n_throws`` = m (chain shaft): ``crank`` only senses the
    reference angle and speed (no torque), and each flange ``throws[i]`` takes
    an equal share tau / m at its own speed: the paper gives the engine's mean
    fmep, not its split, so equal cylinders share it equally.
    """

    def __init__(self, name, offsets, swept_volume_total, stroke, alpha=None, beta=None,
                 gamma=None, p0=60e5, k_up=2000.0, k_reset=200.0, k_sample=200.0,
                 grade="P", source="paper Appendix B; units engine-data.md section 4",
                 n_throws=0, params=None):
        """``alpha``, ``beta``, ``gamma`` of Eq. 30 (SI); None takes
        ``friction.chen_flynn.*`` from the parameter set ``params`` (default: the
        packaged engine file)."""
        alpha = value("chen_flynn.alpha", params) if alpha is None else alpha
        beta = value("chen_flynn.beta", params) if beta is None else beta
        gamma = value("chen_flynn.gamma", params) if gamma is None else gamma
        super().__init__(name)
        self.n = len(offsets)
        self.n_throws = int(n_throws)
        self.parameter("alpha", alpha, "Pa", (0.0, 5e5), "Chen-Flynn constant term", grade, source)
        self.parameter("beta", beta, "1", (0.0, 0.1), "Chen-Flynn peak-pressure coefficient",
                       grade, source)
        self.parameter("gamma", gamma, "Pa s/m", (0.0, 1e5),
                       "Chen-Flynn mean-piston-speed coefficient", grade, source)
        scale = _params.parameter("study.torque_scale", params)
        self.parameter("torque_scale", scale.value, "1", scale.bounds, scale.meaning,
                       scale.grade, scale.source)
        self.parameter("V_d", swept_volume_total, "m^3", (1e-4, 1.0), "total swept volume",
                       "derived", "geometry")
        self.parameter("stroke", stroke, "m", (0.01, 1.0), "stroke", "P", "paper Table 1")
        for nm, val, meaning in (("k_up", k_up, "peak detector rise rate"),
                                 ("k_reset", k_reset, "peak detector reset rate"),
                                 ("k_sample", k_sample, "sample-and-hold rate")):
            self.parameter(nm, val, "1/s", (1.0, 1e6), meaning, "D", "numerical")
        self.parameter("active", 1.0, "1", (0.0, 1.0),
                       "1: the torque acts on the crank; 0: computed for comparison only", "D",
                       "sub-model choice")
        self.offsets = list(offsets)
        self.state("peak", [p0] * self.n, "Pa", nominal=1e7, size=self.n,
                   meaning="detected peak pressure, this cycle")
        self.state("held", [p0] * self.n, "Pa", nominal=1e7, size=self.n,
                   meaning="held peak pressure of the previous cycle")
        self.variable("p_max", "Pa", "previous cycle's peak pressure (mean over cylinders)",
                      nominal=1e7)
        self.variable("fmep", "Pa", "friction mean effective pressure", nominal=1e5)
        self.variable("torque", "N m", "friction torque", nominal=300.0)
        self.pressure = [self.port(RealInput(f"p{i + 1}", "Pa", nominal=1e6))
                         for i in range(self.n)]
        self.crank = self.port(Flange("crank"))
        self.throws = [self.port(Flange(f"throw{i + 1}")) for i in range(self.n_throws)]

    def equations(self, s, eq):
        d_peak, d_held = [], []
        for i, off in enumerate(self.offsets):
            phi = s.crank.phi - off
            p = getattr(s, f"p{i + 1}").value
            reset = valve_lift(phi, 380 * DEG, 560 * DEG, 1.0)
            sample = valve_lift(phi, 200 * DEG, 340 * DEG, 1.0)
            d_peak.append(s.k_up * positive_part(p - s.peak[i], 1e3)
                          - reset * s.k_reset * (s.peak[i] - p))
            d_held.append(sample * s.k_sample * (s.peak[i] - s.held[i]))
        eq.der(s.peak, d_peak)
        eq.der(s.held, d_held)
        eq.define(s.p_max, sum(s.held[i] for i in range(self.n)) / self.n)
        w = s.crank.w
        u_mean = s.stroke * w / math.pi
        eq.define(s.fmep, s.torque_scale
                  * chen_flynn.chen_flynn_fmep(s.p_max, u_mean, s.alpha, s.beta, s.gamma))
        eq.define(s.torque, chen_flynn.fmep_to_torque(s.fmep, s.V_d))
        if not self.n_throws:
            eq.define(s.crank.tau, s.active * s.torque * smooth_sign(w, 1.0))
            return
        eq.define(s.crank.tau, 0.0)
        for i in range(self.n_throws):
            f = getattr(s, f"throw{i + 1}")
            eq.define(f.tau, s.active * s.torque / self.n_throws * smooth_sign(f.w, 1.0))
