"""Piston skirt, paper Eq. 16-17, with the F_thr -> 0 guard."""
import math

import casadi as ca
import pytest

from engine_model.friction import piston_skirt as ps

MU, C_PS, L_PS = 0.0152, 4.8, 0.1525


def skirt_by_hand(u, F_thr):
    f_ps = C_PS * math.sqrt(MU * abs(u) / (abs(F_thr) / L_PS))   # Eq. 16
    return f_ps * abs(F_thr) * math.copysign(1.0, u)             # Eq. 17, opposing motion


@pytest.mark.parametrize("u, F_thr", [(8.0, 1500.0), (-6.0, 800.0), (3.0, -2500.0),
                                      (-10.0, -300.0), (0.5, 50.0)])
def test_skirt_matches_eq16_17(u, F_thr):
    # regularisation: ~ delta_u^2/u^2 in sqrt|u| and delta_F^2/F^2 in sqrt|F|
    rel = (0.05 / u) ** 2 + (1.0 / F_thr) ** 2 + 1e-12
    assert ps.skirt_friction_force(MU, u, F_thr) == pytest.approx(skirt_by_hand(u, F_thr), rel=rel)
    f = ps.skirt_friction_coefficient(MU, u, F_thr)
    assert f == pytest.approx(C_PS * math.sqrt(MU * abs(u) * L_PS / abs(F_thr)), rel=rel + 0.05 / abs(u))


def _value_and_gradient(u0, F0):
    u, F = ca.SX.sym("u"), ca.SX.sym("F")
    e = ps.skirt_friction_force(MU, u, F)
    fn = ca.Function("f", [u, F], [e, ca.gradient(e, ca.vertcat(u, F))])
    v, g = fn(u0, F0)
    return float(v), [float(x) for x in ca.vertsplit(g)]


@pytest.mark.parametrize("u0, F0", [(5.0, 0.0), (0.0, 1000.0), (0.0, 0.0), (-3.0, 0.0)])
def test_skirt_gradient_finite_at_zero_thrust_and_velocity(u0, F0):
    v, g = _value_and_gradient(u0, F0)
    assert math.isfinite(v) and all(math.isfinite(x) for x in g)
    if u0 == 0.0:
        assert v == 0.0


def test_skirt_force_is_small_and_finite_where_thrust_changes_side():
    # the literal f_ps would be infinite; the product stays at sqrt(delta_F) scale
    v0 = ps.skirt_friction_force(MU, 8.0, 0.0)
    v1 = ps.skirt_friction_force(MU, 8.0, 1000.0)
    assert 0.0 < v0 < 0.05 * v1
