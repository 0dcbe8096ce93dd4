"""engine-model sweep: failures listed and not stopping the sweep, the merged table, and the
Dask path giving the same files as the process pool.

Two engine runs in all (one 1-cycle case of scenarios/sweeps/smoke.toml through each backend,
uncompiled, from a 2-cycle rough steady start); the smoke sweep's two other cases are refused
by design and fail in milliseconds.
"""
import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from engine_model.config.sweep import load_sweep
from engine_model.simulation import SolverSettings
from engine_model.studies.sweep import CaseTask, run_case, run_sweep

ROOT = Path(__file__).resolve().parents[3]
SMOKE = ROOT / "scenarios" / "sweeps" / "smoke.toml"
SOLVER = SolverSettings(steady_max_cycles=2)


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "local"
    lines = []
    report = run_sweep(load_sweep(SMOKE), out, workers=2, solver=SOLVER, log=lines.append)
    return out, report, lines


def test_failed_cases_are_listed_with_their_reason_and_the_others_complete(local):
    out, report, lines = local
    assert report["counts"] == {"total": 3, "completed": 1, "incomplete": 0, "failed": 2}
    failed = {f["name"]: f["reason"] for f in report["failed"]}
    assert set(failed) == {"001_final_load_fraction=2.0", "oil_too_hot"}
    # the reason names the file, the case, the key and the value
    assert all("smoke.toml case" in r for r in failed.values())
    assert "load_change.final_load_fraction = 2" in failed["001_final_load_fraction=2.0"]
    assert "friction.oil.temperature = 500 degC" in failed["oil_too_hot"]
    ok = out / "cases" / "000_final_load_fraction=0.75"
    summary = json.loads((ok / "summary.json").read_text())
    assert summary["complete"] and summary["cycles"] == 1
    # progress: one line per case with done / total
    assert any("[3/3]" in line for line in lines) and sum("failed (" in line
                                                         for line in lines) == 2


def test_merged_table_has_units_in_the_headers_and_the_summary_values(local):
    out, report, _ = local
    rows = list(csv.DictReader(open(out / "sweep.csv")))
    assert [r["case"] for r in rows] == [c["name"] for c in report["cases"]]
    head = rows[0].keys()
    for h in ("load_change.final_load_fraction [-]", "friction.oil.temperature [K]",
              "droop_max_rpm [rpm]", "droop_final_rpm [rpm]", "recovery_time_s [s]",
              "speed_final_rpm [rpm]", "status"):
        assert h in head
    summary = json.loads((out / "cases" / rows[0]["case"] / "summary.json").read_text())
    assert float(rows[0]["droop_max_rpm [rpm]"]) == pytest.approx(summary["droop_max_rpm"])
    # the grid case ran at the base scenario's oil temperature (90 degC), shown in SI
    assert float(rows[0]["friction.oil.temperature [K]"]) == pytest.approx(363.15)
    assert rows[2]["status"] == "failed" and "500 degC" in rows[2]["reason"]
    assert (out / "sweep.png").stat().st_size > 0 and (out / "sweep_info.json").exists()


def test_dask_local_cluster_gives_identical_merged_tables(local, tmp_path):
    pytest.importorskip("distributed")
    out, _, _ = local
    report = run_sweep(load_sweep(SMOKE), tmp_path / "dask", workers=1, dask="local",
                       solver=SOLVER)
    assert report["counts"]["completed"] == 1
    for name in ("sweep.csv", "sweep.json"):
        assert (tmp_path / "dask" / name).read_bytes() == (out / name).read_bytes(), name
    info = json.loads((tmp_path / "dask" / "sweep_info.json").read_text())
    assert info["backend"] == "dask local"


def test_an_exception_in_a_worker_is_a_failed_case_not_a_crash(tmp_path):
    rec = run_case(CaseTask("broken", None, str(tmp_path / "x"), SOLVER, "none"))
    assert rec["status"] == "failed" and rec["summary"] is None
    assert rec["reason"].startswith("AttributeError")


def test_existing_output_needs_force_and_bad_files_exit_2(tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "keep.txt").write_text("x")
    with pytest.raises(FileExistsError, match="--force"):
        run_sweep(load_sweep(SMOKE), tmp_path / "out", solver=SOLVER)
    bad = tmp_path / "bad.toml"
    bad.write_text(f'scenario = "{(ROOT / "scenarios" / "load_increase_10_75.toml").as_posix()}"'
                   '\n[grid]\n"crankshaft.brake_inertya" = [5.0, 6.0]\n')
    r = subprocess.run([sys.executable, "-m", "engine_model", "sweep", str(bad), "--out",
                        str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "bad.toml" in r.stderr and "crankshaft.brake_inertya" in r.stderr
    assert "[5, 6]" in r.stderr
