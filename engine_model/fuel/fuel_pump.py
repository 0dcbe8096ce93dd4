"""Fuel pump (map form): rack position to fuel per cycle and per cylinder."""
from __future__ import annotations

from engine_model.core.component import Component
from engine_model.core.connectors import Flange, RealInput, RealOutput

SPEED_COEFFICIENT = 0.2


def speed_factor(w, w_ref, k_N=SPEED_COEFFICIENT):
    """Delivery at full rack relative to its value at w_ref."""
    return 1.0 + k_N * (w - w_ref) / w_ref


def rack_for_fuel(fuel, w, rack_dead, fuel_full, w_ref, k_N=SPEED_COEFFICIENT):
    """The rack that delivers ``fuel`` [kg] per cylinder and cycle at speed w."""
    return rack_dead + fuel / (fuel_full * speed_factor(w, w_ref, k_N)) * (1.0 - rack_dead)


class FuelPumpMap(Component):
    """Steady pump characteristic: fuel per cylinder per cycle, linear in the rack.

    m_f = m_full (rack - rack_0) / (1 - rack_0) (1 + k_N (w - w_ref) / w_ref)

    (rack_0: dead travel, where delivery starts), from the fuel_pump.map table
    of the engine file.  The speed factor k_N is the jerk pump's speed effect
    (delivery per stroke rises with speed as the spill ports throttle less),
    grade D: 0.2 makes the full-load curve pass through both of the paper's
    figures (236 kW at 1500 rpm, 1520 N m at 1250 rpm) with the shipped maps.  Each
    cylinder's injector samples this command at its own injection, so the
    cylinders receive different fuel when the rack moves (paper, "Multi-cylinder
    engine modeling").  The detailed pump-line-injector model replaces this
    component.
    """

    def __init__(self, name, rack_dead=0.05, fuel_full=1.9e-4, w_ref=130.9,
                 speed_coefficient=SPEED_COEFFICIENT, grade="D",
                 source="engine-data.md section 8"):
        super().__init__(name)
        self.parameter("w_ref", w_ref, "rad/s", (10.0, 1000.0),
                       "speed at which full rack gives fuel_full", grade, source)
        self.parameter("k_N", speed_coefficient, "1", (-1.0, 1.0),
                       "relative change of delivery per relative change of speed", "D",
                       "calibrated to the paper's full-load figures")
        self.parameter("rack_dead", rack_dead, "1", (0.0, 0.5), "rack at which delivery starts",
                       grade, source)
        self.parameter("fuel_full", fuel_full, "kg", (1e-6, 1e-3),
                       "fuel per cylinder per cycle at full rack", grade, source)
        self.rack = self.port(RealInput("rack", "1"))
        self.crank = self.port(Flange("crank"))
        self.fuel_cmd = self.port(RealOutput("fuel_cmd", "kg", nominal=1e-4))

    def equations(self, s, eq):
        frac = (s.rack.value - s.rack_dead) / (1.0 - s.rack_dead)
        eq.define(s.fuel_cmd.value, s.fuel_full * frac * speed_factor(s.crank.w, s.w_ref, s.k_N))
        eq.define(s.crank.tau, 0.0)
