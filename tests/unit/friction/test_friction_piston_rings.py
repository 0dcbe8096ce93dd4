"""Piston rings, paper Eq. 11, 13a/13b, 14, 15, 18, checked against hand-written formulas."""
import math

import casadi as ca
import numpy as np
import pytest

from engine_model.friction import piston_rings as pr

BORE = 0.14
MU = 0.0152
C, M, F0, S_CR = 4.8, 0.5, 0.28, 1e-5


def f_paper(s):
    # Eq. 13a / 13b as printed, with f_cr = C s_cr^m
    f_cr = C * S_CR**M
    if s > S_CR:
        return C * s**M
    return F0 * (1.0 - s / S_CR) + f_cr * s / S_CR


def ring_force_by_hand(p_cyl, u, width, p_el, gas_factor):
    L_ring = math.pi * BORE
    F_ring = (p_el + gas_factor * p_cyl) * width * L_ring          # elastic + gas, face area
    s = MU * abs(u) / (F_ring / L_ring)                             # Eq. 11
    return F_ring, s, f_paper(s) * F_ring * math.copysign(1.0, u)  # Eq. 14


@pytest.mark.parametrize("p_cyl, u, width, p_el, gf", [
    (2e5, 8.0, 3.5e-3, 0.17e6, 1.0),      # gas exchange, mid stroke: hydrodynamic
    (60e5, -9.0, 3.5e-3, 0.17e6, 0.25),   # ring 2 during compression
    (110e5, 1.5, 3.5e-3, 0.17e6, 1.0),    # ring 1 just after firing TDC: mixed
    (110e5, 10.0, 6e-3, 1.2e6, 0.0),      # oil ring
    (30e5, -0.3, 3.5e-3, 0.17e6, 0.05),   # near a dead centre
])
def test_ring_force_matches_paper_away_from_band(p_cyl, u, width, p_el, gf):
    F_ring, s, F = ring_force_by_hand(p_cyl, u, width, p_el, gf)
    assert abs(s / S_CR - 1.0) > 0.3  # the cases are outside the blend band
    ring = pr.Ring("r", width, p_el, gf)
    out = pr.ring_friction(p_cyl, u, MU, ring, BORE)
    assert out["F_ring"] == pytest.approx(F_ring, rel=1e-12)
    # |u| and sign(u) are rounded over 0.05 m/s: error ~ eps/|u| in s and eps^2/u^2 in the sign
    rel = 0.05 / abs(u) + 1e-6
    assert out["s"] == pytest.approx(s, rel=rel)
    assert out["force"] == pytest.approx(F, rel=rel)
    # Eq. 15 film when above the floor
    if width * s > 1e-6:
        assert out["h"] == pytest.approx(width * s, rel=rel + 1e-3)


@pytest.mark.parametrize("ratio", [0.0, 0.1, 0.5, 0.7, 1.4, 2.0, 10.0, 1e3])
def test_stribeck_equals_13a_13b_outside_band(ratio):
    s = ratio * S_CR
    assert pr.stribeck_coefficient(s) == pytest.approx(f_paper(s), rel=1e-8, abs=1e-14)


def test_stribeck_band_is_narrow_and_continuous():
    f_cr = C * S_CR**M
    assert pr.stribeck_coefficient(S_CR) == pytest.approx(f_cr, rel=0.02)
    for ratio in (0.85, 1.15):  # within +-15 % of s_cr the blend is already within 0.1 %
        s = ratio * S_CR
        assert pr.stribeck_coefficient(s) == pytest.approx(f_paper(s), rel=1e-3)


def _grad(expr_fn, x0):
    x = ca.SX.sym("x")
    e = expr_fn(x)
    f = ca.Function("f", [x], [e, ca.gradient(e, x)])
    v, g = f(x0)
    return float(v), float(g)


def test_stribeck_is_C1_at_s_cr():
    slopes = []
    for s0 in (S_CR * (1 - 1e-6), S_CR, S_CR * (1 + 1e-6)):
        v, g = _grad(pr.stribeck_coefficient, s0)
        assert math.isfinite(v) and math.isfinite(g)
        slopes.append(g)
    assert slopes[0] == pytest.approx(slopes[2], rel=1e-3)
    # and the derivative is finite at s = 0 although s^0.5 is not
    v, g = _grad(pr.stribeck_coefficient, 0.0)
    assert v == pytest.approx(F0) and math.isfinite(g)


def test_ring_force_gradient_finite_at_zero_velocity():
    ring = pr.Ring("r", 3.5e-3, 0.17e6, 1.0)
    v, g = _grad(lambda u: pr.ring_friction(80e5, u, MU, ring, BORE)["force"], 0.0)
    assert v == 0.0 and math.isfinite(g) and g > 0.0
    # odd in u: friction opposes the sliding direction
    a = pr.ring_friction(80e5, 0.7, MU, ring, BORE)["force"]
    b = pr.ring_friction(80e5, -0.7, MU, ring, BORE)["force"]
    assert a == pytest.approx(-b, rel=1e-14)


def test_film_floor_at_dead_centre():
    assert pr.film_thickness(0.0, 3.5e-3) >= 0.2e-6
    assert pr.film_thickness(0.0, 3.5e-3) == pytest.approx(0.2e-6, rel=0.2)


def test_lever_arm_and_torque_eq18():
    r, lam, omega = 0.09, 0.265, 123.6
    for phi in np.linspace(-3.0, 3.0, 13):
        # Eq. 4a divided by omega, by hand
        u = omega * r * math.sin(phi) * (1 + lam * math.cos(phi) /
                                         math.sqrt(1 - lam**2 * math.sin(phi) ** 2))
        lever = pr.piston_lever_arm(phi, r, lam)
        assert lever * omega == pytest.approx(u, rel=1e-12, abs=1e-12)
        F = 100.0 * math.copysign(1.0, u) if u else 0.0
        # Eq. 18: (F) r u / (r omega), a non-negative loss
        assert pr.piston_friction_torque(F, lever) == pytest.approx(F * r * u / (r * omega),
                                                                    rel=1e-12, abs=1e-12)
        assert pr.piston_friction_torque(F, lever) >= 0.0


def test_default_pack_is_five_rings():
    pack = pr.default_ring_pack()
    assert [r.width for r in pack] == [3.5e-3] * 3 + [6e-3] * 2
    assert [r.gas_factor for r in pack] == [1.0, 0.25, 0.05, 0.0, 0.0]
    total, details = pr.ring_pack_force(50e5, 5.0, MU, pack, BORE)
    assert total == pytest.approx(sum(d["force"] for d in details))
