"""Regression guard (self-consistency, not physics): the restructured code gives the results
of the code before it, at equal solver settings (issue 12, acceptance 5).

The golden files were written by commit ff504ee (see golden/README.md); the run here is the
same: the 10 -> 75 % step, 6 steady cycles, 3 transient cycles, rtol 1e-6, atol 1e-8.
Those tolerances, and chunks that start from the model's algebraic start values, are
pinned here (they were SolverSettings' defaults then; the defaults have changed since, see
engine_model/simulation/settings.py), so the test keeps comparing the restructured code
with the old one at equal settings.
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from engine_model.config.scenario import apply_sets, load_scenario
from engine_model.simulation import SolverSettings
from engine_model.studies.scenario_run import run_scenario

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = Path(__file__).parent / "golden" / "load_increase_10_75_3_cycles"
REL = 1e-6
#: summary entries that describe the run rather than its results
NOT_RESULTS = {"scenario", "sets", "models", "warnings", "failure", "torsional_natural_frequencies_Hz"}


def _close(a, b, where):
    if isinstance(a, float) or isinstance(b, float):
        a, b = float(a), float(b)
        if math.isnan(a) and math.isnan(b):
            return []
        # values that are zero to round-off (balances of 1e-7) get an absolute floor
        if abs(a - b) > REL * max(abs(a), abs(b)) and abs(a - b) > 1e-9:
            return [f"{where}: {a!r} != golden {b!r}"]
        return []
    return [] if a == b else [f"{where}: {a!r} != golden {b!r}"]


def _number(text):
    try:
        return float(text)
    except ValueError:
        return text


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("golden") / "run"
    sc = apply_sets(load_scenario(ROOT / "scenarios" / "load_increase_10_75.toml"),
                    ["run.cycles=3"])
    # the settings the golden files were made with (not today's defaults)
    solver = SolverSettings(rtol=1e-6, atol=1e-8, carry_algebraic=False, steady_max_cycles=6)
    run_scenario(sc, out, solver=solver, progress=False)
    return out


def test_cycles_csv_agrees_with_the_code_before_the_restructure(run):
    got = list(csv.DictReader(open(run / "cycles.csv")))
    ref = list(csv.DictReader(open(GOLDEN / "cycles.csv")))
    assert len(got) == len(ref) == 3
    missing = set(ref[0]) - set(got[0])
    assert not missing, f"columns lost: {sorted(missing)}"
    bad = []
    for k, (g, r) in enumerate(zip(got, ref), start=1):
        for col in r:
            bad += _close(_number(g[col]), _number(r[col]), f"cycle {k} {col}")
    assert not bad, "\n".join(bad[:20])


def test_summary_json_agrees_with_the_code_before_the_restructure(run):
    got = json.loads((run / "summary.json").read_text())
    ref = json.loads((GOLDEN / "summary.json").read_text())
    bad = []
    for key, val in ref.items():
        if key in NOT_RESULTS:
            continue
        assert key in got, f"summary.json lost {key}"
        if isinstance(val, dict):
            for k2, v2 in val.items():
                bad += _close(got[key][k2], v2, f"{key}.{k2}")
        else:
            bad += _close(got[key], val, key)
    assert not bad, "\n".join(bad[:20])
