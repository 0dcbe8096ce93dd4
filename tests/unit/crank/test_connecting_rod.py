"""Connecting-rod models (paper Eq. 28, Appendix A) against independent references.

References:
* numpy.linalg.solve of the 3x3 system A4-A6 (as written in the module
  docstring, with the corrected sign of F_rod in A4);
* an independent planar Newton-Euler model (piston and rod as bodies, five
  unknown contact forces, accelerations by finite differences of positions);
* the Lagrangian of the mechanism: inertia torque = -(J eps + 1/2 dJ/dphi omega^2)
  with J from finite differences of positions;
* the two-mass equivalence limit G_rod = m_rod x_rod (L - x_rod);
* cycle integral of the inertia torque at constant speed (zero).
"""
import math

import casadi as ca
import numpy as np
import pytest

from engine_model.crank import connecting_rod as cr
from engine_model.crank import kinematics as kin

# data sheet, section 2
BORE, R, L = 0.140, 0.090, 0.340
M_PIST, M_ROD, X_ROD, G_ROD, M_CRANK = 5.0, 5.0, 0.102, 0.09, 6.0
M_ROD_L, M_ROD_R = 1.5, 3.5
M_L = M_PIST + M_ROD_L
W_1180 = 1180.0 * 2.0 * math.pi / 60.0
GRAV = cr.G_STANDARD

PHIS = np.linspace(-math.pi, 3 * math.pi, 29)[:-1] + 0.05


# ------------------------------------------------ independent geometry ---

def crank_pin(phi):
    return np.array([R * math.sin(phi), R * math.cos(phi)])


def piston_pin(phi):
    return np.array([0.0, R * math.cos(phi) + math.sqrt(L**2 - (R * math.sin(phi)) ** 2)])


def rod_cg(phi, x_rod=X_ROD):
    c, p = crank_pin(phi), piston_pin(phi)
    return c + x_rod * (p - c) / L


def rod_orientation(phi):
    d = piston_pin(phi) - crank_pin(phi)
    return math.atan2(d[1], d[0])


def d1(f, t, h):
    return (-f(t + 2 * h) + 8 * f(t + h) - 8 * f(t - h) + f(t - 2 * h)) / (12 * h)


def d2(f, t, h):
    return (-f(t + 2 * h) + 16 * f(t + h) - 30 * f(t) + 16 * f(t - h) - f(t - 2 * h)) / (12 * h * h)


def newton_euler(phi0, w0, e0, F_g, x_rod=X_ROD, G_rod=G_ROD, m_pist=M_PIST, m_rod=M_ROD,
                 g=0.0):
    """Wall force N and crank tangential force from a 5x5 planar Newton-Euler model.

    Unknowns: N (wall on piston, +x), Q (piston on rod, at the piston pin),
    R (crank pin on rod).  Accelerations are finite differences in time of the
    positions along phi(t) = phi0 + w0 t + e0 t^2 / 2.
    """
    h = 1e-4

    def ph(t):
        return phi0 + w0 * t + 0.5 * e0 * t * t

    a_p = d2(lambda t: piston_pin(ph(t)), 0.0, h)
    a_g = d2(lambda t: rod_cg(ph(t), x_rod), 0.0, h)
    alpha = d2(lambda t: rod_orientation(ph(t)), 0.0, h)
    c, p, gc = crank_pin(phi0), piston_pin(phi0), rod_cg(phi0, x_rod)

    def cross(a, b):
        return a[0] * b[1] - a[1] * b[0]

    # rows: piston x, piston y, rod x, rod y, rod moment about its c.g.
    A = np.zeros((5, 5))
    rhs = np.zeros(5)
    # piston: N - Q = m a_p, gas and weight along -y
    A[0, 0], A[0, 1] = 1.0, -1.0
    rhs[0] = m_pist * a_p[0]
    A[1, 2] = -1.0
    rhs[1] = m_pist * a_p[1] + F_g + m_pist * g
    # rod: Q + R - m g y = m a_g
    A[2, 1], A[2, 3] = 1.0, 1.0
    rhs[2] = m_rod * a_g[0]
    A[3, 2], A[3, 4] = 1.0, 1.0
    rhs[3] = m_rod * a_g[1] + m_rod * g
    # (p - g) x Q + (c - g) x R = G alpha
    rp, rc = p - gc, c - gc
    A[4, 1], A[4, 2] = -rp[1], rp[0]
    A[4, 3], A[4, 4] = -rc[1], rc[0]
    rhs[4] = G_rod * alpha
    N, Qx, Qy, Rx, Ry = np.linalg.solve(A, rhs)
    # torque of the rod's force (-R) on the crank; the crank turns clockwise in
    # this frame (pin at (r sin phi, r cos phi)), so driving = -z component
    torque = -cross(c, -np.array([Rx, Ry]))
    return N, torque / R


