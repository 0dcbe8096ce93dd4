"""The in-line jerk pump: plunger on its cam, barrel ports with the rack-set helix, pump chamber.

Paper section "Fuel pump operation" (pump-injector lift mechanism).  The pump element
is a :class:`JerkPump` system of three components, one job each:

* :class:`Plunger` -- lift from the cam (:mod:`.cam`), the space it takes from the
  chamber (A_p h), and the fuel it displaces;
* :class:`BarrelPorts` -- fill and spill: the plunger's top edge covers the ports at the
  prestroke h_pc (geometric start of delivery), the helix uncovers them again after the
  effective stroke s_eff(rack) (end of delivery, spill);
* a :class:`~.fuel_volume.FuelVolume` -- the pump chamber above the plunger, compressible.

Its outlet, the chamber's port, connects to the :class:`~.delivery_valve.DeliveryValve`.
"""
from __future__ import annotations

import math

from engine_model.core.component import Component, System
from engine_model.core.connectors import Flange, RealInput, RealOutput
from engine_model.core.smooth import positive_part, smooth_min
from engine_model.fuel import cam
from engine_model.fuel import properties as fuel
from engine_model.fuel.fuel_volume import FuelVolume
from engine_model.fuel.hydraulics import HydraulicPort, orifice_flow
from engine_model.fuel.parameters import PREFIX, declare_as, declare_fuel, detailed
from engine_model.parameters.declare import lookup


class Plunger(Component):
    """Plunger of diameter d_p driven by the cam; cylinder's firing TDC at ``offset``.

        h = cam.lift(phi - offset),   v = dh/dphi omega,   fluid.dV = A_p h

    Accumulator ``displaced`` = integral of rho0 A_p v dt: the plunger's geometric
    delivery at the fuel's zero-pressure density (the term the fuel balance starts
    from).  The drive torque is not fed back to the crank (``crank.tau = 0``): the
    injection-pump torque is part of the friction model's auxiliaries.
    """

    def __init__(self, name, params=None, offset=0.0):
        super().__init__(name)
        declare_as(self, params, {"d_p": PREFIX + "plunger_diameter", "H": PREFIX + "cam.lift",
                                  "beta": PREFIX + "cam.rise_duration",
                                  "phi_rise": PREFIX + "cam.rise_start"})
        declare_as(self, params, {"rho0": "injection.fuel_density"})
        self.parameter("offset", offset, "rad", (-8 * math.pi, 8 * math.pi),
                       "crankshaft angle of this cylinder's firing TDC", "D", "firing order")
        self.variable("h", "m", "plunger lift", nominal=1e-2)
        self.variable("v", "m/s", "plunger speed", nominal=1.0)
        self.state("displaced", 0.0, "kg", nominal=1e-4, accumulator=True,
                   meaning="fuel displaced by the plunger (rho0 A_p integral of v dt)")
        self.crank = self.port(Flange("crank"))
        self.fluid = self.port(HydraulicPort("fluid"))
        self.lift = self.port(RealOutput("lift", "m", nominal=1e-2))

    def equations(self, s, eq):
        area = math.pi / 4.0 * s.d_p ** 2
        phi0 = s.offset + s.phi_rise
        eq.define(s.h, cam.lift(s.crank.phi, phi0, s.beta, s.H))
        eq.define(s.v, cam.lift_rate(s.crank.phi, phi0, s.beta, s.H) * s.crank.w)
        eq.der(s.displaced, s.rho0 * area * s.v)
        eq.define(s.fluid.dV, area * s.h)
        eq.define(s.fluid.mdot, 0.0)
        eq.define(s.lift.value, s.h)
        eq.define(s.crank.tau, 0.0)


