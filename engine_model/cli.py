"""Command line: ``engine-model`` (also ``python -m engine_model``).

    engine-model run SCENARIO --out DIR [--set path=value ...] [--force]
    engine-model steady --speed RPM --load FRACTION [--out DIR] [--set path=value ...]
    engine-model full-load --out DIR [--speeds 1000,1100,...]
    engine-model demo --out DIR

Exit status: 0 a complete run; 1 a run that ended early (integrator failure,
stall, over-speed: its partial results are written, marked ``"complete": false``);
2 an error in the input (a message naming the file, the key and the value); 3 any
other failure (a message naming what failed); 130 interrupted (Ctrl-C: earlier
results untouched).  A traceback only with --debug.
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
    r.add_argument("--max-steps", type=int, default=20000, metavar="N",
                   help="IDAS steps allowed per engine cycle (default 20000); a failure ends "
                        "the run cleanly with its partial results")
    r.add_argument("--steady-cycles", type=int, default=40, metavar="N",
                   help="cycles allowed for the initial steady state (default 40); fewer give "
                        "a rough start for quick checks")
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

    def kept_message(self):
        """What an interrupted or failed run left behind, for the user."""
        if self.out.exists():
            return f"{self.out} was left as it was (earlier results kept)"
        return f"nothing was written to {self.out}"


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a run, carrying what was kept."""


class StepFailed(RuntimeError):
    """A step of a command failed outside the input checks; the message names the step."""


def cmd_run(args):
    from engine_model.config.scenario import apply_sets, load_scenario
    from engine_model.core.simulate import IntegrationError
    from engine_model.output import report
    from engine_model.simulation.steady import solve_steady
    from engine_model.simulation.transient import run_transient

    scenario = load_scenario(args.scenario)
    if args.set:
        scenario = apply_sets(scenario, args.set)
    _check_models(scenario.models)
    if args.max_steps < 1 or args.steady_cycles < 1:
        raise ValueError("--max-steps and --steady-cycles must be at least 1")
    out = args.out or scenario.output_dir
    stage = _Staging(out, args.force)
    log = _log(args.quiet)
    started = time.perf_counter()
    started_utc = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    step = "the initial steady state"
    try:
        n_cyl = scenario.engine.cylinders_active
        run = scenario.run
        models = scenario.models
        try:
            steady = solve_steady(scenario.parameters, run.initial_speed_rpm,
                                  run.initial_load_fraction, log=log, n_cylinders=n_cyl,
                                  friction=models.friction,
                                  connecting_rod=models.connecting_rod,
                                  max_cycles=args.steady_cycles)
            if not steady.converged:
                log(f"engine-model: warning: the initial steady state did not converge in "
                    f"{steady.cycles} cycles; the run starts from its last cycle")
            step = "the transient"
            res = run_transient(scenario.parameters, speed_rpm=run.initial_speed_rpm,
                                load_initial=run.initial_load_fraction,
                                load_profile=scenario.load_fraction, cycles=run.cycles,
                                log=None if sys.stderr.isatty() and not args.quiet else log,
                                n_cylinders=n_cyl, stall_rpm=300.0, overspeed_rpm=3000.0,
                                friction=models.friction, crankshaft=models.crankshaft,
                                connecting_rod=models.connecting_rod, steady=steady,
                                max_num_steps=args.max_steps)
        except IntegrationError as err:
            from engine_model.simulation.transient import _idas_message

            raise StepFailed(f"{step} of {args.scenario} could not be integrated "
                             f"(IDAS: {_idas_message(err)})") from err
        step = "writing the results"
        rows = res.cycles
        engine_time = float(res.trace["time"][-1]) if res.trace else 0.0
        summary = report.summarise(rows, run.initial_speed_rpm, engine_time, res.complete,
                                   res.reason, res.extra.get("failure"))
        summary["scenario"] = str(args.scenario)
        summary["sets"] = list(args.set)
        summary["steady_initial"] = {k: round(float(v), 6) for k, v in
                                     res.initial.performance.items()}
        summary["steady_initial_converged"] = bool(res.initial.converged)
        # the configured shaft's torsional natural frequencies (none for the rigid one)
        from engine_model.crank.crankshaft import natural_frequencies

        summary["crankshaft"] = scenario.models.crankshaft
        summary["torsional_natural_frequencies_Hz"] = [
            round(f, 6) for f in natural_frequencies(scenario.parameters,
                                                     scenario.models.crankshaft,
                                                     n_cylinders=scenario.engine.cylinders_active)]
        if not res.initial.converged:
            summary["warnings"].insert(0, f"initial steady state not converged in "
                                          f"{res.initial.cycles} cycles")
        for w in summary["warnings"]:
            log(f"engine-model: warning: {w}")
        report.write_json(summary, stage.tmp / "summary.json")
        report.write_cycles_csv(rows, stage.tmp / "cycles.csv")
        if res.trace:
            report.write_trace_h5(res, stage.tmp / "trace.h5")
        report.plot_cycles(rows, stage.tmp, title=scenario.description)
        # what differs from run to run (wall time, dates, versions) stays out of summary.json
        report.write_json(_run_info(args, started, started_utc, res), stage.tmp / "run_info.json")
        stage.commit()
    except KeyboardInterrupt:
        stage.abandon()
        raise Interrupted(f"interrupted; {stage.kept_message()}; the unfinished run in "
                          f"{stage.tmp} was removed") from None
    except BaseException as err:
        stage.abandon()
        if isinstance(err, Exception) and not isinstance(err, (ValueError, KeyError, OSError,
                                                               StepFailed)):
            text = str(err).strip().splitlines()
            raise StepFailed(f"{step} of {args.scenario} failed: {type(err).__name__}"
                             f"{': ' + text[-1] if text else ''} (--debug shows the traceback)"
                             ) from err
        raise
    if not rows:
        print(f"{summary['outcome']}: no complete cycle ({summary['reason']}); partial results "
              f"in {out}/ (summary.json marked incomplete)")
    else:
        print(f"{summary['outcome']}: {summary['cycles']} cycles, speed "
              f"{summary['speed_initial_rpm']:.1f} -> min {summary['speed_min_rpm']:.1f} -> "
              f"final {summary['speed_final_rpm']:.1f} rpm (droop max "
              f"{summary['droop_max_rpm']:.1f}, final {summary['droop_final_rpm']:.1f} rpm); "
              f"results in {out}/")
    if not res.complete:
        print(f"engine-model: the run ended early: {summary['reason']}; the results written "
              f"to {out}/ cover the cycles before (summary.json: \"complete\": false)",
              file=sys.stderr)
    return 0 if res.complete else 1


