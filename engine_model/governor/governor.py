"""Mechanical (flyweight) governor acting on the fuel pump rack."""
from __future__ import annotations

import math

from engine_model.core.component import Component
from engine_model.core.connectors import Flange, RealOutput
from engine_model.core.smooth import smooth_max, smooth_min


class Governor(Component):
    """Flyweights on a sleeve with its own dynamics; linkage to the rack; full-load stop.

    The flyweight force grows with the square of the speed and is balanced by
    the governor spring through the sleeve, a mass-spring-damper of natural
    frequency f_n and damping ratio zeta (engine-data.md section 8: about 8 Hz,
    0.6).  In sleeve travel s (0 at the full-fuel position, 1 at no fuel):

        s'' = (2 pi f_n)^2 (s_eq(w) - s) - 2 zeta (2 pi f_n) s'
        s_eq(w) = (w^2 - w_full^2) / (w_idle^2 - w_full^2)

    The linkage is linear, rack = 1 - s, limited smoothly to [0, full_load_stop].
    The setting is the high idle speed w_idle; the full-rack speed
    w_full = w_idle / (1 + droop), so that the steady rack falls from full to
    zero over ``droop`` of the speed.  The setting stays constant during a
    load change (paper: constant governor setting).  The governor drive takes
    no torque from the crank here.
    """

    def __init__(self, name, setting_speed, droop=0.05, natural_frequency=8.0,
                 damping_ratio=0.6, full_load_stop=1.0, rack0=0.5, grade="D",
                 source="engine-data.md section 8"):
        super().__init__(name)
        self.parameter("w_idle", setting_speed, "rad/s", (10.0, 1000.0),
                       "governor setting: high idle speed (rack at zero)", grade,
                       "solved from the initial operating point")
        self.parameter("droop", droop, "1", (0.005, 0.5), "steady speed droop, full load to none",
                       grade, source)
        self.parameter("f_n", natural_frequency, "Hz", (0.5, 100.0),
                       "sleeve natural frequency", grade, source)
        self.parameter("zeta", damping_ratio, "1", (0.05, 5.0), "sleeve damping ratio", grade,
                       source)
        self.parameter("stop", full_load_stop, "1", (0.1, 1.5), "full-load stop (rack)", grade,
                       source)
        self.state("s", 1.0 - rack0, "1", nominal=1.0, meaning="sleeve travel (0 full fuel)")
        self.state("s_dot", 0.0, "1/s", nominal=10.0, meaning="sleeve speed")
        self.variable("rack", "1", "fuel pump rack position (fraction of full travel)")
        self.crank = self.port(Flange("crank"))
        self.rack_out = self.port(RealOutput("rack_out", "1"))

    @staticmethod
    def setting_for(w, rack, droop):
        """The high idle speed w_idle that makes ``rack`` the steady rack at speed ``w``."""
        # rack = 1 - (w^2 - w_full^2)/(w_idle^2 - w_full^2), w_full = w_idle/(1 + droop)
        a = 1.0 / (1.0 + droop) ** 2
        # w^2 = w_full^2 + (1 - rack)(w_idle^2 - w_full^2) = w_idle^2 (a + (1 - rack)(1 - a))
        return w / math.sqrt(a + (1.0 - rack) * (1.0 - a))

    def equations(self, s, eq):
        w = s.crank.w
        w_full = s.w_idle / (1.0 + s.droop)
        s_eq = (w * w - w_full ** 2) / (s.w_idle ** 2 - w_full ** 2)
        wn = 2.0 * math.pi * s.f_n
        eq.der(s.s, s.s_dot)
        eq.der(s.s_dot, wn * wn * (s_eq - s.s) - 2.0 * s.zeta * wn * s.s_dot)
        rack = smooth_min(smooth_max(1.0 - s.s, 0.0, 1e-3), s.stop, 1e-3)
        eq.define(s.rack, rack)
        eq.define(s.rack_out.value, s.rack)
        eq.define(s.crank.tau, 0.0)
