"""The hydraulic port and the orifice law shared by the fuel-system components.

A :class:`HydraulicPort` carries the pressure (potential), the mass flow into the
component (flow) and a *volume* flow variable ``dV``: the volume of fuel space the
component takes from the connected space.  Rigid moving bodies (plunger, delivery
valve, needle) set ``dV`` from their position, a :class:`~.fuel_volume.FuelVolume`
gains the opposite (flows sum to zero over a connection), so every volume knows its
own size without a wall-position signal: V = V0 - sum of what its neighbours take.
Fixed restrictions and the pipe take no volume (``dV = 0``).
"""
from __future__ import annotations

import math

from engine_model.core.connectors import Connector, PortVariable
from engine_model.core.smooth import reg_root


class HydraulicPort(Connector):
    """Fuel port: pressure p, mass flow mdot into the component, volume dV taken by it."""

    kind = "hydraulic"
    variables = (
        PortVariable("p", "potential", "Pa", "absolute fuel pressure", nominal=1e7),
        PortVariable("mdot", "flow", "kg/s", "fuel mass flow into the component", nominal=0.01),
        PortVariable("dV", "flow", "m^3", "fuel space taken by the component's moving parts",
                     nominal=1e-8),
    )


def orifice_flow(cd, area, rho, dp, dp_smooth):
    """Mass flow of an orifice, cd A sqrt(2 rho |dp|) sign(dp) [kg/s].

    The square root is replaced below ``dp_smooth`` by a linear law
    (:func:`engine_model.core.smooth.reg_root`), so the flow is differentiable at dp = 0;
    positive ``dp`` drives flow in the positive direction.
    """
    return cd * area * math.sqrt(2.0) * rho ** 0.5 * reg_root(dp, dp_smooth)