def kinetic_energy_inertia(phi, x_rod=X_ROD, G_rod=G_ROD, m_pist=M_PIST, m_rod=M_ROD):
    """J(phi) = 2 KE / omega^2 from finite differences of positions in phi."""
    h = 1e-5
    vp = d1(piston_pin, phi, h)
    vg = d1(lambda q: rod_cg(q, x_rod), phi, h)
    wr = d1(rod_orientation, phi, h)
    return m_pist * vp @ vp + m_rod * vg @ vg + G_rod * wr * wr


def potential_energy(phi, m_pist=M_PIST, m_rod=M_ROD, m_crank=M_CRANK):
    return GRAV * (m_pist * piston_pin(phi)[1] + m_rod * rod_cg(phi)[1]
                   + m_crank * crank_pin(phi)[1])


def rigid(phi, w, e, F_g=0.0, G_rod=G_ROD, x_rod=X_ROD, g=0.0, printed=False):
    return cr.rigid_rod_forces(phi, w, e, F_g, R, L, M_PIST, M_ROD, x_rod, G_rod, g=g,
                               a4_as_printed=printed)


# -------------------------------------------------------------- tests ---

def test_default_split_is_statically_equivalent():
    m_l, m_r = cr.lumped_rod_split(M_ROD, X_ROD, L)
    assert (m_l, m_r) == pytest.approx((M_ROD_L, M_ROD_R), rel=1e-12)
    assert cr.two_mass_equivalent_inertia(M_ROD, X_ROD, L) == pytest.approx(0.12138, rel=1e-12)


@pytest.mark.parametrize("phi", PHIS)
def test_closed_form_matches_numpy_solve_of_a4_a6(phi):
    w, e, F_g = W_1180, 350.0, 2.0e4
    b = kin.piston_acceleration(phi, w, e, R, L)
    wr = kin.rod_angular_velocity(phi, w, R, L)
    er = kin.rod_angular_acceleration(phi, w, e, R, L)
    beta = kin.rod_angle(phi, R, L)
    sb, cb = math.sin(beta), math.cos(beta)
    F_pist = F_g - M_PIST * b
    F1 = -M_ROD * b
    F2 = M_ROD * (L - X_ROD) * er
    F_rod = M_ROD * (L - X_ROD) * wr**2
    # unknowns (F_thr, F3, F4); rows A4 (corrected), A5, A6
    A = np.array([[sb, 0.0, 1.0],
                  [cb, 1.0, 0.0],
                  [-L * cb, 0.0, 0.0]])
    rhs = np.array([-F_rod - F1 * cb - F_pist * cb,
                    F2 + F1 * sb + F_pist * sb,
                    G_ROD * er - F1 * X_ROD * sb - F2 * X_ROD - F_pist * R * math.sin(phi)])
    F_thr, F3, F4 = np.linalg.solve(A, rhs)
    F_T = -(F3 * math.cos(phi + beta) + F4 * math.sin(phi + beta))
    got = rigid(phi, w, e, F_g)
    assert (got.F_thr, got.F3, got.F4, got.F_T) == pytest.approx((F_thr, F3, F4, F_T),
                                                                 rel=1e-12, abs=1e-8)


@pytest.mark.parametrize("phi", PHIS)
def test_rigid_rod_matches_independent_newton_euler(phi):
    w, e, F_g = W_1180, -600.0, 5.0e4
    N, F_T = newton_euler(phi, w, e, F_g, g=GRAV)
    got = rigid(phi, w, e, F_g, g=GRAV)
    assert got.F_thr == pytest.approx(N, rel=1e-6, abs=1e-3)
    assert got.F_T == pytest.approx(F_T, rel=1e-6, abs=1e-3)


