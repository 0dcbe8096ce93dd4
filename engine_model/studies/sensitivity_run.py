"""``engine-model sensitivity``: how much a scenario's speed droop depends on model parameters.

Scenario -> steady start -> :func:`engine_model.simulation.droop_sensitivity.droop_sensitivities`
(IDAS forward or adjoint sensitivities through every cycle of the transient) -> files in ``out``:

* ``sensitivities.json``: ``{"outputs": {OUTPUT: {"value", "unit", "parameters": {NAME:
  {"value", "unit", "derivative", "derivative_unit", "normalised"}}}}, ...}`` with
  ``normalised`` = percent change of the output per percent change of the parameter (both
  in SI: the oil temperature in K);
* ``sensitivities.csv``: the same, one row per output and parameter;
* ``tornado.png``: the normalised sensitivities of the droops, largest first
  (:func:`tornado_figure`, which a notebook can show directly).
"""
from __future__ import annotations

import csv
import math
import time
from pathlib import Path

from engine_model.analysis.droop import droop_outputs
from engine_model.output import writers
from engine_model.output.staging import Staging
from engine_model.simulation import Simulation, SolverSettings
from engine_model.calibration.steady_derivatives import steady_start_derivatives
from engine_model.simulation.droop_sensitivity import (
    DEFAULT_PARAMETERS,
    OUTPUT_UNITS,
    droop_sensitivities,
)

#: outputs in the tornado plot
TORNADO_OUTPUTS = ("droop_max_rpm", "droop_final_rpm")


def add_recovery_time(res, speed_initial_rpm):
    """Add ``recovery_time_s`` and its derivative to ``res`` (a DroopSensitivities): the end
    of the last cycle k outside 1 % of the final speed (analysis.droop), whose derivative is
    d t_k / dp of that cycle, valid while k stays the same (a perturbation that moves a cycle
    across the band's edge makes it jump by a cycle)."""
    out = droop_outputs(speed_initial_rpm, res.speeds_rpm, res.cycle_end_times)
    k = out["recovery_cycles"]
    res.outputs["recovery_time_s"] = out["recovery_time_s"]
    res.derivatives["recovery_time_s"] = {
        n: (float(res.end_time_derivatives[k - 1, j]) if k else 0.0)
        for j, n in enumerate(res.parameters)}
    return out


def recovery_cycles(speed_initial_rpm):
    """``end_times_wanted`` of :func:`droop_sensitivities`: the recovery cycle, whose end time's
    derivative :func:`add_recovery_time` reads."""
    def wanted(speeds_rpm, end_times_s):
        k = droop_outputs(speed_initial_rpm, speeds_rpm, end_times_s)["recovery_cycles"]
        return [k] if k else []
    return wanted


def sensitivity_table(res, scenario_origin="", command=None):
    """The ``sensitivities.json`` dictionary of a :class:`DroopSensitivities`."""
    outputs = {}
    for o, val in res.outputs.items():
        unit = OUTPUT_UNITS[o]
        pars = {}
        for n, d in res.derivatives[o].items():
            pu = res.parameters[n]["unit"]
            pars[n] = {"value": res.parameters[n]["value"], "unit": pu, "derivative": d,
                       "derivative_unit": f"{unit}/({pu})" if pu not in ("", "1") else unit,
                       "normalised": res.normalised(o, n)}
        outputs[o] = {"value": float(val), "unit": unit, "parameters": pars}
    return {"outputs": outputs, "scenario": str(scenario_origin), "method": res.method,
            "initial": res.initial, "cycles": res.cycles,
            "minimum_speed_cycle": res.min_cycle,
            "note": ("derivatives of the cycle-mean speeds (cycle k: crank angles 4 pi (k-1) to "
                     f"4 pi k from the load change) by IDAS {res.method} sensitivities through "
                     "the whole run; droop_max is differentiated as its minimising cycle's droop "
                     "(the envelope); normalised = (d output / d parameter) x parameter / output, "
                     "SI values"),
            "wall_time_s": round(res.wall_time_s, 3),
            **({"command": list(command)} if command else {})}


