"""Reproduce the paper: the cases behind Fig. 6-21, their figures and ``claims.json``.

:data:`CASES` lists every run the figures and claims need (paper section "Results and
discussion"): the 10-75 % load increase at 1180 rpm with detailed friction and the two-mass
crankshaft (the nominal case: Fig. 9, 11-21), with mean fmep (Fig. 16, 20), with oil at
60 degC (Fig. 16), with half and double crankshaft stiffness (Fig. 10), with the rigid-body
connecting rod (the "about 1 %" finding), the 10-95 % increase with both friction models
(the 8 % finding, Fig. 10) and the 10-50 % increase (Fig. 7, 10); the single-cylinder
version at steady 25 % and 70 % load (Fig. 8).  Fig. 6 needs no run (the rod's kinematics
at 1180 rpm).

Every transient runs with one governor (``governor``, default the boost-limited one of
:mod:`engine_model.governor.governor`); the cases of :data:`GOVERNOR_COMPARISON` run with
the other governor as well, so that ``claims.json`` can give each governor-sensitive figure
for both (issue: "the slow rack response the paper describes").

:func:`reproduce` runs the cases (``cycles`` per transient: 120 for the paper, fewer for a
check), then writes ``fig06.png`` .. ``fig21.png`` (:mod:`.paper_figures`), ``claims.json``
(:mod:`.paper_claims`; the same as a Markdown table in ``claims.md``), ``cases.csv`` (one row per case: droops, final speed, wall time) and
``reproduce.json`` (what ran, how long, which governor).
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field

import numpy as np

from engine_model.analysis.cycles import cycle_mask
from engine_model.analysis.runs import transient_with_table
from engine_model.engine.options import ModelOptions
from engine_model.governor.governor import GOVERNOR_MODELS
from engine_model.simulation import Simulation, SolverSettings
from engine_model.studies import friction_study as fs
from engine_model.studies import paper_claims, paper_figures
from engine_model.studies.paper_figures import other_governor

SPEED_RPM = paper_figures.SPEED_RPM
LOAD_INITIAL = 0.10
#: the sub-models of the nominal case: the paper's analysis runs detailed friction and a
#: torsionally elastic crankshaft (Eq. 27a/b) with the lumped rod of Eq. 5-9
BASE_MODELS = {"friction": "detailed", "crankshaft": "two_mass", "connecting_rod": "lumped"}
STIFFNESS = "crankshaft.stiffness"
OIL_TEMPERATURE = "friction.oil.temperature"
#: the governor reproduce runs with unless told otherwise (the one calibrated to the paper's
#: fuelling timeline; docs/validation.md)
DEFAULT_GOVERNOR = "boost_limited"


@dataclass(frozen=True)
class Case:
    """One transient of the reproduction.

    ``models``: changes to :data:`BASE_MODELS`; ``overrides``: (dotted name, SI value or a
    callable of the packaged value); ``keep_trace``: keep the per-degree trace for the
    figures (only the nominal case: a 120-cycle trace holds a few hundred MB).
    """

    name: str
    description: str
    load_final: float = 0.75
    models: dict = field(default_factory=dict)
    overrides: tuple = ()
    keep_trace: bool = False
    figures: tuple = ()


CASES = (
    Case("nominal", "10-75 % load increase, detailed friction, oil 90 degC", keep_trace=True,
         figures=(9, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21)),
    Case("mean_fmep", "10-75 %, mean fmep (Chen-Flynn, Eq. 30-31)",
         models={"friction": "mean_fmep"}, figures=(16, 20)),
    Case("oil_60C", "10-75 %, detailed friction, oil 60 degC",
         overrides=((OIL_TEMPERATURE, 333.15),), figures=(16,)),
    Case("stiffness_half", "10-75 %, half crankshaft stiffness",
         overrides=((STIFFNESS, lambda k: 0.5 * k),), figures=(10,)),
    Case("stiffness_double", "10-75 %, double crankshaft stiffness",
         overrides=((STIFFNESS, lambda k: 2.0 * k),), figures=(10,)),
    Case("rigid_body_rod", "10-75 %, rigid-body connecting rod (Appendix A)",
         models={"connecting_rod": "rigid_body"}, figures=()),
    Case("load_10_95", "10-95 % load increase, detailed friction", load_final=0.95,
         figures=(10,)),
    Case("load_10_95_mean_fmep", "10-95 %, mean fmep", load_final=0.95,
         models={"friction": "mean_fmep"}),
    Case("load_10_50", "10-50 % load increase (the experiment's final load), detailed",
         load_final=0.50, figures=(7, 10)),
)
#: the cases also run with the other governor (the claims that depend on the rack's speed)
GOVERNOR_COMPARISON = ("nominal", "mean_fmep", "stiffness_half", "stiffness_double",
                       "load_10_95", "load_10_95_mean_fmep")
#: the single-cylinder version at steady state (Fig. 8): load fractions
SINGLE_CYLINDER_LOADS = (0.70, 0.25)
SINGLE_CYLINDER_CYCLES = 6


@dataclass
class CaseResult:
    """What the figures and claims need from one transient."""

    case: Case
    governor: str
    rows: list
    complete: bool
    reason: str
    wall_time_s: float
    trace: dict | None = None
    result: object = None

    @property
    def key(self):
        return f"{self.case.name}@{self.governor}"

    def series(self, name):
        return np.array([r[name] for r in self.rows], dtype=float)

    def droops(self):
        d = SPEED_RPM - self.series("speed_rpm")
        if d.size == 0:
            return {"max_droop_rpm": math.nan, "final_droop_rpm": math.nan,
                    "final_speed_rpm": math.nan, "cycle_of_max_droop": None}
        return {"max_droop_rpm": float(np.max(d)), "final_droop_rpm": float(d[-1]),
                "final_speed_rpm": float(SPEED_RPM - d[-1]),
                "cycle_of_max_droop": int(np.argmax(d)) + 1}


def _parameters(params, case):
    for name, value in case.overrides:
        v = value(params.value(name)) if callable(value) else value
        params = params.override(name, v)
    return params


def _eccentricity_columns(res, rows):
    """Per-cycle maximum and mean eccentricity ratio of cylinder 1's big-end and main
    bearing (Fig. 13; detailed friction only)."""
    tr = res.trace
    for b in ("big_end", "main"):
        name = f"fric1.{b}_alpha"
        if name not in tr:
            return
        for k, r in enumerate(rows, start=1):
            sel = cycle_mask(tr, k)
            r[f"{b}_eccentricity_max"] = float(np.max(tr[name][sel]))
            r[f"{b}_eccentricity_mean"] = float(np.mean(tr[name][sel]))


#: overrides that do not change the steady state (the dynamometer engine of
#: :meth:`Simulation.steady` turns at constant speed: its crankshaft carries no twist)
TRANSIENT_ONLY = {STIFFNESS}


def steady_key(case):
    """What the initial steady state of ``case`` depends on: cases with equal keys share it
    (the governor and the crankshaft do not enter the dynamometer engine)."""
    models = {**BASE_MODELS, **case.models}
    return (models["friction"], models["connecting_rod"],
            tuple((n, v) for n, v in case.overrides if n not in TRANSIENT_ONLY))


def run_case(params, case, governor, cycles, solver=None, log=None, steadies=None):
    """Run one :class:`Case` with ``governor``; returns a :class:`CaseResult`.

    ``steadies`` (a dict) keeps the initial steady states by :func:`steady_key`, so that
    the cases that share one solve it once.
    """
    models = ModelOptions(**{**BASE_MODELS, **case.models, "governor": governor})
    sim = Simulation(_parameters(params, case), models, solver or SolverSettings())
    started = time.perf_counter()
    steadies = {} if steadies is None else steadies
    key = steady_key(case)
    if key not in steadies:
        steadies[key] = sim.steady(SPEED_RPM, LOAD_INITIAL, log=log)
    res = transient_with_table(sim, speed_rpm=SPEED_RPM, load_initial=LOAD_INITIAL,
                               load_profile=lambda t, L=case.load_final: L, cycles=cycles,
                               steady=steadies[key], log=log)
    rows = [dict(r) for r in res.cycles]
    if models.friction == "detailed" and rows:
        fs.merge_friction_columns(res, rows)
        _eccentricity_columns(res, rows)
    return CaseResult(case, governor, rows, bool(res.complete), res.reason,
                      time.perf_counter() - started,
                      trace=res.trace if case.keep_trace else None,
                      result=res if case.keep_trace else None)


def run_single_cylinder(params, cycles=SINGLE_CYLINDER_CYCLES, solver=None, log=None):
    """The single-cylinder version (two-mass shaft) at steady 70 % and 25 % load, 1180 rpm:
    ``{load: TransientResult}`` of ``cycles`` cycles at constant load from the steady state
    (Fig. 8 plots the last one)."""
    out = {}
    for load in SINGLE_CYLINDER_LOADS:
        one = ModelOptions(cylinders_active=1)
        st = Simulation(params, one, solver or SolverSettings()).steady(SPEED_RPM, load,
                                                                         log=log)
        sim = Simulation(params, one.replace(crankshaft="two_mass"), solver or SolverSettings())
        out[load] = transient_with_table(sim, speed_rpm=SPEED_RPM, load_initial=load,
                                         load_profile=lambda t, L=load: L, cycles=cycles,
                                         steady=st, log=log)
    return out


def planned_runs(governor, cases=CASES):
    """(case, governor) of every transient, the comparison runs last."""
    runs = [(c, governor) for c in cases]
    runs += [(c, other_governor(governor)) for c in cases if c.name in GOVERNOR_COMPARISON]
    return runs


def reproduce(params, out_dir, *, cycles=120, governor=DEFAULT_GOVERNOR, solver=None,
              single_cycles=SINGLE_CYLINDER_CYCLES, log=print, cases=CASES):
    """Run every case, write the figures, ``claims.json``, ``cases.csv`` and
    ``reproduce.json`` into ``out_dir`` (a directory that exists); returns the claims."""

    if governor not in GOVERNOR_MODELS:
        raise ValueError(f"governor = {governor!r}: choose one of {', '.join(GOVERNOR_MODELS)}")
    if isinstance(cycles, bool) or not isinstance(cycles, int) or cycles < 2:
        raise ValueError(f"cycles = {cycles!r}: at least 2 cycles per transient")
    log = log or (lambda m: None)
    started = time.perf_counter()
    runs = planned_runs(governor, cases)
    results, steadies = {}, {}
    for i, (case, gov) in enumerate(runs, start=1):
        t0 = time.perf_counter()
        log(f"[{i}/{len(runs)}] {case.name} ({gov} governor): {case.description}, "
            f"{cycles} cycles ...")
        r = run_case(params, case, gov, cycles, solver=solver, steadies=steadies)
        results[r.key] = r
        d = r.droops()
        log(f"[{i}/{len(runs)}] {case.name}: {'completed' if r.complete else r.reason}, "
            f"droop max {d['max_droop_rpm']:.1f} rpm, final {d['final_droop_rpm']:.1f} rpm "
            f"({time.perf_counter() - t0:.0f} s)")
    log(f"single-cylinder version at {', '.join(f'{x:.0%}' for x in SINGLE_CYLINDER_LOADS)} "
        "load ...")
    t0 = time.perf_counter()
    single = run_single_cylinder(params, cycles=single_cycles, solver=solver)
    log(f"single-cylinder version done ({time.perf_counter() - t0:.0f} s)")
    context = paper_figures.Context(params=params, governor=governor, results=results,
                                    single=single, cycles=cycles)
    written = paper_figures.write_all(context, out_dir)
    claims = paper_claims.evaluate(context)
    (out_dir / "claims.json").write_text(json.dumps(
        {"governor": governor, "cycles_per_transient": cycles, "claims": claims},
        indent=1, allow_nan=False, default=_json_default) + "\n")
    (out_dir / "claims.md").write_text(paper_claims.markdown_table(claims))
    _write_cases_csv(results, out_dir / "cases.csv")
    wall = time.perf_counter() - started
    (out_dir / "reproduce.json").write_text(json.dumps({
        "governor": governor, "other_governor_cases": list(GOVERNOR_COMPARISON),
        "cycles_per_transient": cycles, "single_cylinder_cycles": single_cycles,
        "wall_time_s": round(wall, 1), "figures": sorted(p.name for p in written),
        "cases": {k: {"complete": r.complete, "reason": r.reason,
                      "wall_time_s": round(r.wall_time_s, 1), **r.droops()}
                  for k, r in results.items()},
        "claims_met": sum(1 for c in claims if c["met"] is True),
        "claims_not_met": sum(1 for c in claims if c["met"] is False),
        "claims_not_evaluated": sum(1 for c in claims if c["met"] is None)},
        indent=1, default=_json_default) + "\n")
    log(f"reproduction done in {wall:.0f} s: {len(written)} figures, {len(claims)} claims "
        f"({sum(1 for c in claims if c['met'] is True)} met)")
    return claims


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _write_cases_csv(results, path):
    head = ["case", "governor", "complete", "cycles", "initial_speed_rpm", "min_speed_rpm",
            "final_speed_rpm", "max_droop_rpm", "final_droop_rpm", "cycle_of_max_droop",
            "cycle_of_max_fuel", "wall_time_s"]
    lines = [",".join(head)]
    for r in results.values():
        d = r.droops()
        fuel = r.series("fuel_total_mg") if r.rows else np.array([])
        speed = r.series("speed_rpm") if r.rows else np.array([math.nan])
        vals = [r.case.name, r.governor, r.complete, len(r.rows), SPEED_RPM,
                float(np.min(speed)), d["final_speed_rpm"], d["max_droop_rpm"],
                d["final_droop_rpm"], d["cycle_of_max_droop"],
                int(np.argmax(fuel)) + 1 if fuel.size else "", round(r.wall_time_s, 1)]
        lines.append(",".join(f"{v:.4f}" if isinstance(v, float) else str(v) for v in vals))
    path.write_text("\n".join(lines) + "\n")

