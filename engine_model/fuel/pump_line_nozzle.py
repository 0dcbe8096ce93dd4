"""One cylinder's pump-line-nozzle injection system, and a test bench to run it alone.

:class:`PumpLineNozzle` joins, in the order the fuel flows:

    JerkPump.outlet -- DeliveryValve -- valve holder (FuelVolume) -- HighPressurePipe
        -- nozzle chamber (FuelVolume) -- InjectorNozzle -> cylinder

Every volume carries its fuel mass, so the system's fuel balance is exact; the
accumulators ``pump.plunger.displaced``, ``pump.barrel.spilled`` and
``nozzle.injected`` integrate the flows across its boundary, and with the
compression mass stored in the volumes (:func:`stored_excess`) they close

    displaced = injected + spilled + change of sum((rho_i - rho0) V_i)

(the needle's own displacement rho0 A_g y vanishes once it is back on its seat).
Cavitation is lumped: a volume's pressure does not fall below the vapour pressure and
the fuel it lacks is its vapour cavity (:func:`.properties.cavitating_pressure`).
Not modelled: leakage past plunger and needle,
the valve holder's and nozzle holder's passages as separate volumes, unsteady pipe
friction.
"""
from __future__ import annotations

import math

from engine_model.core.component import Component, Model, System
from engine_model.core.connectors import Flange
from engine_model.core.signals import ExternalInput
from engine_model.fuel.delivery_valve import DeliveryValve
from engine_model.fuel.fuel_volume import FuelVolume
from engine_model.fuel.injector_nozzle import InjectorNozzle
from engine_model.fuel.jerk_pump import JerkPump
from engine_model.fuel.parameters import detailed
from engine_model.fuel.pipe import HighPressurePipe

#: the fuel volumes of a :class:`PumpLineNozzle`, by their paths inside it
VOLUMES = ("pump.chamber", "holder", "nozzle_chamber")


class PumpLineNozzle(System):
    """Pump element, delivery valve, line and injector of one cylinder.

    Ports: ``crank`` (flange: crank angle and speed; the cam turns at half speed),
    ``rack`` (signal) and, with ``use_cylinder_input``, ``cylinder_pressure`` (signal, Pa:
    the gas the nozzle injects into).  ``offset`` is the crank angle of the cylinder's firing TDC;
    ``p_line`` the initial pressure of valve holder, pipe and nozzle (the residual
    pressure of a previous injection), the pump chamber starting at the gallery's.
    """

    def __init__(self, name, params=None, offset=0.0, p_line=5e6, use_cylinder_input=False,
                 cells=None):
        super().__init__(name)
        self.add(JerkPump("pump", params, offset))
        self.add(DeliveryValve("valve", params))
        self.add(FuelVolume("holder", detailed(params, "valve.holder_volume"), p_line, params,
                            "valve holder"))
        self.add(HighPressurePipe("pipe", params, p_line, cells))
        self.add(FuelVolume("nozzle_chamber", detailed(params, "nozzle.chamber_volume"),
                            p_line, params, "nozzle chamber"))
        self.add(InjectorNozzle("nozzle", params, use_input=use_cylinder_input))
        self.connect(self.pump.outlet, self.valve.inlet)
        self.connect(self.valve.outlet, self.holder.fluid)
        self.connect(self.pipe.inlet, self.holder.fluid)
        self.connect(self.pipe.outlet, self.nozzle_chamber.fluid)
        self.connect(self.nozzle.inlet, self.nozzle_chamber.fluid)
        self.expose("crank", self.pump.crank)
        self.expose("rack", self.pump.rack)
        if use_cylinder_input:
            self.expose("cylinder_pressure", self.nozzle.cylinder_pressure)


class CamDrive(Component):
    """Drives the pump at the crank speed ``speed`` (an input of the model, rad/s).

    dphi/dt = speed; phi is the crank angle (the pump's cam angle is phi / 2).
    """

    def __init__(self, name, phi0=0.0, speed=130.9):
        super().__init__(name)
        self.input("speed", "rad/s", "crank speed driving the pump", start=speed, nominal=100.0)
        self.state("phi", phi0, "rad", nominal=1.0, meaning="crank angle")
        self.flange = self.port(Flange("flange"))

    def equations(self, s, eq):
        eq.der(s.phi, s.speed)
        eq.define(s.flange.phi, s.phi)
        eq.define(s.flange.w, s.speed)


class InjectionTestBench(Model):
    """A pump-line-nozzle system on a test bench: driven speed, rack and back pressure
    as inputs (``drive.speed``, ``rack.value``), the injector into ``nozzle.p_cyl``."""

    def __init__(self, params=None, phi0=0.0, p_line=5e6, cells=None):
        super().__init__("bench")
        self.add(CamDrive("drive", phi0))
        self.add(ExternalInput("rack", 1.0, "1", "pump rack position (fraction of travel)"))
        self.add(PumpLineNozzle("fuel", params, 0.0, p_line, cells=cells))
        self.connect(self.drive.flange, self.fuel.crank)
        self.connect(self.rack.out, self.fuel.rack)


def stored_excess(result, prefix, pipe_cells, params=None):
    """sum((rho_i - rho0) V_i) [kg] over the volumes of a simulated system, from the
    densities and volumes in ``result`` (``prefix``: the system's path plus a dot).

    Densities rather than pressures: a cavitating volume holds less fuel than its
    (floored) pressure says, and the balance must count what it holds."""
    import numpy as np

    from engine_model.parameters.declare import lookup

    rho0 = lookup(params, "injection.fuel_density").value
    total = 0.0
    for vol in VOLUMES:
        total = total + (result[f"{prefix}{vol}.rho"] - rho0) * result[f"{prefix}{vol}.V"]
    L, d = detailed(params, "pipe_length"), detailed(params, "pipe_diameter")
    v_cell = math.pi / 4.0 * d ** 2 * L / pipe_cells
    for i in range(pipe_cells):
        total = total + (result[f"{prefix}pipe.rho[{i}]"] - rho0) * v_cell
    return np.asarray(total)