def write_csv(table, path):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["output", "output_value", "output_unit", "parameter", "parameter_value",
                    "parameter_unit", "derivative", "derivative_unit", "normalised [%/%]"])
        for o, e in table["outputs"].items():
            for n, p in e["parameters"].items():
                w.writerow([o, f"{e['value']:.9g}", e["unit"], n, f"{p['value']:.9g}", p["unit"],
                            f"{p['derivative']:.9g}", p["derivative_unit"],
                            f"{p['normalised']:.6g}"])


def tornado_figure(table, title=""):
    """The tornado plot as a matplotlib Figure (the caller shows, saves or closes it):
    horizontal bars of the normalised sensitivities of the droops (:data:`TORNADO_OUTPUTS`),
    one panel each, largest on top.  ``table``: the :func:`sensitivity_table` dictionary.
    Leaves the matplotlib backend as it is (a notebook keeps its inline figures)."""
    import matplotlib.pyplot as plt

    outs = [o for o in TORNADO_OUTPUTS if o in table["outputs"]]
    fig, axes = plt.subplots(1, len(outs), figsize=(6 * len(outs), 0.45 * max(
        len(table["outputs"][outs[0]]["parameters"]), 4) + 1.5), squeeze=False)
    for ax, o in zip(axes[0], outs):
        e = table["outputs"][o]
        items = sorted(e["parameters"].items(), key=lambda kv: abs(kv[1]["normalised"]))
        vals = [p["normalised"] for _, p in items]
        ax.barh(range(len(items)), vals, color=["C3" if v > 0 else "C0" for v in vals])
        ax.set_yticks(range(len(items)), [n for n, _ in items], fontsize=8)
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_xlabel(f"% change of {o} per % change of the parameter")
        ax.set_title(f"{o} = {e['value']:.2f} {e['unit']}")
        ax.grid(axis="x", alpha=0.3)
    fig.suptitle(title or "sensitivity of the speed droop")
    fig.tight_layout()
    return fig


def plot_tornado(table, path, title=""):
    """:func:`tornado_figure` written to ``path`` (PNG, off-screen)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = tornado_figure(table, title)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run_sensitivity(scenario, out, *, names=None, solver=None, method="auto", initial="held",
                    sensitivity_atol=None, force=False, log=None, command=None):
    """Sensitivities of ``scenario``'s droop outputs to ``names``; writes ``out``; returns the
    table (the content of ``sensitivities.json``)."""
    sim = Simulation.from_scenario(scenario, solver or SolverSettings())
    stage = Staging(Path(out), force)
    run = scenario.run
    started = time.perf_counter()
    try:
        steady = sim.steady(run.initial_speed_rpm, run.initial_load_fraction, log=log)
        names = list(names or DEFAULT_PARAMETERS[sim.options.friction])
        start_derivatives = None
        if initial == "resolved":
            # the derivatives hold at the exact steady start: the relaxation's, polished
            start_derivatives = steady_start_derivatives(sim, steady, names, log=log)
            steady = start_derivatives.steady
        res = droop_sensitivities(sim, speed_rpm=run.initial_speed_rpm,
                                  load_initial=run.initial_load_fraction,
                                  load_profile=scenario.load_fraction, cycles=run.cycles,
                                  names=names, steady=steady, initial=initial, method=method,
                                  sensitivity_atol=sensitivity_atol,
                                  start_derivatives=start_derivatives,
                                  end_times_wanted=recovery_cycles(steady.speed_rpm), log=log)
        add_recovery_time(res, steady.speed_rpm)
        table = sensitivity_table(res, scenario.origin, command)
        table["sensitivity_atol"] = res.sensitivity_atol
        table["wall_time_total_s"] = round(time.perf_counter() - started, 3)
        table["steady_wall_time_s"] = round(float(steady.wall_time_s), 3)
        if start_derivatives is not None:
            table["start_derivatives_wall_time_s"] = round(start_derivatives.wall_time_s, 3)
        writers.write_json(table, stage.tmp / "sensitivities.json")
        write_csv(table, stage.tmp / "sensitivities.csv")
        plot_tornado(table, stage.tmp / "tornado.png", title=scenario.description)
        stage.commit()
    except BaseException:
        stage.abandon()
        raise
    return table


def ranking(table, output="droop_final_rpm"):
    """[(parameter, normalised)] largest |normalised| first."""
    pars = table["outputs"][output]["parameters"]
    return sorted(((n, p["normalised"]) for n, p in pars.items()),
                  key=lambda kv: -abs(kv[1]) if math.isfinite(kv[1]) else 0.0)
