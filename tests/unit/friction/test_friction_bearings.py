"""Bearings: corrected Eq. 20 (Ocvirk), corrected Eq. 19, Eq. 21."""
import math

import casadi as ca
import numpy as np
import pytest

from engine_model.friction import bearings as br

MU = 0.0152
OMEGA = 1180 * 2 * math.pi / 60
MAIN = dict(R=57.5e-3, c=0.135e-3, L=52e-3)
BIG = dict(R=49.8e-3, c=0.135e-3, L=62e-3)


def ocvirk_rhs(a):
    # Ocvirk short bearing, right side of corrected Eq. 20, written out
    return math.pi * a * math.sqrt(1 + (16 / math.pi**2 - 1) * a * a) / (1 - a * a) ** 2


def paper_lhs(B, mu, omega, R, c, L):
    # the paper's printed left side of Eq. 20, unsimplified
    return (B / L) / (R * omega * mu) * (c / R) ** 2 * (2 * R / L) ** 2


def bisect_alpha(W):
    lo, hi = 0.0, 1.0 - 1e-15
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if ocvirk_rhs(mid) < W:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def casadi_root_of_residual(B, geom, omega=OMEGA):
    y = ca.SX.sym("y")
    r = br.eccentricity_residual(y, B, MU, omega, geom["R"], geom["c"], geom["L"], omega_eps=0.0)
    solver = ca.rootfinder("ecc", "newton", ca.Function("g", [y], [r]), {"abstol": 1e-14})
    return math.tanh(float(solver(0.5)))


def test_load_number_equals_paper_left_side():
    for B in (1e3, 3e4, 1.2e5):
        W = br.load_number(B, MU, OMEGA, **MAIN, omega_eps=0.0)
        assert W == pytest.approx(paper_lhs(B, MU, OMEGA, **MAIN), rel=1e-13)


def test_rhs_constant_is_0621():
    assert br.SHORT_BEARING_K == pytest.approx(0.6211, abs=1e-4)
    for a in (0.0, 0.2, 0.5, 0.9, 0.99):
        assert br.ocvirk_load_function(a) == pytest.approx(ocvirk_rhs(a), rel=1e-13, abs=1e-15)
        assert br.ocvirk_load_function_y(math.atanh(a)) == pytest.approx(ocvirk_rhs(a), rel=1e-12,
                                                                         abs=1e-15)


@pytest.mark.parametrize("B", [50.0, 2e3, 1e4, 4e4, 1e5, 2.5e5])
@pytest.mark.parametrize("geom", [MAIN, BIG], ids=["main", "big_end"])
def test_residual_root_equals_bisection(B, geom):
    W = paper_lhs(B, MU, OMEGA, **geom)
    a_bisect = bisect_alpha(W)
    # the DAE residual solved by a Newton root finder
    assert casadi_root_of_residual(B, geom) == pytest.approx(a_bisect, abs=1e-9)
    # the offline solver and the explicit (guess + Newton) form
    assert br.solve_eccentricity(B, MU, OMEGA, **geom, omega_eps=0.0) == pytest.approx(
        a_bisect, abs=1e-9)
    Wm = br.load_number(B, MU, OMEGA, **geom, omega_eps=0.0)
    assert math.tanh(br.eccentricity_explicit(Wm)) == pytest.approx(a_bisect, abs=1e-9)
    # the initial guess alone is within 0.006 in alpha
    assert math.tanh(br.initial_guess_y(W)) == pytest.approx(a_bisect, abs=0.006)


def test_default_omega_floor_is_invisible_at_running_speed():
    for B in (2e3, 4e4):
        a0 = br.solve_eccentricity(B, MU, OMEGA, **MAIN, omega_eps=0.0)
        assert br.solve_eccentricity(B, MU, OMEGA, **MAIN) == pytest.approx(a0, rel=1e-4)


def test_initial_guess_over_all_load_numbers():
    for W in np.logspace(-6, 8, 57):
        a = bisect_alpha(W)
        assert abs(math.tanh(br.initial_guess_y(W)) - a) < 0.006
        assert abs(math.tanh(br.eccentricity_explicit(W)) - a) < 1e-12


def test_residual_is_well_conditioned_on_alpha_0_to_099():
    # slope dr/dy between ~1 and ~4.5 everywhere; r bounded for bounded inputs
    y = ca.SX.sym("y")
    W = ca.SX.sym("W")
    G = br.ocvirk_load_function_y(y)
    r = ca.asinh(G) - ca.asinh(W)
    f = ca.Function("f", [y, W], [r, ca.jacobian(r, y)])
    for a in np.linspace(0.0, 0.99, 100):
        val, slope = f(math.atanh(a), 30.0)
        assert 1.0 < float(slope) < 4.5
        assert abs(float(val)) < 10.0


