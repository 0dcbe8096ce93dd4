"""Chen-Flynn mean fmep, paper Eq. 30-31 (engine-data.md section 4)."""
import math

import pytest

from engine_model.friction import chen_flynn as cf

S, D = 0.18, 0.14


def test_mean_piston_speed_at_1180_rpm():
    assert cf.mean_piston_speed(1180 * 2 * math.pi / 60, S) == pytest.approx(7.08, abs=0.005)


@pytest.mark.parametrize("p_max_bar, expected_bar", [(80.0, 1.24), (120.0, 1.40)])
def test_range_at_1180_rpm(p_max_bar, expected_bar):
    u = cf.mean_piston_speed(1180 * 2 * math.pi / 60, S)
    fmep = cf.chen_flynn_fmep(p_max_bar * 1e5, u)
    # by hand in bar: 0.111 + 0.004 p_max + 0.1136 u
    assert fmep / 1e5 == pytest.approx(0.111 + 0.004 * p_max_bar + 0.1136 * u, rel=1e-12)
    assert fmep / 1e5 == pytest.approx(expected_bar, abs=0.006)


def test_torque_eq31():
    fmep_bar = 1.3
    A = math.pi * D**2 / 4
    printed = fmep_bar * 1e5 * A * (S / 2) / (2 * math.pi)     # Eq. 31 as printed
    V_d = A * S
    assert cf.fmep_to_torque(fmep_bar * 1e5, V_d) == pytest.approx(printed, rel=1e-14)
    w = 1180 * 2 * math.pi / 60
    fm = cf.chen_flynn_fmep(100e5, cf.mean_piston_speed(w, S))
    assert cf.chen_flynn_torque(100e5, w, D, S) == pytest.approx(fm * A * (S / 2) / (2 * math.pi))
