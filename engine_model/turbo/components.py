"""Turbocharger components: compressor and turbine from maps, on a common rotor.

Both are quasi-steady flow elements (they store no gas) between two volumes,
with a rotational flange to the turbocharger rotor (an
:class:`~engine_model.rotational.Inertia`).  Flow = f(rotor speed, pressure
ratio) from the map interpolants of :mod:`.maps`; operation beyond a map is
extrapolated smoothly and reported in ``out_of_map`` (0 inside, > 0 outside).

Energy: the enthalpy the compressor adds to the gas is exactly the specific
work of the map model, and the turbine removes exactly its specific work, so
the gas path and the rotor exchange energy consistently.
"""
from __future__ import annotations

from engine_model.core.component import Component
from engine_model.core.connectors import Flange, GasPort
from engine_model.turbo import maps


class _MapMachine(Component):
    """What compressor and turbine share: ports, the map results as named variables."""

    def _declare(self, medium, flow_meaning, eta_meaning, work_meaning, power_meaning,
                 ratio_name, ratio_meaning):
        self.medium = medium
        self.ratio_name = ratio_name
        self.variable("mdot", "kg/s", flow_meaning, nominal=0.3)
        self.variable("eta", "1", eta_meaning, nominal=0.7)
        self.variable("work", "J/kg", work_meaning, nominal=1e5)
        self.variable("power", "W", power_meaning, nominal=3e4)
        self.variable(ratio_name, "1", ratio_meaning, nominal=2.0)
        self.variable("out_of_map", "1", "distance outside the map (0 inside)", nominal=1.0)
        self.port_in = self.port(GasPort("port_in", medium))
        self.port_out = self.port(GasPort("port_out", medium))
        self.flange = self.port(Flange("flange"))

    def _results(self, s, eq, machine, ratio):
        """Evaluate the map at the inlet's arriving state; define the shared variables."""
        med = self.medium
        a, b = s.port_in, s.port_out
        T_in, X_in = a.T_in, a.X_in
        r = machine(s.flange.w, a.p, T_in, b.p, med.gamma(T_in, X_in), med.cp(T_in, X_in))
        for q in ("mdot", "eta", "work", "power", "out_of_map"):
            eq.define(getattr(s, q), getattr(r, q))
        eq.define(getattr(s, self.ratio_name), ratio)
        eq.define(a.mdot, s.mdot)
        eq.define(b.mdot, -s.mdot)
        eq.define(b.T, r.T_out)
        eq.define(b.X, a.X_in)
        eq.define(a.X, b.X_in)
        return r


class Compressor(_MapMachine):
    """Radial compressor from a map; port_in at ambient side, port_out at delivery.

    Shaft: ``flange.tau`` is the torque the compressor absorbs.  In reverse
    flow (surge side) the gas leaving through the inlet has received the work
    too (it is churned, not expanded).
    """

    def __init__(self, name, medium, cmap=None, grade="D", source="shipped analytic map"):
        super().__init__(name)
        self.cmap = cmap or maps.default_compressor_map()
        self._declare(medium, "compressor mass flow (inlet to delivery)", "isentropic efficiency",
                      "specific work given to the gas", "shaft power absorbed", "pressure_ratio",
                      "delivery / inlet pressure")

    def equations(self, s, eq):
        a, b = s.port_in, s.port_out
        r = self._results(s, eq, lambda *args: maps.compressor(self.cmap, *args), b.p / a.p)
        eq.define(b.h, a.h_in + s.work)
        eq.define(a.h, b.h_in + s.work)
        eq.define(a.T, b.T_in + s.work / self.medium.cp(b.T_in, b.X_in))
        eq.define(s.flange.tau, r.torque)


class Turbine(_MapMachine):
    """Radial turbine from a map; port_in at the exhaust manifold, port_out downstream.

    ``mechanical_efficiency`` (bearing losses of the rotor) scales the torque
    delivered to the shaft.
    """

    def __init__(self, name, medium, tmap=None, mechanical_efficiency=0.95, grade="D",
                 source="engine-data.md section 2"):
        super().__init__(name)
        self.tmap = tmap or maps.default_turbine_map()
        self.parameter("eta_mech", mechanical_efficiency, "1", (0.5, 1.0),
                       "turbocharger mechanical efficiency", grade, source)
        self._declare(medium, "turbine mass flow (inlet to outlet)", "total-to-static efficiency",
                      "specific work taken from the gas", "power taken from the gas",
                      "expansion_ratio", "inlet / outlet pressure")

    def equations(self, s, eq):
        a, b = s.port_in, s.port_out
        r = self._results(s, eq, lambda *args: maps.turbine(self.tmap, *args), a.p / b.p)
        eq.define(b.h, a.h_in - s.work)
        eq.define(a.h, b.h_in)
        eq.define(a.T, b.T_in)
        # the turbine drives the rotor: the torque into this component is negative
        eq.define(s.flange.tau, -s.eta_mech * r.torque)
