"""Inlet and exhaust valves: compressible flow through a crank-angle-dependent area."""
from __future__ import annotations

import math

from engine_model.core.component import Component
from engine_model.core.connectors import Flange, GasPort, RealOutput
from engine_model.core.smooth import positive_part
from engine_model.cylinder import turbulence, valves
from engine_model.cylinder.params import declare
from engine_model.gas.flow import define_passthrough, restriction_flow


class Valve(Component):
    """Poppet valve between a manifold (``port_a``) and the cylinder (``port_b``).

    Effective area A_eff(phi) = Cd(L/d) x min(curtain, port) area with a smooth
    periodic lift profile (:mod:`.valves`); the flow is
    :func:`~engine_model.gas.flow.compressible_mass_flow`, choked and reversible,
    positive into the cylinder.  The valve reads the crank angle from its flange
    (it takes no torque here; valve-train friction is the friction model's).
    ``jet_power`` [W] is the kinetic energy flow of the jet entering the
    cylinder, 1/2 mdot_in v^2, which feeds the cylinder's mean-flow energy K.
    """

    def __init__(self, name, medium, kind="inlet", offset=0.0, params=None):
        super().__init__(name)
        if kind not in ("inlet", "exhaust"):
            raise ValueError(f"valve '{name}': kind must be 'inlet' or 'exhaust', got {kind!r}")
        self.kind = kind
        self.medium = medium
        pre = f"valves.{kind}."
        self.p = declare(self, params, [pre + "opens", pre + "closes", pre + "max_lift",
                                        pre + "diameter", pre + "port_diameter",
                                        "valves.stem_diameter", "valves.profile.beta",
                                        "valves.profile.edge", "valves.cd.low_lift",
                                        "valves.cd.high_lift", "valves.cd.ld_transition",
                                        "valves.cd.ld_width", "valves.area.sharpness"])
        self.pre = pre
        self.parameter("offset", offset, "rad", (-8 * math.pi, 8 * math.pi),
                       "crankshaft angle of this cylinder's firing TDC", "D", "firing order")
        self.variable("lift", "m", "valve lift", nominal=1e-2)
        self.variable("area", "m^2", "effective flow area Cd A", nominal=1e-3)
        self.variable("mdot", "kg/s", "mass flow into the cylinder", nominal=0.1)
        self.crank = self.port(Flange("crank"))
        self.port_a = self.port(GasPort("port_a", medium))
        self.port_b = self.port(GasPort("port_b", medium))
        self.jet = self.port(RealOutput("jet", "W", nominal=100.0))

    def equations(self, s, eq):
        g = lambda n: getattr(s, self.p[n])  # noqa: E731
        pre = self.pre
        phi = s.crank.phi - s.offset
        lift = valves.valve_lift(phi, g(pre + "opens"), g(pre + "closes"), g(pre + "max_lift"),
                                 g("valves.profile.beta"), g("valves.profile.edge"))
        area = valves.effective_flow_area(
            lift, g(pre + "diameter"), g(pre + "port_diameter"), g("valves.stem_diameter"),
            g("valves.cd.low_lift"), g("valves.cd.high_lift"), g("valves.cd.ld_transition"),
            g("valves.cd.ld_width"), g("valves.area.sharpness"))
        eq.define(s.lift, lift)
        eq.define(s.area, area)
        med = self.medium
        a, b = s.port_a, s.port_b
        eq.define(s.mdot, restriction_flow(med, s.area, a, b))
        define_passthrough(eq, a, b, s.mdot)
        # jet entering the cylinder: upstream (manifold) density at the throat area
        rho_up = a.p / (med.R(a.X_in) * a.T_in)
        inflow = positive_part(s.mdot, 1e-6)
        v = turbulence.jet_speed(inflow, rho_up, s.area)
        eq.define(s.jet.value, 0.5 * inflow * v * v)
        eq.define(s.crank.tau, 0.0)