class BarrelPorts(Component):
    """Fill and spill ports of the barrel, opened and closed by the plunger's edges.

    The rack turns the plunger so that its helix passes the spill port after the
    effective stroke

        s_eff = s_full (rack - rack_0)+ / (1 - rack_0)

    (rack_0 = ``fuel_pump.map.rack[0]``, the dead travel where delivery starts; linear
    helix).  Each port of diameter d is taken as a square of side d (the area error is
    absorbed in the discharge coefficient); the uncovered height is the top edge's
    (h_pc - h)+ plus the helix edge's (h - h_pc - s_eff)+, at most d:

        A = n d min((h_pc - h)+ + (h - h_pc - s_eff)+, d)
        mdot_spill = cd A sqrt(2 rho |p - p_gallery|) sign(p - p_gallery)

    (smoothed with :mod:`engine_model.core.smooth`: widths ``edge_smooth`` and
    ``dp_smooth``).  ``fluid.mdot`` is the flow from the chamber into the ports, i.e.
    the spill (negative while the chamber fills).  Accumulator ``spilled``: its
    integral, the net fuel that left through the ports.
    """

    def __init__(self, name, params=None, edge_smooth=2e-5, dp_smooth=1e4):
        super().__init__(name)
        declare_fuel(self, params)
        declare_as(self, params, {
            "h_pc": PREFIX + "barrel.prestroke", "d": PREFIX + "barrel.port_diameter",
            "n": PREFIX + "barrel.ports", "cd": PREFIX + "barrel.port_discharge_coefficient",
            "p_gallery": PREFIX + "barrel.gallery_pressure",
            "s_full": PREFIX + "helix.effective_stroke_full"})
        rack_map = lookup(params, "fuel_pump.map.rack")
        self.parameter("rack_0", rack_map.value[0], "1", (0.0, 0.5),
                       "rack at which the helix gives zero effective stroke", rack_map.grade,
                       "fuel_pump.map.rack[0]: the map's dead travel")
        self.parameter("edge_smooth", edge_smooth, "m", (1e-8, 1e-3),
                       "smoothing width of the port edges", "D", "numerical: 20 um")
        self.parameter("dp_smooth", dp_smooth, "Pa", (1.0, 1e6),
                       "pressure difference below which the port flow is linear", "D",
                       "numerical: 0.1 bar")
        self.variable("s_eff", "m", "effective stroke set by the rack", nominal=1e-3)
        self.variable("area", "m^2", "open port area", nominal=1e-5)
        self.variable("mdot", "kg/s", "spill flow, chamber to gallery", nominal=0.01)
        self.state("spilled", 0.0, "kg", nominal=1e-4, accumulator=True,
                   meaning="net fuel spilled through the ports (negative: filled)")
        self.fluid = self.port(HydraulicPort("fluid"))
        self.lift = self.port(RealInput("lift", "m", nominal=1e-2))
        self.rack = self.port(RealInput("rack", "1"))

    def equations(self, s, eq):
        e = s.edge_smooth
        eq.define(s.s_eff, s.s_full * positive_part(s.rack.value - s.rack_0, 1e-3)
                  / (1.0 - s.rack_0))
        h = s.lift.value
        uncovered = (positive_part(s.h_pc - h, e)
                     + positive_part(h - s.h_pc - s.s_eff, e))
        # smooth_min dips below zero by e^2 / (4 d) on a covered port: floored at zero so
        # that a covered port can never pass flow against its pressure difference
        eq.define(s.area, s.n * s.d * positive_part(smooth_min(uncovered, s.d, e), 1e-9))
        rho = fuel.density(s.fluid.p, s.rho0, s.K0, s.K1)
        eq.define(s.mdot, orifice_flow(s.cd, s.area, rho, s.fluid.p - s.p_gallery, s.dp_smooth))
        eq.define(s.fluid.mdot, s.mdot)
        eq.define(s.fluid.dV, 0.0)
        eq.der(s.spilled, s.mdot)


class JerkPump(System):
    """One pump element: plunger, barrel ports and pump chamber.

    Ports: ``crank`` (the pump camshaft's drive, crank angle and speed), ``rack``
    (signal), ``outlet`` (the chamber, to the delivery valve).  The chamber's reference
    volume is the dead volume plus the full swept volume, V = V_dead + A_p (H - h).
    """

    def __init__(self, name, params=None, offset=0.0, p_start=None):
        super().__init__(name)
        self.add(Plunger("plunger", params, offset))
        self.add(BarrelPorts("barrel", params))
        d_p, H = detailed(params, "plunger_diameter"), detailed(params, "cam.lift")
        v0 = detailed(params, "barrel.dead_volume") + math.pi / 4.0 * d_p ** 2 * H
        p0 = detailed(params, "barrel.gallery_pressure") if p_start is None else p_start
        self.add(FuelVolume("chamber", v0, p0, params, "pump chamber"))
        self.connect(self.plunger.fluid, self.chamber.fluid)
        self.connect(self.barrel.fluid, self.chamber.fluid)
        self.connect(self.plunger.lift, self.barrel.lift)
        self.expose("crank", self.plunger.crank)
        self.expose("rack", self.barrel.rack)
        self.expose("outlet", self.chamber.fluid)
