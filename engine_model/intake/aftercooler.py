"""Aftercooler (charge-air cooler) as an effectiveness heat exchanger with a pressure drop."""
from __future__ import annotations

from engine_model.core.component import Component
from engine_model.core.connectors import GasPort
from engine_model.core.smooth import reg_root
from engine_model.gas.flow import upwind


class Aftercooler(Component):
    """Flow element between the compressor delivery volume and the inlet manifold.

    Pressure drop: quadratic, dp = k mdot |mdot|, with k set by the nominal
    drop ``dp_nominal`` at ``mdot_nominal`` (engine-data.md: about 0.05 bar;
    rated air about 0.45 kg/s).  Outflow temperature (forward flow):

        T_out = T_in - effectiveness (T_in - T_coolant)

    The heat removed, mdot (h_in - h_out), is integrated as ``heat_removed``
    so the engine's energy balance can account for it.
    """

    def __init__(self, name, medium, effectiveness=0.75, dp_nominal=0.05e5, mdot_nominal=0.45,
                 T_coolant=310.0, grade="D", source="engine-data.md section 2"):
        super().__init__(name)
        self.medium = medium
        self.parameter("effectiveness", effectiveness, "1", (0.0, 1.0),
                       "heat exchanger effectiveness", grade, source)
        self.parameter("dp_nominal", dp_nominal, "Pa", (1.0, 1e6),
                       "pressure drop at the nominal flow", grade, source)
        self.parameter("mdot_nominal", mdot_nominal, "kg/s", (1e-3, 10.0),
                       "nominal air flow for the pressure drop", grade, source)
        self.parameter("T_coolant", T_coolant, "K", (250.0, 400.0),
                       "coolant (or cooling air) temperature", grade,
                       "D: water-to-air aftercooler on the engine circuit, low-temperature side")
        self.variable("mdot", "kg/s", "flow through the cooler", nominal=0.3)
        self.variable("T_out", "K", "outlet temperature (forward flow)", nominal=320.0)
        self.variable("heat_rate", "W", "heat removed from the charge", nominal=1e4)
        self.state("heat_removed", 0.0, "J", nominal=1e4, accumulator=True,
                   meaning="heat removed from the charge, integrated")
        self.port_in = self.port(GasPort("port_in", medium))
        self.port_out = self.port(GasPort("port_out", medium))

    def equations(self, s, eq):
        med = self.medium
        a, b = s.port_in, s.port_out
        k = s.dp_nominal / s.mdot_nominal ** 2
        # dp = k mdot|mdot|  <=>  mdot = sign(dp) sqrt(|dp| / k), linearised near zero
        eq.define(s.mdot, reg_root(a.p - b.p, 10.0) / k ** 0.5)
        T_cool = a.T_in - s.effectiveness * (a.T_in - s.T_coolant)
        eq.define(s.T_out, T_cool)
        h_cool = med.h(T_cool, a.X_in)
        eq.define(a.mdot, s.mdot)
        eq.define(b.mdot, -s.mdot)
        eq.define(b.h, h_cool)
        eq.define(b.T, T_cool)
        eq.define(b.X, a.X_in)
        # reverse flow (only in odd transients) passes back uncooled
        eq.define(a.h, b.h_in)
        eq.define(a.T, b.T_in)
        eq.define(a.X, b.X_in)
        h_up = upwind(s.mdot, a.h_in, b.h_in, 1e-6)
        h_down = upwind(s.mdot, h_cool, b.h_in, 1e-6)
        eq.define(s.heat_rate, s.mdot * (h_up - h_down))
        eq.der(s.heat_removed, s.heat_rate)
