"""A volume of compressed fuel: the pump chamber, the valve holder, the nozzle chamber."""
from __future__ import annotations

from engine_model.core.component import Component
from engine_model.fuel import properties as fuel
from engine_model.fuel.hydraulics import HydraulicPort
from engine_model.fuel.parameters import declare_fuel


class FuelVolume(Component):
    """Mass balance of a lumped fuel volume whose walls may move.

    State: the excess mass ``m_ex = m - rho0 V0`` over the fuel the reference volume V0
    holds at zero pressure (the mass itself, shifted so its nominal magnitude is that of
    the compression, about 4 % of m at 500 bar).

        dm_ex/dt = sum of port mass flows            (exact: the state is the mass)
        V        = V0 + port.dV                      (moving bodies take -port.dV)
        rho      = (rho0 V0 + m_ex) / V
        p        = p(rho)                            (:func:`.properties.pressure`)

    Carrying mass rather than pressure makes the fuel balance exact up to the
    integrator's Newton tolerance however the walls move, and the pressure follows in
    closed form from the fuel's equation of state.  One port, ``fluid``, which may be connected to
    any number of components (their flows add up at the node).
    """

    def __init__(self, name, volume, p_start=1e5, params=None, meaning="fuel volume",
                 p_nominal=3e7):
        super().__init__(name)
        declare_fuel(self, params, cavitation=True)
        self.parameter("V0", volume, "m^3", (1e-12, 1e-3), f"reference volume of the {meaning}",
                       "D", "see the fuel_pump.detailed parameters")
        rho0, K0, K1 = (self.parameters[k].value for k in ("rho0", "K0", "K1"))
        m_ex0 = (fuel.density(p_start, rho0, K0, K1) - rho0) * volume
        m_nom = rho0 * volume * p_nominal / K0
        self.state("m_ex", m_ex0, "kg", nominal=m_nom,
                   meaning=f"fuel mass in the {meaning} less rho0 V0")
        self.variable("V", "m^3", f"volume of the {meaning}", start=volume, nominal=volume)
        self.variable("rho", "kg/m^3", f"fuel density in the {meaning}", start=rho0,
                      nominal=rho0)
        self.variable("p", "Pa", f"pressure in the {meaning}", start=p_start, nominal=p_nominal)
        self.fluid = self.port(HydraulicPort("fluid"))

    def equations(self, s, eq):
        eq.der(s.m_ex, s.fluid.mdot)
        eq.define(s.V, s.V0 + s.fluid.dV)
        eq.define(s.rho, (s.rho0 * s.V0 + s.m_ex) / s.V)
        eq.define(s.p, fuel.cavitating_pressure(
            fuel.pressure(s.rho, s.rho0, s.K0, s.K1), s.p_vapour, s.cavitation_width))
        eq.define(s.fluid.p, s.p)
