"""Detailed vs mean-fmep friction in the 10-75 % load step (paper Fig. 16 and 20).

The paper: the constant (Chen-Flynn) fmep "underestimates friction torque for a
period of almost 180 deg CA during the last stage of compression, and during
expansion when gas pressures are high", which leads to smaller speed drops;
colder oil (60 degC) gives larger drops than 90 degC.

Window checked for Fig. 20: the paper's 160-200 deg (firing TDC of cylinder 1 at
180 deg), i.e. -20..+20 deg around firing TDC, where the gas-loaded top ring is
in mixed lubrication and the bearing loads peak; checked in the first and the
last cycle of the detailed 90 degC run.  The three runs are made once per
module (constant governor setting; the mean-fmep and detailed 90 degC cases
each from their own steady point, the 60 degC case from the detailed 90 degC
initial state and governor setting, so that only the oil temperature differs).
"""
import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scenarios"))

CYCLES = 30
WINDOW = (160.0, 200.0)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def comparison():
    from friction_comparison import run_comparison

    cases, summary = run_comparison(CYCLES)
    mean90, det90, det60 = cases
    print(json.dumps({"droops": {c.label: c.droops() for c in cases},
                      "mean_fmep_vs_detailed_90C": summary["mean_fmep_vs_detailed_90C"],
                      "detailed_60C_vs_90C": summary["detailed_60C_vs_90C"],
                      "fig20_window": summary["cases"]["detailed 90 C"]["fig20_window"]},
                     indent=1))
    for r in det90.cycles[:: max(1, CYCLES // 6)] + det90.cycles[-1:]:
        print(r["cycle"], {k[len("engine_fmep_"):]: round(r[k] / 1e5, 4)
                           for k in r if k.startswith("engine_fmep_")},
              f"film {r['cyl1_film_mean_m'] * 1e6:.3f} um")
    return cases, summary


def test_runs_complete(comparison):
    for c in comparison[0]:
        assert c.extra["complete"], c.extra["reason"]


def test_mean_fmep_torque_below_detailed_around_firing_tdc(comparison):
    win = comparison[1]["cases"]["detailed 90 C"]["fig20_window"]
    for k in ("first", "last"):
        assert win[k]["window_deg"] == list(WINDOW)
        assert win[k]["detailed_mean_in_window_Nm"] > win[k]["mean_fmep_torque_Nm"], win[k]


def test_mean_fmep_droops_less_than_detailed(comparison):
    m = comparison[1]["mean_fmep_vs_detailed_90C"]
    assert m["max_droop_rpm"] < m["reference_max_droop_rpm"]
    assert m["final_droop_rpm"] < m["reference_final_droop_rpm"]


def test_cold_oil_droops_more(comparison):
    d = comparison[1]["detailed_60C_vs_90C"]
    assert d["max_droop_rpm"] > d["reference_max_droop_rpm"]
    assert d["final_droop_rpm"] > d["reference_final_droop_rpm"]


def test_consistency_cycle_table_reports_the_acting_friction(comparison):
    # SELF-CONSISTENCY of the report (columns against each other, not physics): with the
    # detailed model, cycles.csv's friction columns are the detailed friction's: the reduced
    # fmep (corrected Eq. 32) and the shares of the seven components summing to one
    det90 = comparison[0][1]
    components = ("ring_pack", "skirt", "big_end", "main", "valve_train", "injection",
                  "shared_auxiliaries")
    for r in det90.cycles:
        assert r["fmep_bar"] == pytest.approx(r["engine_fmep_total"] / 1e5, rel=1e-12)
        assert sum(r[f"friction_share_{c}"] for c in components) == pytest.approx(1.0, rel=1e-9)
        assert r["chen_flynn_fmep_bar"] == pytest.approx(r["chen_flynn_fmep"] / 1e5, rel=2e-3)
