"""Slider-crank kinematics (Eq. 3, 4a, 4b, A2, A3) against independent references.

References: central finite differences in time of Eq. 3 along a trajectory
whose speed varies (so eps != 0), finite differences in crank angle, the
literal printed formulas, and closed-form volumes from bore, stroke and CR.
"""
import math

import casadi as ca
import numpy as np
import pytest

from engine_model.crank import kinematics as kin

# data sheet, section 2
BORE, R, L_ROD, CR = 0.140, 0.090, 0.340, 17.7
M_L = 5.0 + 1.5


def trajectory(t):
    """phi(t), omega(t), eps(t): cubic in t, so speed and acceleration both vary."""
    phi0, w0, e0, jerk = 0.3, 123.6, 400.0, 2.0e4
    phi = phi0 + w0 * t + 0.5 * e0 * t**2 + jerk * t**3 / 6.0
    w = w0 + e0 * t + 0.5 * jerk * t**2
    e = e0 + jerk * t
    return phi, w, e


TIMES = np.linspace(0.0, 0.05, 41)  # about 1.2 revolutions
H_T = 1.0e-4  # s; fourth-order stencils below keep truncation far under the tolerances


def d1(f, t, h=H_T):
    """Fourth-order central first derivative."""
    return (-f(t + 2 * h) + 8 * f(t + h) - 8 * f(t - h) + f(t - 2 * h)) / (12 * h)


def d2(f, t, h=H_T):
    """Fourth-order central second derivative."""
    return (-f(t + 2 * h) + 16 * f(t + h) - 30 * f(t) + 16 * f(t - h) - f(t - 2 * h)) / (12 * h * h)


def x_of_t(t):
    return kin.piston_displacement(trajectory(t)[0], R, L_ROD)


def beta_of_t(t):
    return kin.rod_angle(trajectory(t)[0], R, L_ROD)


def test_trajectory_really_accelerates():
    eps = [trajectory(t)[2] for t in TIMES]
    assert min(abs(e) for e in eps) > 100.0  # eps never near zero on the samples


@pytest.mark.parametrize("t", TIMES)
def test_velocity_matches_time_derivative_of_eq3(t):
    phi, w, _ = trajectory(t)
    fd = d1(x_of_t, t)
    assert kin.piston_velocity(phi, w, R, L_ROD) == pytest.approx(fd, rel=1e-7, abs=1e-6)


@pytest.mark.parametrize("t", TIMES)
def test_acceleration_with_eps_matches_second_time_derivative_of_eq3(t):
    phi, w, e = trajectory(t)
    fd = d2(x_of_t, t)
    b = kin.piston_acceleration(phi, w, e, R, L_ROD)
    assert b == pytest.approx(fd, rel=1e-7, abs=1e-4)


def test_eps_term_of_eq4b_is_resolved_by_the_check():
    """Dropping eps would fail the finite-difference test by orders of magnitude."""
    err_with, err_without = 0.0, 0.0
    for t in TIMES:
        phi, w, e = trajectory(t)
        fd = d2(x_of_t, t)
        err_with = max(err_with, abs(kin.piston_acceleration(phi, w, e, R, L_ROD) - fd))
        err_without = max(err_without, abs(kin.piston_acceleration(phi, w, 0.0, R, L_ROD) - fd))
    assert err_without > 1e4 * err_with
    assert err_without > 10.0  # m/s^2


@pytest.mark.parametrize("phi", np.linspace(-3.0, 9.0, 25))
def test_acceleration_equals_printed_eq4b(phi):
    w, e = 130.0, -250.0
    lam = R / L_ROD
    S = math.sqrt(1 - lam**2 * math.sin(phi) ** 2)
    u = w * R * math.sin(phi) * (1 + lam * math.cos(phi) / S)  # Eq. 4a as printed
    b_print = w**2 * R * (math.cos(phi) + lam * (math.cos(2 * phi) + lam**2 * math.sin(phi) ** 4)
                          / S**3 + (1 / w**2) * e * u / (R * w))
    assert kin.piston_velocity(phi, w, R, L_ROD) == pytest.approx(u, rel=1e-12)
    assert kin.piston_acceleration(phi, w, e, R, L_ROD) == pytest.approx(b_print, rel=1e-12,
                                                                         abs=1e-9)


@pytest.mark.parametrize("phi", np.linspace(-3.0, 9.0, 25))
def test_rod_angle_is_signed(phi):
    beta = kin.rod_angle(phi, R, L_ROD)
    assert math.sin(beta) == pytest.approx(R / L_ROD * math.sin(phi), abs=1e-14)
    assert math.cos(beta) > 0
    # geometric closure: crank pin and piston pin on the cylinder axis
    assert R * math.sin(phi) - L_ROD * math.sin(beta) == pytest.approx(0.0, abs=1e-14)
    x = (R + L_ROD) - (R * math.cos(phi) + L_ROD * math.cos(beta))
    assert kin.piston_displacement(phi, R, L_ROD) == pytest.approx(x, abs=1e-14)


@pytest.mark.parametrize("t", TIMES)
def test_rod_angular_velocity_and_acceleration_match_fd_of_beta(t):
    phi, w, e = trajectory(t)
    fd1 = d1(beta_of_t, t)
    fd2 = d2(beta_of_t, t)
    assert kin.rod_angular_velocity(phi, w, R, L_ROD) == pytest.approx(fd1, rel=1e-7, abs=1e-5)
    assert kin.rod_angular_acceleration(phi, w, e, R, L_ROD) == pytest.approx(
        fd2, rel=1e-5, abs=0.05)