def test_no_nan_at_zero_speed_or_zero_load():
    for B, omega in [(0.0, OMEGA), (3e4, 0.0), (0.0, 0.0)]:
        out = br.bearing_friction(B, MU, omega, **MAIN)
        for k in ("W", "y", "alpha", "force", "torque"):
            assert math.isfinite(out[k])
        assert 0.0 <= out["alpha"] < 1.0
    assert br.bearing_friction(0.0, MU, OMEGA, **MAIN)["alpha"] == 0.0
    assert br.bearing_friction(3e4, MU, 0.0, **MAIN)["force"] == pytest.approx(0.0, abs=1e-12)


def test_gradients_finite_near_alpha_zero():
    B, omega = ca.SX.sym("B"), ca.SX.sym("w")
    out = br.bearing_friction(B, MU, omega, **MAIN)
    e = ca.vertcat(out["alpha"], out["torque"])
    f = ca.Function("f", [B, omega], [ca.jacobian(e, ca.vertcat(B, omega))])
    for B0, w0 in [(0.0, OMEGA), (1e-3, OMEGA), (3e4, 0.0), (3e4, OMEGA)]:
        J = np.array(f(B0, w0))
        assert np.all(np.isfinite(J))
    # residual gradient at alpha = 0
    y = ca.SX.sym("y")
    r = br.eccentricity_residual(y, 0.0, MU, OMEGA, **MAIN)
    g = float(ca.Function("g", [y], [ca.jacobian(r, y)])(0.0))
    assert g == pytest.approx(math.pi)


def friction_force_by_hand(a, B, mu, omega, R, c, L):
    # corrected Eq. 19: attitude angle from tan(phi) = pi sqrt(1-a^2) / (4 a)
    phi_att = math.atan2(math.pi * math.sqrt(1 - a * a), 4 * a)
    e = a * c
    return (2 * math.pi * mu * R**2 * omega * L / (c * math.sqrt(1 - a * a))
            + e * B / (2 * R) * math.sin(phi_att))


@pytest.mark.parametrize("B", [1e3, 2e4, 8e4])
@pytest.mark.parametrize("geom", [MAIN, BIG], ids=["main", "big_end"])
def test_friction_force_and_torque_eq19_21(B, geom):
    a = bisect_alpha(paper_lhs(B, MU, OMEGA, **geom))
    F = friction_force_by_hand(a, B, MU, OMEGA, **geom)
    assert br.bearing_friction_force(a, B, MU, OMEGA, **geom, omega_eps=0.0) == pytest.approx(
        F, rel=1e-12)
    out = br.bearing_friction(B, MU, OMEGA, **geom, omega_eps=0.0)
    assert out["force"] == pytest.approx(F, rel=1e-9)
    assert out["torque"] == pytest.approx(F * geom["R"], rel=1e-9)   # Eq. 21


def test_attitude_sin_limits():
    assert br.attitude_angle_sin(0.0) == pytest.approx(1.0)
    assert br.attitude_angle_sin(0.999999) < 0.01


def test_residual_as_algebraic_equation_in_idas():
    # a load sweeping 0.5-60 kN twice per "cycle"; y is IDAS's algebraic variable
    t, x, y = ca.SX.sym("t"), ca.SX.sym("x"), ca.SX.sym("y")
    B = 3e4 * (1.0 + 0.98 * ca.sin(2 * t)) + 1e2
    r = br.eccentricity_residual(y, B, MU, OMEGA, **MAIN)
    torque = br.bearing_friction(B, MU, OMEGA, **MAIN, y=y)["torque"]
    dae = {"t": t, "x": x, "z": y, "ode": torque, "alg": r}
    ts = np.linspace(0.0, 3.0, 31)
    y0 = float(br.initial_guess_y(br.load_number(3e4 + 1e2, MU, OMEGA, **MAIN)))
    integ = ca.integrator("I", "idas", dae, 0.0, ts[1:], {"abstol": 1e-10, "reltol": 1e-10})
    sol = integ(x0=0.0, z0=y0)
    alphas = np.tanh(np.array(sol["zf"]).ravel())
    for tk, a in zip(ts[1:], alphas):
        Bk = 3e4 * (1.0 + 0.98 * math.sin(2 * tk)) + 1e2
        assert a == pytest.approx(bisect_alpha(float(br.load_number(Bk, MU, OMEGA, **MAIN))),
                                  abs=1e-7)
