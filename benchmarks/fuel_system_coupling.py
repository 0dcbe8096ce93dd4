"""What the pump-line-nozzle systems cost inside the engine DAE (issue 16, coupling question).

    cd <checkout> && .venv/bin/python benchmarks/fuel_system_coupling.py   # about 2 minutes

Integrates the six-cylinder engine in dyno mode (1250 rpm, uncompiled, rtol 3e-6 / atol 3e-8)
over one 720 deg cycle from its start values, first alone, then with six PumpLineNozzle systems
in the same DAE: driven by the crank at their cylinders' phases (full rack), injecting into their
cylinders' pressure.  They do not feed the combustion (the coupling is not built), so the figure is
the cost of carrying the lines' fast dynamics in the engine's integration, nothing else; the
injected masses of this one cycle are not meaningful (every pump starts at its cam phase with
the line at 50 bar).  Compare with one system integrated on its own (benchmarks/fuel_system.py).
"""
from __future__ import annotations

import math
import time

import numpy as np

from engine_model.core.flatten import flatten
from engine_model.core.signals import Constant
from engine_model.core.simulate import Simulator
from engine_model.engine.assembly import build_engine
from engine_model.fuel.injection import simulate_injection
from engine_model.fuel.pump_line_nozzle import PumpLineNozzle
from engine_model.parameters import default_parameter_set

SPEED_RPM = 1250.0


def engine_cycle(params, with_fuel_systems):
    model = build_engine(params, mode="dyno", speed_rpm=SPEED_RPM, fuel0=1.9e-4)
    if with_fuel_systems:
        model.add(Constant("rack_fixed", 1.0))
        for name, comp in list(model.children.items()):
            if name.startswith("inj"):
                c = name[3:]
                pln = model.add(PumpLineNozzle(f"pln{c}", params,
                                               offset=comp.parameters["offset"].value,
                                               p_line=5e6, use_cylinder_input=True))
                model.connect(model.children["crank"].flange, pln.crank)
                model.connect(model.rack_fixed.out, pln.rack)
                model.connect(model.children[f"cyl{c}"].pressure, pln.cylinder_pressure)
    dae = flatten(model)
    period = 4 * math.pi / (SPEED_RPM * 2 * math.pi / 60)
    sim = Simulator(dae, np.linspace(0.0, period, 721), outputs=["crank.flange.w"], rtol=3e-6,
                    atol=3e-8)
    res = sim.run()
    st = sim.F.stats()
    return {"states": len(dae.x), "wall_s": res.wall_time, "steps": int(st["nsteps"]),
            "residual_evaluations": int(st["nfevals"])}


def main():
    params = default_parameter_set()
    alone = engine_cycle(params, False)
    print(f"engine alone:               {alone}", flush=True)
    inside = engine_cycle(params, True)
    print(f"engine + 6 fuel systems:    {inside}", flush=True)
    started = time.perf_counter()
    walls = [simulate_injection(params, rack=1.0, speed_rpm=SPEED_RPM).injections[0].wall_time
             for _ in range(6)]
    print(f"6 fuel systems one by one:  {sum(walls):.2f} s IDAS wall "
          f"({time.perf_counter() - started:.2f} s with set-up)")
    print(f"inside the engine DAE: {inside['wall_s'] / alone['wall_s']:.0f} x the engine's cycle; "
          f"separately: {sum(walls) / alone['wall_s']:.1f} x")


if __name__ == "__main__":
    main()