@pytest.mark.parametrize("phi", np.linspace(-3.0, 9.0, 13))
def test_rod_angular_terms_equal_printed_a2_a3(phi):
    w, e = 125.0, 800.0
    lam = R / L_ROD
    S = math.sqrt(1 - lam**2 * math.sin(phi) ** 2)
    a2 = lam * w * math.cos(phi) / S
    a3 = lam * w**2 * math.sin(phi) * (lam**2 - 1) / S**3 + lam * e * math.cos(phi) / S
    assert kin.rod_angular_velocity(phi, w, R, L_ROD) == pytest.approx(a2, rel=1e-12, abs=1e-12)
    assert kin.rod_angular_acceleration(phi, w, e, R, L_ROD) == pytest.approx(a3, rel=1e-12,
                                                                             abs=1e-9)


def test_volume_at_dead_centres():
    area = math.pi * BORE**2 / 4
    v_d = area * 2 * R
    v_c = v_d / (CR - 1)
    assert v_d == pytest.approx(2.771e-3, rel=1e-3)  # data sheet: 2.771 L per cylinder
    assert kin.swept_volume(BORE, R) == pytest.approx(v_d, rel=1e-14)
    assert kin.cylinder_volume(0.0, BORE, R, L_ROD, CR) == pytest.approx(v_c, rel=1e-14)
    assert kin.cylinder_volume(math.pi, BORE, R, L_ROD, CR) == pytest.approx(v_c + v_d, rel=1e-14)
    ratio = kin.cylinder_volume(math.pi, BORE, R, L_ROD, CR) / kin.cylinder_volume(
        4 * math.pi, BORE, R, L_ROD, CR)
    assert ratio == pytest.approx(CR, rel=1e-12)


@pytest.mark.parametrize("phi", np.linspace(-3.0, 9.0, 25))
def test_dV_dphi_matches_fd(phi):
    h = 1e-6
    fd = (kin.cylinder_volume(phi + h, BORE, R, L_ROD, CR)
          - kin.cylinder_volume(phi - h, BORE, R, L_ROD, CR)) / (2 * h)
    assert kin.dV_dphi(phi, BORE, R, L_ROD) == pytest.approx(fd, rel=1e-7, abs=1e-12)


@pytest.mark.parametrize("phi", np.linspace(-3.0, 9.0, 25))
def test_dG_dphi_matches_fd(phi):
    h = 1e-6
    fd = (kin.reciprocating_inertia(phi + h, M_L, R, L_ROD)
          - kin.reciprocating_inertia(phi - h, M_L, R, L_ROD)) / (2 * h)
    assert kin.dreciprocating_inertia_dphi(phi, M_L, R, L_ROD) == pytest.approx(
        fd, rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("t", TIMES[::4])
def test_eq27a_reciprocating_terms_are_the_power_of_the_reciprocating_mass(t):
    """G eps + 1/2 dG/dphi omega^2 times omega = d/dt (1/2 m_l u^2)."""
    phi, w, e = trajectory(t)

    def ke(tt):
        p, ww, _ = trajectory(tt)
        return 0.5 * M_L * kin.piston_velocity(p, ww, R, L_ROD) ** 2

    power_fd = d1(ke, t, h=2e-5)
    torque = (kin.reciprocating_inertia(phi, M_L, R, L_ROD) * e
              + 0.5 * kin.dreciprocating_inertia_dphi(phi, M_L, R, L_ROD) * w**2)
    assert torque * w == pytest.approx(power_fd, rel=1e-6, abs=1e-3)


def test_liner_area_includes_clearance_height():
    area = math.pi * BORE**2 / 4
    h_c = area * 2 * R / (CR - 1) / area
    assert kin.liner_area(0.0, BORE, R, L_ROD, CR) == pytest.approx(math.pi * BORE * h_c, rel=1e-13)
    assert kin.liner_area(math.pi, BORE, R, L_ROD, CR) == pytest.approx(
        math.pi * BORE * (2 * R + h_c), rel=1e-13)
    # Annand's A = 2 A_pist + A'; the liner area times D/4 is the gas volume
    phi = 1.1
    a = kin.heat_transfer_area(phi, BORE, R, L_ROD, CR)
    assert a == pytest.approx(2 * area + kin.liner_area(phi, BORE, R, L_ROD, CR), rel=1e-14)
    assert kin.liner_area(phi, BORE, R, L_ROD, CR) * BORE / 4 == pytest.approx(
        kin.cylinder_volume(phi, BORE, R, L_ROD, CR), rel=1e-13)


@pytest.mark.parametrize("sym", [ca.SX, ca.MX])
def test_symbolic_inputs_give_same_numbers(sym):
    phi, w, e = sym.sym("phi"), sym.sym("w"), sym.sym("e")
    outs = [kin.piston_acceleration(phi, w, e, R, L_ROD),
            kin.rod_angular_acceleration(phi, w, e, R, L_ROD),
            kin.cylinder_volume(phi, BORE, R, L_ROD, CR),
            kin.dreciprocating_inertia_dphi(phi, M_L, R, L_ROD)]
    assert all(isinstance(o, sym) for o in outs)
    f = ca.Function("f", [phi, w, e], outs)
    got = [float(v) for v in f(0.7, 120.0, 50.0)]
    ref = [kin.piston_acceleration(0.7, 120.0, 50.0, R, L_ROD),
           kin.rod_angular_acceleration(0.7, 120.0, 50.0, R, L_ROD),
           kin.cylinder_volume(0.7, BORE, R, L_ROD, CR),
           kin.dreciprocating_inertia_dphi(0.7, M_L, R, L_ROD)]
    assert got == pytest.approx(ref, rel=1e-13)
    assert all(isinstance(v, float) for v in ref)