@pytest.mark.parametrize("phi", PHIS)
def test_rigid_inertia_torque_is_minus_lagrangian(phi):
    """T_in = -(J eps + 1/2 dJ/dphi omega^2), J from kinetic energy of the parts."""
    w, e = W_1180, 900.0
    h = 1e-4
    J = kinetic_energy_inertia(phi)
    dJ = d1(kinetic_energy_inertia, phi, h)
    T_in = cr.inertia_tangential_force_rigid(phi, w, e, R, L, M_PIST, M_ROD, X_ROD, G_ROD) * R
    assert T_in == pytest.approx(-(J * e + 0.5 * dJ * w * w), rel=1e-6, abs=1e-3)
    assert cr.mechanism_inertia_rigid(phi, R, L, M_PIST, M_ROD, X_ROD, G_ROD) == pytest.approx(
        J, rel=1e-8)
    assert cr.dmechanism_inertia_rigid_dphi(phi, R, L, M_PIST, M_ROD, X_ROD, G_ROD) == \
        pytest.approx(dJ, rel=1e-5, abs=1e-7)


def test_printed_a4_sign_fails_the_independent_checks():
    """The paper's +F_rod in A4 is off by 2 F_rod sin(phi + beta) in F_T."""
    worst = 0.0
    for phi in PHIS:
        _, F_T = newton_euler(phi, W_1180, 0.0, 0.0)
        worst = max(worst, abs(rigid(phi, W_1180, 0.0, printed=True).F_T - F_T))
    assert worst > 1.0e3  # N; about 2 m_rod (L - x_rod) (lambda omega)^2


@pytest.mark.parametrize("phi", PHIS)
@pytest.mark.parametrize("eps", [0.0, 750.0])
def test_rigid_equals_lumped_in_two_mass_equivalence_limit(phi, eps):
    G_eq = cr.two_mass_equivalent_inertia(M_ROD, X_ROD, L)
    F_g, w = 8.0e4, W_1180
    got = rigid(phi, w, eps, F_g, G_rod=G_eq, g=GRAV)
    F_T_l = cr.tangential_force_lumped(phi, w, eps, F_g, R, L, M_L, g=GRAV)
    # the rigid rod also carries the tangential inertia and the weight of its
    # "rotating" part, which the lumped model books in the constant G of Eq. 27a
    # and in the m_r g sin(phi) term of Eq. 28
    rot = -M_ROD_R * R * eps + M_ROD_R * GRAV * math.sin(phi)
    assert got.F_T == pytest.approx(F_T_l + rot, rel=1e-10, abs=1e-6)
    F_thr_l = cr.thrust_force_lumped(phi, w, eps, F_g, R, L, M_L, g=GRAV)
    assert got.F_thr == pytest.approx(F_thr_l, rel=1e-10, abs=1e-6)


def test_printed_a4_breaks_the_equivalence_limit():
    G_eq = cr.two_mass_equivalent_inertia(M_ROD, X_ROD, L)
    phi = 0.4
    F_T_l = cr.tangential_force_lumped(phi, W_1180, 0.0, 0.0, R, L, M_L)
    assert abs(rigid(phi, W_1180, 0.0, G_rod=G_eq, printed=True).F_T - F_T_l) > 500.0


def _cycle_mean(f, n=720):
    phis = np.arange(n) * 2 * math.pi / n  # periodic trapezoid: spectrally accurate
    vals = np.array([f(p) for p in phis])
    return vals.mean(), np.abs(vals).max()


@pytest.mark.parametrize("model", ["lumped", "rigid"])
def test_motored_inertia_torque_does_no_net_work_per_revolution(model):
    w = W_1180
    if model == "lumped":
        def torque(phi):
            return cr.engine_torque_lumped(phi, w, 0.0, 1e5, 1e5, BORE, R, L, M_L,
                                           M_CRANK + M_ROD_R, g=0.0).total
    else:
        def torque(phi):
            return cr.engine_torque_rigid(phi, w, 0.0, 1e5, 1e5, BORE, R, L, M_PIST, M_ROD,
                                          X_ROD, G_ROD, M_CRANK, g=0.0).total
    mean, peak = _cycle_mean(torque)
    assert peak > 100.0  # N m: there is something to cancel
    assert abs(mean) < 1e-12 * peak


