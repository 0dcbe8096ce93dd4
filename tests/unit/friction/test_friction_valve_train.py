"""Valve train: Eq. 22a, corrected 22b, 23, 24 and the xi = 1 join."""
import math

import casadi as ca
import pytest

from engine_model.friction import valve_train as vt

MU = 0.0152
OMEGA = 1180 * 2 * math.pi / 60
E, NU = 210e9, 0.3


def e_prime():
    # two steel bodies: 2/E' = 2 (1 - nu^2) / E
    return E / (1 - NU**2)


def hertz_by_hand(F, L_cam, R):
    # Johnson: b = sqrt(4 P R / (pi E*)), 1/E* = 2 (1 - nu^2)/E, P = F / L_cam
    E_star = E / (2 * (1 - NU**2))
    return math.sqrt(4 * (F / L_cam) * R / (math.pi * E_star))


def dh_by_hand(mu, u_e, w, R):
    Ep = e_prime()
    U, G, W = mu * u_e / (Ep * R), 2e-8 * Ep, w / (Ep * R)
    return 2.65 * R * U**0.7 * G**0.54 * W**-0.13


def test_reduced_modulus_steel():
    assert vt.reduced_modulus() == pytest.approx(e_prime(), rel=1e-14)


def test_hertz_half_width():
    for F, R in [(400.0, 0.022), (1500.0, 0.005)]:
        assert vt.hertz_half_width(F / 0.033, R, e_prime()) == pytest.approx(
            hertz_by_hand(F, 0.033, R), rel=1e-13)


def test_dowson_higginson():
    for u_e, w, R in [(0.7, 11000.0, 0.022), (3.0, 40000.0, 0.01)]:
        h = vt.dowson_higginson_hmin(MU, u_e, w, R, e_prime(), u_eps=0.0)
        assert h == pytest.approx(dh_by_hand(MU, u_e, w, R), rel=1e-12)
    # order of magnitude on the base circle: a few tenths of a micrometre
    h = vt.dowson_higginson_hmin(MU, 0.25 * OMEGA * 0.022, 360 / 0.033, 0.022, e_prime())
    assert 0.05e-6 < h < 1e-6


def test_cam_force_eq23():
    # (F0 + K_s L / 2) A_R + m a_tip
    L, a = 8e-3, -150.0
    assert vt.cam_force(L, a) == pytest.approx((360 + 25000 * L / 2) * 1.0 + 0.4 * a, rel=1e-14)
    # tappet acceleration from the crank-angle lift profile
    assert vt.tappet_acceleration(0.01, -0.02, OMEGA, 5.0) == pytest.approx(
        OMEGA**2 * -0.02 + 5.0 * 0.01, rel=1e-14)


def test_flat_tappet_kinematics():
    L, dL, d2L = 4e-3, 6e-3, 2e-3           # per crank radian
    k = vt.flat_tappet_kinematics(L, dL, d2L, OMEGA)
    w_cam, s_tt = OMEGA / 2, 4 * d2L         # cam angle = crank angle / 2
    assert k["rho"] == pytest.approx(0.022 + L + s_tt, rel=1e-12)
    # a nose radius that would be negative is floored at 3 mm
    assert vt.flat_tappet_kinematics(12e-3, 0.0, -0.012, OMEGA)["rho"] == pytest.approx(3e-3, rel=1e-6)
    assert k["u_s"] == pytest.approx(w_cam * (0.022 + L), rel=1e-14)
    assert k["u_e"] == pytest.approx(w_cam * (0.022 + L + 2 * s_tt) / 2, rel=1e-14)


def test_friction_force_branches_away_from_join():
    F_cam, z, u_s, h = 500.0, 1e-4, 1.4, 0.3e-6
    # both tails of the join are exponential: outside xi = 1 +- 0.2 the printed
    # branches hold to 1e-6 of the boundary force scale 0.11 F_cam
    tol = 1e-6 * 0.11 * F_cam
    for xi in (0.0, 0.3, 0.8):   # Eq. 22a
        assert vt.valve_friction_force(F_cam, xi, z, MU, u_s, h) == pytest.approx(
            0.11 * F_cam * (1 - xi), abs=tol, rel=(0.01 / u_s) ** 2)  # sign(u_s) rounding
    for xi in (1.2, 2.0, 5.0):   # corrected Eq. 22b: 2 z L_cam mu u_s / h
        assert vt.valve_friction_force(F_cam, xi, z, MU, u_s, h) == pytest.approx(
            2 * z * 0.033 * MU * u_s / h, abs=tol)


def test_join_at_xi_1_is_smooth():
    xi = ca.SX.sym("xi")
    e = vt.valve_friction_force(500.0, xi, 1e-4, MU, 1.4, 0.3e-6)
    f = ca.Function("f", [xi], [e, ca.gradient(e, xi)])
    vals = [float(f(x)[1]) for x in (1 - 1e-7, 1.0, 1 + 1e-7)]
    assert all(math.isfinite(v) for v in vals)
    assert vals[0] == pytest.approx(vals[2], rel=1e-4)
    assert float(f(1.0)[0]) > 0.0


def test_whole_chain_finite_gradients_including_standstill():
    x = ca.SX.sym("x", 4)  # lift, dL, d2L, omega
    out = vt.valve_friction(x[0], x[1], x[2], x[3], MU)
    e = ca.vertcat(out["force"], out["torque"], out["xi"])
    f = ca.Function("f", [x], [e, ca.jacobian(e, x)])
    for x0 in ([0.0, 0.0, 0.0, OMEGA], [6e-3, 0.01, -0.015, OMEGA], [12.5e-3, 0.0, -0.012, OMEGA],
               [3e-3, 0.01, 0.0, 0.0]):
        v, J = f(x0)
        assert all(math.isfinite(float(t)) for t in ca.vertsplit(v))
        assert all(math.isfinite(float(t)) for t in ca.vertsplit(ca.vec(J)))
    # at rest the friction vanishes
    assert abs(float(f([3e-3, 0.01, 0.0, 0.0])[0][0])) < 1e-9
    # torque Eq. 24: F R_cam
    v = vt.valve_friction(6e-3, 0.01, -0.015, OMEGA, MU)
    assert v["torque"] == pytest.approx(v["force"] * 0.022, rel=1e-14)
