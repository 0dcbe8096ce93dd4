"""Gas boundary: a reservoir of fixed pressure, temperature and composition."""
from __future__ import annotations

from engine_model.core.component import Component
from engine_model.core.connectors import GasPort, RealInput, RealOutput


class GasBoundary(Component):
    """Infinite reservoir (ambient, or a manifold held at test-bed conditions).

    Gas leaving it has (p, T, X); gas entering it vanishes.  The mass and
    enthalpy that cross the port are integrated (``mass_out``, ``enthalpy_out``:
    positive when gas leaves the reservoir) so balances can be checked.
    With ``use_inputs`` p and T come from signal inputs instead.
    """

    def __init__(self, name, medium, p, T, X=None, use_inputs=False, grade="D", source=""):
        super().__init__(name)
        self.medium = medium
        self.use_inputs = use_inputs
        X = list(X) if X is not None else [0.0] * medium.n_composition
        if len(X) != medium.n_composition:
            raise ValueError(f"{name}: composition X has {len(X)} entries, the medium "
                             f"needs {medium.n_composition}")
        self.X = X
        if use_inputs:
            self.p_in = self.port(RealInput("p_in", "Pa", nominal=1e5))
            self.T_in = self.port(RealInput("T_in", "K", nominal=300.0))
        else:
            self.parameter("p", p, "Pa", (1.0, 1e8), "reservoir pressure", grade, source)
            self.parameter("T", T, "K", (100.0, 4000.0), "reservoir temperature", grade, source)
        self.state("mass_out", 0.0, "kg", nominal=1e-3, accumulator=True,
                   meaning="mass that left the reservoir")
        self.state("enthalpy_out", 0.0, "J", nominal=1e3, accumulator=True,
                   meaning="enthalpy that left the reservoir")
        self.gas = self.port(GasPort("gas", medium))

    def equations(self, s, eq):
        from engine_model.gas.flow import upwind

        p = s.p_in.value if self.use_inputs else s.p
        T = s.T_in.value if self.use_inputs else s.T
        h = self.medium.h(T, self.X)
        eq.define(s.gas.p, p)
        eq.define(s.gas.T, T)
        eq.define(s.gas.h, h)
        eq.define(s.gas.X, self.X)
        mdot_out = -s.gas.mdot
        eq.der(s.mass_out, mdot_out)
        eq.der(s.enthalpy_out, -s.gas.mdot * upwind(s.gas.mdot, s.gas.h_in, h, 1e-6))


class PressureSensor(Component):
    """Reads the pressure of the volume it is connected to; passes no gas."""

    def __init__(self, name, medium):
        super().__init__(name)
        self.gas = self.port(GasPort("gas", medium))
        self.p = self.port(RealOutput("p", "Pa", nominal=1e5))

    def equations(self, s, eq):
        eq.define(s.gas.mdot, 0.0)
        for q in ("h", "T", "X"):
            eq.define(getattr(s.gas, q), getattr(s.gas, q + "_in"))
        eq.define(s.p.value, s.gas.p)