@pytest.mark.parametrize("phi", PHIS)
def test_torque_parts_against_virtual_work(phi):
    """Gas torque = p dV/dphi; gravity = -dPE/dphi; inertia = -(J eps + J' w^2 / 2)."""
    w, e, p, p0 = W_1180, 300.0, 60e5, 1e5
    h = 1e-5
    dV = d1(lambda q: kin.cylinder_volume(q, BORE, R, L, 17.7), phi, h)
    dPE = d1(potential_energy, phi, h)
    tr = cr.engine_torque_rigid(phi, w, e, p, p0, BORE, R, L, M_PIST, M_ROD, X_ROD, G_ROD,
                                M_CRANK)
    assert tr.gas == pytest.approx((p - p0) * dV, rel=1e-8)
    assert tr.gravity == pytest.approx(-dPE, rel=1e-7, abs=1e-7)
    assert tr.total == pytest.approx(tr.gas + tr.inertia + tr.gravity, rel=1e-14)
    # lumped: inertia part equals the Eq. 27a reciprocating terms with the sign reversed
    tl = cr.engine_torque_lumped(phi, w, e, p, p0, BORE, R, L, M_L, M_CRANK + M_ROD_R)
    G = kin.reciprocating_inertia(phi, M_L, R, L)
    dG = kin.dreciprocating_inertia_dphi(phi, M_L, R, L)
    assert tl.inertia == pytest.approx(-(G * e + 0.5 * dG * w * w), rel=1e-12, abs=1e-9)
    assert tl.gas == pytest.approx(tr.gas, rel=1e-14)
    # statically equivalent split: the same potential energy, so the same gravity torque
    assert tl.gravity == pytest.approx(tr.gravity, rel=1e-10, abs=1e-9)


def _extremes(vals):
    n = len(vals)
    return [vals[k] for k in range(n)
            if (vals[k] > vals[k - 1] and vals[k] >= vals[(k + 1) % n])
            or (vals[k] < vals[k - 1] and vals[k] <= vals[(k + 1) % n])]


def _inertia_force_curves(G_rod, n=1440):
    phis = np.arange(n) * 2 * math.pi / n
    lump = np.array([cr.inertia_tangential_force_lumped(p, W_1180, 0.0, R, L, M_L)
                     for p in phis])
    rig = np.array([cr.inertia_tangential_force_rigid(p, W_1180, 0.0, R, L, M_PIST, M_ROD,
                                                      X_ROD, G_rod) for p in phis])
    return lump, rig


def test_fig6_ordering_follows_the_sign_of_the_inertia_defect():
    """Which model has the larger inertia-force extremes (paper Fig. 6).

    The two models differ only by the couple (G_rod - m x_rod (L - x_rod)) eps_rod.
    With the data sheet's G_rod = 0.09 kg m^2, below the two-mass value 0.121,
    the *rigid* model has the larger extremes (about +3 % at 1180 rpm): the
    opposite of the paper's Fig. 6 statement.  The paper's ordering appears for
    G_rod above 0.121 kg m^2.
    """
    lump, rig = _inertia_force_curves(G_ROD)
    el, er = _extremes(lump), _extremes(rig)
    assert len(el) == len(er) == 4
    assert all(abs(b) > abs(a) for a, b in zip(el, er))  # default data: rigid larger
    assert 150.0 < np.abs(rig - lump).max() < 250.0  # N

    lump, rig = _inertia_force_curves(1.25 * cr.two_mass_equivalent_inertia(M_ROD, X_ROD, L))
    el, er = _extremes(lump), _extremes(rig)
    assert len(el) == len(er) == 4
    assert all(abs(a) > abs(b) for a, b in zip(el, er))  # Fig. 6 ordering


@pytest.mark.parametrize("sym", [ca.SX, ca.MX])
def test_rigid_model_is_symbolic(sym):
    phi, w, e, fg = sym.sym("phi"), sym.sym("w"), sym.sym("e"), sym.sym("fg")
    out = cr.tangential_force_rigid(phi, w, e, fg, R, L, M_PIST, M_ROD, X_ROD, G_ROD)
    f = ca.Function("f", [phi, w, e, fg], [out])
    ref = cr.tangential_force_rigid(0.9, 120.0, 40.0, 3e4, R, L, M_PIST, M_ROD, X_ROD, G_ROD)
    assert isinstance(ref, float)
    assert float(f(0.9, 120.0, 40.0, 3e4)) == pytest.approx(ref, rel=1e-13)