def _run_info(args, started, started_utc, res):
    """Wall time, dates and versions of a run (run_info.json; not part of summary.json)."""
    import platform

    import casadi
    import numpy

    return {"started_utc": started_utc,
            "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "wall_time_s": round(time.perf_counter() - started, 3),
            "transient_wall_time_s": round(float(res.extra.get("wall_time_s", 0.0)), 3),
            "steady_wall_time_s": round(float(res.initial.wall_time_s), 3),
            "command": ["engine-model", *sys.argv[1:]],
            "python": platform.python_version(), "casadi": casadi.__version__,
            "numpy": numpy.__version__}


def _check_models(models):
    from engine_model.engine.assembly import CONNECTING_ROD_MODELS, CRANKSHAFT_MODELS

    allowed = {"friction": ("mean_fmep", "detailed"), "crankshaft": CRANKSHAFT_MODELS,
               "connecting_rod": CONNECTING_ROD_MODELS, "fuel_system": ("map",)}
    for key, ok in allowed.items():
        val = getattr(models, key)
        if val not in ok:
            raise ValueError(f"models.{key} = {val!r} is not available yet in this version "
                             f"(available: {', '.join(ok)})")


def _parameters(sets):
    from engine_model.parameters.parameter_set import load_parameter_set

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
    from engine_model.output import report
    from engine_model.simulation.steady import solve_steady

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
    from engine_model.simulation.full_load import full_load_curve

    speeds = [float(s) for s in args.speeds.split(",")]
    full_load_curve(speeds, args.out, log=_log(args.quiet))
    print(f"results written to {args.out}/")
    return 0


def main(argv=None):
    args = _parser().parse_args(argv)
    try:
        if args.command == "demo":
            from engine_model.studies import demo

            demo.run(args.out)
            print(f"results written to {args.out}/")
            return 0
        return {"run": cmd_run, "steady": cmd_steady, "full-load": cmd_full_load}[args.command](args)
    except KeyboardInterrupt as err:
        msg = str(err) if isinstance(err, Interrupted) else (
            "interrupted; earlier results were left as they were")
        print(f"engine-model: {msg}", file=sys.stderr)
        return 130
    except (ValueError, KeyError, OSError) as err:
        if args.debug:
            raise
        msg = err.args[0] if isinstance(err, KeyError) and err.args else err
        print(f"engine-model: error: {msg}", file=sys.stderr)
        return 2
    except StepFailed as err:
        if args.debug:
            raise
        print(f"engine-model: error: {err}", file=sys.stderr)
        return 3
    except Exception as err:  # anything else: name the command and the error, no traceback
        if args.debug:
            raise
        print(f"engine-model: error in '{args.command}': {type(err).__name__}: "
              f"{str(err).splitlines()[-1] if str(err) else ''} (rerun with --debug for the "
              f"traceback)", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
