"""Report of the pump-line-nozzle fuel system on its own (issue 16).

    cd <checkout> && .venv/bin/python benchmarks/fuel_system.py [--out DIR] [--quick]

Prints the fuelling curve (fuel per injection against rack and speed, with start,
duration, peak pressure and residual pressure of each injection), the fuel balance and
the wall time of each injection simulation, and writes to ``--out`` (default
``benchmarks/fuel_system_out/``): ``fuelling.csv``, ``fuel_system.json`` and the
injection-rate and pressure diagrams at three loads, ``injection_<rack>.png``.

Each point runs two pump cycles from a line pressure of 50 bar and reports the second
(which starts from the residual state the first left), uncompiled, one at a time.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import time
from pathlib import Path

import numpy as np

from engine_model.fuel.injection import DEG, simulate_injection
from engine_model.parameters import default_parameter_set

RACKS = (0.2, 0.4, 0.6, 0.8, 1.0)
SPEEDS = (1000.0, 1250.0, 1500.0)
LOADS = (0.4, 0.6, 1.0)  # racks of the diagrams, at 1250 rpm


def diagram(run, rack, speed, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res, theta = run.traces[-1], run.angles[-1] / DEG
    inj = run.injections[-1]
    fig, ax = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    for name, label in (("fuel.pump.chamber.p", "pump chamber"),
                        ("fuel.holder.p", "valve holder (pipe, pump end)"),
                        ("fuel.nozzle_chamber.p", "nozzle chamber (pipe, nozzle end)"),
                        ("fuel.nozzle.p_sac", "sac (below the needle seat)")):
        ax[0].plot(theta, res[name] / 1e5, label=label)
    ax[0].set_ylabel("pressure [bar]")
    ax[0].legend(fontsize=8)
    ax[1].plot(theta, res["fuel.nozzle.rate"] * 1e3)
    ax[1].set_ylabel("injection rate [g/s]")
    ax[2].plot(theta, res["fuel.nozzle.y"] * 1e3, label="needle lift")
    ax[2].plot(theta, res["fuel.valve.x"] * 1e3, label="delivery valve lift")
    ax[2].plot(theta, res["fuel.pump.plunger.h"] * 1e2, label="plunger lift / 10")
    ax[2].set_ylabel("lift [mm]")
    ax[2].set_xlabel("crank angle from the cylinder's firing TDC [deg]")
    ax[2].legend(fontsize=8)
    ax[0].set_xlim(-50, 80)
    fig.suptitle(f"rack {rack:.2f}, {speed:.0f} rpm: {inj.mass * 1e6:.1f} mg, start "
                 f"{inj.start / DEG:.1f} deg, duration {inj.duration / DEG:.1f} deg, "
                 f"peak {inj.peak_pressure / 1e5:.0f} bar")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "fuel_system_out"))
    ap.add_argument("--quick", action="store_true", help="full rack at 1250 rpm only")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params = default_parameter_set()
    need = params.value("fuel_pump.map.fuel")[-1]
    speeds, racks = ((1250.0,), (1.0,)) if args.quick else (SPEEDS, RACKS)
    rows, started = [], time.perf_counter()
    print(f"{'rpm':>6} {'rack':>5} {'fuel mg':>8} {'start deg':>9} {'dur deg':>8} "
          f"{'p_max bar':>9} {'p_res bar':>9} {'balance':>9} {'wall s':>7}")
    for speed in speeds:
        for rack in racks:
            run = simulate_injection(params, rack=rack, speed_rpm=speed, cycles=2, p_line=5e6)
            inj = run.injections[-1]
            row = inj.row()
            row["wall_time_first_cycle_s"] = run.injections[0].wall_time
            rows.append(row)
            print(f"{speed:6.0f} {rack:5.2f} {inj.mass * 1e6:8.1f} {inj.start / DEG:9.2f} "
                  f"{inj.duration / DEG:8.2f} {inj.peak_pressure / 1e5:9.1f} "
                  f"{inj.residual_pressure / 1e5:9.1f} {inj.balance_error:9.1e} "
                  f"{inj.wall_time:7.2f}", flush=True)
            if speed == 1250.0 and any(math.isclose(rack, r) for r in LOADS):
                diagram(run, rack, speed, out / f"injection_{rack:.2f}.png")
    with open(out / "fuelling.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    full = [r for r in rows if r["rack"] == 1.0 and r["speed_rpm"] == 1250.0]
    summary = {
        "rows": rows,
        "full_rack_1250_mg": full[0]["fuel_injected_mg"] if full else None,
        "engine_need_mg": need * 1e6,
        "max_abs_balance_error": max(abs(r["balance_error"]) for r in rows
                                     if not math.isnan(r["balance_error"])),
        "wall_time_per_cycle_s": float(np.mean([r["wall_time_s"] for r in rows])),
        "total_wall_s": time.perf_counter() - started,
    }
    (out / "fuel_system.json").write_text(json.dumps(summary, indent=1))
    if full:
        print(f"full rack, 1250 rpm: {full[0]['fuel_injected_mg']:.1f} mg, the engine's need "
              f"{need * 1e6:.1f} mg ({full[0]['fuel_injected_mg'] / (need * 1e6) - 1:+.1%})")
    print(f"largest |fuel balance error| {summary['max_abs_balance_error']:.1e} of the injected "
          f"mass; mean IDAS wall time per pump cycle {summary['wall_time_per_cycle_s']:.2f} s; "
          f"total {summary['total_wall_s']:.0f} s; figures in {out}")


if __name__ == "__main__":
    main()
