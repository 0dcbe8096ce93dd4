"""The steady start's torque derivative with respect to the oil temperature against central
differences of shrinking step (issue 15, acceptance 1: why the oil temperature's differences
need steps below 0.1 K).

    python benchmarks/oil_temperature_steps.py [--steps 1e-2,...,1e-5] [--out FILE]

The dynamometer engine of the re-solved start (detailed friction, 1180 rpm, 10 % load) as
``calibration.steady_derivatives.SteadyStartBed`` polishes it (IDAS rtol 1e-8 / atol 1e-10,
periodic Newton to 3e-7, fuel to 1e-7 of the load torque).  At that periodic state and fuel:

* the theorem's dT/dT_oil (``StartDerivatives.torque_parameters``: IDAS forward sensitivities
  of the cycle, the cycle-mean brake torque's derivative at fixed fuel), and dT/df;
* central differences of the same cycle-mean torque, one cycle from the same periodic state and
  fuel, with the oil temperature at T (1 +- h) for every relative step h; the periodic state
  itself does not move with the oil temperature at fixed speed and fuel (the theorem's
  state part is exactly zero), so one cycle is the whole function;
* the start's fuel derivative -(dT/dT_oil) / (dT/df).

Prints a table and writes JSON (default ``benchmarks/oil_temperature_steps.json``).  About
two minutes with the compiled model in the cache.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np

from engine_model.calibration.steady_derivatives import SteadyStartBed
from engine_model.engine.options import ModelOptions
from engine_model.parameters import load_parameter_set
from engine_model.simulation import Simulation, SolverSettings

NAME = "friction.oil.temperature"
SPEED, LOAD = 1180.0, 0.10


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", default="1e-2,5e-3,2.5e-3,1e-3,3e-4,1e-4,3e-5,1e-5",
                    help="relative steps h of the oil temperature")
    ap.add_argument("--out", type=Path, default=HERE / "oil_temperature_steps.json")
    a = ap.parse_args(argv)
    started = time.perf_counter()
    params = load_parameter_set()
    sim = Simulation(params, ModelOptions(friction="detailed"),
                     SolverSettings(compiled="auto", rtol=1e-7, atol=1e-9, steady_cache=True))
    steady = sim.steady(SPEED, LOAD)
    ssb = SteadyStartBed(sim, steady, [NAME], rtol=1e-8, atol=1e-10, newton_tol=3e-7,
                         torque_tol=1e-7)
    sd = ssb.derivatives()
    T_p, T_f = float(sd.torque_parameters[0]), float(sd.torque_fuel)
    state, ev = ssb.solve()
    bed = ssb.bed
    fuel = state.fuel_per_cylinder_kg
    point = ssb._point(fuel)
    fuel_in, _ = bed.fuel_of(point, {})
    pb = bed._pb(point)
    plain, _, _ = bed._cycle_functions(4.0 * math.pi / pb[0])
    xs = np.array(ev.extra["warm_start"]["x"], dtype=float)
    n, nc, N = len(bed.periodic), len(bed.cylinders), bed.N
    T_oil = params.value(NAME)

    def torque(value):
        out = np.array(plain(xs, bed.theta_of({NAME: value}), fuel_in, pb)[1]).ravel()
        return float(out[n + nc * N:n + (nc + 1) * N].mean())  # the cycle-mean brake torque

    T0 = torque(T_oil)
    rows = []
    print(f"oil temperature {T_oil:.2f} K, fuel {fuel * 1e6:.6f} mg, brake torque {T0:.6f} N m")
    print(f"theorem: dT/dT_oil {T_p:.7e} N m/K, dT/df {T_f:.6e} N m/kg, d fuel/dT_oil "
          f"{-T_p / T_f:.6e} kg/K")
    print(f"{'h':>8} {'step [K]':>9} {'central dT/dT_oil [N m/K]':>26} {'vs theorem':>11} "
          f"{'even part [N m]':>16}")
    for h in (float(s) for s in a.steps.split(",")):
        tp, tm = torque(T_oil * (1 + h)), torque(T_oil * (1 - h))
        d = (tp - tm) / (2 * h * T_oil)
        rows.append({"h": h, "step_K": h * T_oil, "central_difference": d,
                     "relative_to_theorem": d / T_p - 1, "even_part_Nm": (tp + tm) / 2 - T0})
        print(f"{h:8.1e} {h * T_oil:9.4f} {d:26.7e} {100 * (d / T_p - 1):+10.3f}% "
              f"{(tp + tm) / 2 - T0:16.3e}", flush=True)
    report = {"name": NAME, "value_K": T_oil, "fuel_kg": fuel, "brake_torque_Nm": T0,
              "theorem": {"dT_dToil_Nm_per_K": T_p, "dT_dfuel_Nm_per_kg": T_f,
                          "dfuel_dToil_kg_per_K": -T_p / T_f},
              "central_differences": rows, "wall_s": time.perf_counter() - started,
              "started": time.strftime("%Y-%m-%dT%H:%M:%S")}
    a.out.write_text(json.dumps(report, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
