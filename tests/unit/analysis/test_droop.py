"""Droop outputs against hand-made cycle-mean speed series with analytic answers."""
import math

import casadi as ca
import numpy as np
import pytest

from engine_model.analysis.droop import (
    droop_outputs,
    envelope_weights,
    min_gap_rpm,
    soft_min,
    soft_min_bias,
    soft_min_weights,
)

T = 0.1  # s per cycle in the hand-made series


def _times(n, t0=0.0):
    return [t0 + T * (k + 1) for k in range(n)]


def test_dip_and_recovery():
    # 1180 rpm start; dip to 1130 in cycle 3, settle at 1150
    n = [1170.0, 1150.0, 1130.0, 1138.0, 1145.0, 1149.0, 1150.5, 1150.0]
    d = droop_outputs(1180.0, n, _times(len(n)))
    assert d["speed_min_rpm"] == 1130.0 and d["speed_min_cycle"] == 3
    assert d["droop_max_rpm"] == pytest.approx(50.0)
    assert d["droop_final_rpm"] == pytest.approx(30.0)
    # band 1 % of 1150 = 11.5 rpm: 1138 is outside (12 rpm), 1145 inside -> last outside: cycle 4
    assert d["recovery_cycles"] == 4
    assert d["recovery_time_s"] == pytest.approx(4 * T)
    assert d["recovered"] is True and d["recovery_band"] == 0.01


def test_recovery_time_is_counted_from_the_load_change():
    n = [1170.0, 1100.0, 1150.0, 1150.0]
    d = droop_outputs(1180.0, n, _times(len(n), t0=2.0), change_time_s=2.0)
    assert d["recovery_cycles"] == 2 and d["recovery_time_s"] == pytest.approx(2 * T)


def test_a_speed_that_leaves_the_band_again_counts_from_its_last_exit():
    # inside at cycle 2, outside again at cycle 4 (an overshoot): recovery after cycle 4
    n = [1100.0, 1150.0, 1151.0, 1170.0, 1150.0, 1150.0]
    d = droop_outputs(1180.0, n, _times(len(n)))
    assert d["recovery_cycles"] == 4 and d["recovery_time_s"] == pytest.approx(4 * T)


def test_never_outside_the_band_and_a_band_of_choice():
    n = [1179.0, 1178.0, 1178.5]
    d = droop_outputs(1180.0, n, _times(3))
    assert d["recovery_cycles"] == 0 and d["recovery_time_s"] == 0.0 and d["recovered"]
    # a band of 0.05 % (0.59 rpm): cycle 1 (0.5 rpm off) inside, cycle 2 (0.5) inside too
    d = droop_outputs(1180.0, [1175.0, 1178.0, 1178.5], _times(3), band=5e-4)
    assert d["recovery_cycles"] == 1


def test_not_settled_when_only_the_last_cycle_is_in_the_band():
    n = [1175.0, 1160.0, 1145.0, 1130.0]  # still falling by 15 rpm a cycle at the end
    d = droop_outputs(1180.0, n, _times(4))
    assert d["recovery_cycles"] == 3 and d["recovered"] is False
    assert d["droop_max_rpm"] == d["droop_final_rpm"] == pytest.approx(50.0)


def test_speed_rise_gives_negative_droop_and_empty_series_zero():
    d = droop_outputs(1000.0, [1010.0, 1020.0], _times(2))
    assert d["droop_max_rpm"] == pytest.approx(-10.0) and d["droop_final_rpm"] == -20.0
    e = droop_outputs(1180.0, [], [])
    assert e["droop_max_rpm"] == 0.0 and e["speed_final_rpm"] == 1180.0
    assert e["recovery_cycles"] == 0 and e["speed_min_cycle"] == 0


def test_bad_inputs_name_the_problem():
    with pytest.raises(ValueError, match="2 speeds but 1 end times"):
        droop_outputs(1180.0, [1.0, 2.0], [0.1])
    with pytest.raises(ValueError, match="band"):
        droop_outputs(1180.0, [1.0], [0.1], band=1.5)
    with pytest.raises(ValueError, match="not finite"):
        droop_outputs(1180.0, [math.nan], [0.1])


def test_envelope_and_gap():
    n = [1150.0, 1130.0, 1130.4, 1140.0]
    assert list(envelope_weights(n)) == [0.0, 1.0, 0.0, 0.0]
    assert min_gap_rpm(n) == pytest.approx(0.4)
    assert min_gap_rpm([1.0]) == math.inf


def test_soft_min_analytic_values_and_bias_bounds():
    tau = 0.5
    # N equal values: soft-min = x - tau ln N exactly (the worst bias)
    assert soft_min([1140.0] * 8, tau) == pytest.approx(1140.0 - tau * math.log(8))
    # two values a apart: -tau ln(exp(-x1/tau) + exp(-x2/tau))
    x = [1130.0, 1131.0]
    assert soft_min(x, tau) == pytest.approx(1130.0 - tau * math.log(1 + math.exp(-2.0)))
    # far-apart values: the bias vanishes
    assert soft_min_bias([1130.0, 1180.0], tau) == pytest.approx(0.0, abs=1e-30)
    rng = np.random.default_rng(1)
    for _ in range(20):
        v = 1100 + 50 * rng.random(30)
        b = soft_min_bias(v, tau)
        assert -tau * math.log(30) - 1e-9 <= b <= 0.0
    with pytest.raises(ValueError, match="tau"):
        soft_min([1.0], 0.0)


def test_soft_min_gradient_is_the_softmax_and_casadi_agrees():
    v = np.array([1135.0, 1130.2, 1130.0, 1142.0])
    tau = 0.3
    w = soft_min_weights(v, tau)
    assert w.sum() == pytest.approx(1.0)
    h = 1e-6
    fd = [(soft_min(v + h * np.eye(4)[i], tau) - soft_min(v - h * np.eye(4)[i], tau)) / (2 * h)
          for i in range(4)]
    assert fd == pytest.approx(list(w), abs=1e-6)
    x = ca.SX.sym("x", 4)
    f = ca.Function("f", [x], [soft_min(x, tau), ca.gradient(soft_min(x, tau), x)])
    val, grad = f(v)
    assert float(val) == pytest.approx(soft_min(v, tau), rel=1e-14)
    assert np.asarray(grad).ravel() == pytest.approx(list(w), abs=1e-12)


def test_recovery_time_on_its_own_agrees_with_droop_outputs():
    from engine_model.analysis.droop import recovery_time

    n = [1170.0, 1150.0, 1130.0, 1138.0, 1145.0, 1149.0, 1150.5, 1150.0]
    assert recovery_time(n, _times(len(n))) == (pytest.approx(4 * T), 4)
    assert recovery_time([], []) == (0.0, 0)
