"""A single cylinder on a test bed: fixed speed, fixed manifold conditions.

The cylinder, its valves, injector and walls are the same components the
six-cylinder engine uses; here a dynamometer holds the speed and two gas
boundaries hold the manifold states, so the cylinder can be studied (and
calibrated) on its own.  With ``valves=False`` the gas ports stay open-ended
(no flow: a closed cylinder) and the jets are zero.
"""
from __future__ import annotations

import math

from engine_model.core.component import Model
from engine_model.core.constants import RPM
from engine_model.core.signals import Constant
from engine_model.crank import kinematics as kin
from engine_model.cylinder.cylinder import WALLS, Cylinder
from engine_model.cylinder.injector import Injector
from engine_model.cylinder.params import lookup
from engine_model.cylinder.valve import Valve
from engine_model.gas.boundary import GasBoundary
from engine_model.gas.medium import DieselGas
from engine_model.rotational import ConstantSpeed


def wall_areas(params=None):
    """Areas of the liner (whole liner: stroke + clearance height), head and piston [m^2]."""
    bore = lookup(params, "geometry.bore").value
    r = lookup(params, "geometry.crank_radius").value
    cr = lookup(params, "geometry.compression_ratio").value
    A = math.pi * bore ** 2 / 4
    return {"liner": math.pi * bore * (2 * r + kin.clearance_height(bore, r, cr)),
            "head": A, "piston": A}


def single_cylinder(speed_rpm=1180.0, fuel_mass=1.4e-4, *, p_intake=2.0e5, T_intake=320.0,
                    p_exhaust=1.8e5, T_exhaust=800.0, f_exhaust=0.04, valves=True,
                    heat_transfer=True, walls=True, co_equilibrium=True, phi_start=-math.pi / 2,
                    p0=2.0e5, T0=340.0, T_wall0=450.0, params=None, name="test_bed"):
    """Build the test-bed model; the cylinder is ``cyl``, the walls ``wall_<part>``.

    ``phi_start`` [rad from firing TDC] is the crank angle at t = 0; the default,
    mid compression with the valves shut and before injection, is a quiet point
    to start (and to close a periodic cycle).  Without walls but with heat
    transfer, the wall surfaces are held at ``T_wall0``.
    """
    gas = DieselGas()
    model = Model(name)
    dyno = model.add(ConstantSpeed("dyno", speed_rpm * RPM, phi0=phi_start))
    cyl = model.add(Cylinder("cyl", gas, params=params, heat_transfer=heat_transfer,
                             co_equilibrium=co_equilibrium, p0=p0, T0=T0))
    inj = model.add(Injector("inj", mass=fuel_mass, params=params))
    model.connect(dyno.flange, cyl.crank)
    model.connect(dyno.flange, inj.crank)
    model.connect(inj.fuel, cyl.fuel)
    if valves:
        inlet = model.add(GasBoundary("inlet", gas, p_intake, T_intake, [0.0]))
        exhaust = model.add(GasBoundary("exhaust", gas, p_exhaust, T_exhaust, [f_exhaust]))
        for kind, boundary, port, jet in (("inlet", inlet, cyl.intake, cyl.jet_intake),
                                          ("exhaust", exhaust, cyl.exhaust, cyl.jet_exhaust)):
            v = model.add(Valve(f"{kind}_valve", gas, kind, params=params))
            model.connect(dyno.flange, v.crank)
            model.connect(boundary.gas, v.port_a)
            model.connect(v.port_b, port)
            model.connect(v.jet, jet)
    else:
        for jet in (cyl.jet_intake, cyl.jet_exhaust):
            src = model.add(Constant(f"no_{jet.name}", 0.0, "W"))
            model.connect(src.out, jet)
    if heat_transfer:
        from engine_model.cylinder.wall_column import CylinderWall, FixedTemperature

        areas = wall_areas(params)
        for part in WALLS:
            if walls:
                w = model.add(CylinderWall(f"wall_{part}", part, areas[part], T0=T_wall0,
                                           params=params))
                model.connect(getattr(cyl, part), w.heat)
            else:
                fixed = model.add(FixedTemperature(f"wall_{part}", T_wall0))
                model.connect(getattr(cyl, part), fixed.heat)
    return model


def cycle_period(speed_rpm):
    """Duration of one 720 deg cycle [s]."""
    return 4.0 * math.pi / (speed_rpm * RPM)
