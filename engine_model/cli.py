"""Command line: ``engine-model`` (also ``python -m engine_model``).

    engine-model run SCENARIO --out DIR [--set path=value ...] [--force]
    engine-model steady --speed RPM --load FRACTION [--out DIR] [--set path=value ...]
    engine-model full-load --out DIR [--speeds 1000,1100,...]
    engine-model demo --out DIR

Errors in input files end with exit status 2 and a message naming the file,
the key and the value (a traceback only with --debug).
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path


def _parser():
    p = argparse.ArgumentParser(prog="engine-model",
                                description="Transient simulation of a turbocharged diesel "
                                            "engine (Rakopoulos and Giakoumis)")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a scenario (a load-change transient)")
    r.add_argument("scenario", type=Path, help="scenario file (TOML), e.g. "
                   "scenarios/load_increase_10_75.toml")
    r.add_argument("--out", type=Path, default=None, help="output directory")
    r.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="override a scenario or engine parameter by dotted path")
    r.add_argument("--force", action="store_true", help="replace an existing output directory")
    r.add_argument("--quiet", action="store_true", help="no progress output")
    s = sub.add_parser("steady", help="steady operating point at a speed and load")
    s.add_argument("--speed", type=float, required=True, help="engine speed [rpm]")
    s.add_argument("--load", type=float, required=True,
                   help="load as a fraction of the full-load torque at that speed [-]")
    s.add_argument("--out", type=Path, default=None, help="output directory for steady.json")
    s.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="override an engine parameter by dotted path")
    s.add_argument("--quiet", action="store_true")
    f = sub.add_parser("full-load", help="the full-load curve (table, JSON and figure)")
    f.add_argument("--out", type=Path, default=Path("results/full_load"))
    f.add_argument("--speeds", default="1000,1100,1200,1250,1300,1400,1500",
                   help="speeds [rpm], comma separated")
    f.add_argument("--quiet", action="store_true")
    d = sub.add_parser("demo", help="demonstrate the modelling core (torsional chain, blow-down)")
    d.add_argument("--out", type=Path, default=Path("results/demo"), help="output directory")
    return p


def _log(quiet):
    if quiet:
        return lambda msg: None
    return lambda msg: print(msg, file=sys.stderr, flush=True)


class _Staging:
    """Write into a temporary directory beside ``out``; move it into place when complete."""

    def __init__(self, out: Path, force: bool):
        self.out = out
        if out.exists() and any(out.iterdir()) and not force:
            raise FileExistsError(f"output directory {out} exists and is not empty "
                                  "(use --force to replace it)")
        out.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))

    def commit(self):
        if self.out.exists():
            old = self.out.with_name(f".{self.out.name}.old.{os.getpid()}")
            self.out.rename(old)
            self.tmp.rename(self.out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            self.tmp.rename(self.out)

    def abandon(self):
        shutil.rmtree(self.tmp, ignore_errors=True)


def cmd_run(args):
    from .config.scenario import apply_sets, load_scenario
    from .engine import report
    from .engine.transient import run_transient

    scenario = load_scenario(args.scenario)
    if args.set:
        scenario = apply_sets(scenario, args.set)
    _check_models(scenario.models)
    out = args.out or scenario.output_dir
    stage = _Staging(out, args.force)
    log = _log(args.quiet)
    started = time.perf_counter()
    try:
        n_cyl = scenario.engine.cylinders_active
        res = run_transient(scenario.parameters, speed_rpm=scenario.run.initial_speed_rpm,
                            load_initial=scenario.run.initial_load_fraction,
                            load_profile=scenario.load_fraction, cycles=scenario.run.cycles,
                            log=None if sys.stderr.isatty() and not args.quiet else log,
                            n_cylinders=n_cyl, stall_rpm=300.0, overspeed_rpm=3000.0,
                            friction=scenario.models.friction,
                            crankshaft=scenario.models.crankshaft,
                            connecting_rod=scenario.models.connecting_rod)
        wall = time.perf_counter() - started
        rows = res.cycles
        engine_time = float(res.trace["time"][-1]) if res.trace else 0.0
        summary = report.summarise(rows, scenario.run.initial_speed_rpm, engine_time, wall,
                                   res.complete, res.reason)
        summary["scenario"] = str(args.scenario)
        summary["sets"] = list(args.set)
        summary["steady_initial"] = {k: round(float(v), 6) for k, v in
                                     res.initial.performance.items()}
        report.write_json(summary, stage.tmp / "summary.json")
        report.write_cycles_csv(rows, stage.tmp / "cycles.csv")
        report.write_trace_h5(res, stage.tmp / "trace.h5")
        report.plot_cycles(rows, stage.tmp, title=scenario.description)
        stage.commit()
    except BaseException:
        stage.abandon()
        raise
    print(f"{summary['outcome']}: {summary['cycles']} cycles, speed {summary['speed_initial_rpm']:.1f}"
          f" -> min {summary['speed_min_rpm']:.1f} -> final {summary['speed_final_rpm']:.1f} rpm"
          f" (droop max {summary['droop_max_rpm']:.1f}, final {summary['droop_final_rpm']:.1f} "
          f"rpm); results in {out}/")
    return 0 if res.complete else 1


def _check_models(models):
    from .engine.assembly import CONNECTING_ROD_MODELS, CRANKSHAFT_MODELS

    allowed = {"friction": ("mean_fmep", "detailed"), "crankshaft": CRANKSHAFT_MODELS,
               "connecting_rod": CONNECTING_ROD_MODELS, "fuel_system": ("map",)}
    for key, ok in allowed.items():
        val = getattr(models, key)
        if val not in ok:
            raise ValueError(f"models.{key} = {val!r} is not available yet in this version "
                             f"(available: {', '.join(ok)})")


def _parameters(sets):
    from .config.parameter_set import load_parameter_set

    params = load_parameter_set()
    if sets:
        over = {}
        for item in sets:
            if "=" not in item:
                raise ValueError(f"--set {item!r}: expected PATH=VALUE")
            k, v = item.split("=", 1)
            over[k.strip()] = float(v)  # SI value; the scenario files take units
        params = params.with_overrides(over, origin="--set")
    return params


def cmd_steady(args):
    from .engine import report
    from .engine.steady import solve_steady

    params = _parameters(args.set)
    state = solve_steady(params, args.speed, args.load, log=_log(args.quiet))
    perf = state.performance
    keys = ["brake_torque_Nm", "brake_power_kW", "bmep_bar", "bsfc_g_per_kWh", "air_fuel_ratio",
            "boost_pressure_bar", "turbocharger_speed_rpm", "p_max_bar", "exhaust_temperature_K"]
    for k in keys + [k for k in perf if k not in keys]:
        print(f"{k:>28s}: {perf[k]:.6g}")
    out = {k: round(float(v), 6) for k, v in perf.items()}
    out.update(load_fraction=args.load, converged=state.converged, cycles=state.cycles)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        report.write_json(out, args.out / "steady.json")
        print(f"written {args.out / 'steady.json'}")
    return 0 if state.converged else 1


def cmd_full_load(args):
    from .engine.full_load import full_load_curve

    speeds = [float(s) for s in args.speeds.split(",")]
    full_load_curve(speeds, args.out, log=_log(args.quiet))
    print(f"results written to {args.out}/")
    return 0


def main(argv=None):
    args = _parser().parse_args(argv)
    try:
        if args.command == "demo":
            from . import demo

            demo.run(args.out)
            print(f"results written to {args.out}/")
            return 0
        return {"run": cmd_run, "steady": cmd_steady, "full-load": cmd_full_load}[args.command](args)
    except KeyboardInterrupt:
        print("engine-model: interrupted; earlier results were left as they were", file=sys.stderr)
        return 130
    except (ValueError, KeyError, OSError) as err:
        if args.debug:
            raise
        print(f"engine-model: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
