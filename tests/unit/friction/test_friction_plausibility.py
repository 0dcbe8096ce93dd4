"""Plausibility of the whole friction model on a synthetic cycle at 1180 rpm.

A made-up but typical pressure trace (polytropic compression/expansion with a
Wiebe-shaped combustion rise, peak 110 bar, constant pressures during gas
exchange), the slider-crank kinematics of Eq. 3-4b, lumped-mass bearing loads
of Eq. 6 and 9 (this cylinder only) and sin^2 valve lifts drive
``total.cylinder_friction`` evaluated as one CasADi SX function mapped over
720 crank angles.  The paper's finding to reproduce: the piston-ring pack
dominates.  Run with ``-s`` to see the per-component fmep.
"""
import math

import casadi as ca
import numpy as np
import pytest

from engine_model.friction import chen_flynn, total

RPM = 2 * math.pi / 60
OMEGA = 1180 * RPM
D, S = 0.14, 0.18
R_CRANK = S / 2
LAM = R_CRANK / 0.340            # rod 340 mm (engine-data.md, D)
A_PIST = math.pi * D**2 / 4
V_D = A_PIST * S
CR = 17.7
M_RECIP = 5.0 + 1.5              # piston assembly + reciprocating rod part
M_ROD_ROT = 3.5
M_CRANK = 6.0
P_ATM = 1.013e5


def kinematics(phi):
    sp, cp = np.sin(phi), np.cos(phi)
    root = np.sqrt(1 - LAM**2 * sp**2)
    x = R_CRANK * (1 - cp) + R_CRANK / LAM * (1 - root)                      # Eq. 3
    dx = R_CRANK * sp * (1 + LAM * cp / root)                                # Eq. 4a / omega
    b = OMEGA**2 * R_CRANK * (cp + LAM * (np.cos(2 * phi) + LAM**2 * sp**4) / root**3)  # Eq. 4b
    beta = np.arcsin(LAM * sp)
    return x, dx, b, beta


def synthetic_pressure(phi, p_peak=110e5):
    """Firing TDC at phi = 0; phi in [-pi*2, 2*pi)."""
    x, _, _, _ = kinematics(phi)
    V_c = V_D / (CR - 1)
    V = V_c + A_PIST * x
    n, p_bdc = 1.36, 1.7e5
    p_poly = p_bdc * ((V_c + V_D) / V) ** n
    deg = np.degrees(phi)
    # Wiebe burned fraction from 2 deg BTDC over 60 deg
    t = np.clip((deg + 2.0) / 60.0, 0.0, None)
    xb = 1 - np.exp(-5.0 * t**2.5)

    def trace(k):
        return p_poly * (1 + k * xb)

    # scale the combustion so that the peak is p_peak
    lo, hi = 0.0, 5.0
    for _ in range(60):
        k = 0.5 * (lo + hi)
        if trace(k)[np.abs(deg) <= 180].max() < p_peak:
            lo = k
        else:
            hi = k
    p = trace(k)
    p = np.where(deg >= 180, 1.9e5, p)      # exhaust stroke
    p = np.where(deg < -180, 1.8e5, p)      # intake stroke (boosted)
    return p


def lift_profile(phi_deg, open_deg, close_deg, lmax=12.5e-3):
    """sin^2 lift over [open, close] (crank degrees), with crank-angle derivatives."""
    dur = math.radians(close_deg - open_deg)
    a = np.radians(phi_deg - open_deg)
    inside = (a > 0) & (a < dur)
    w = 2 * math.pi / dur
    L = np.where(inside, 0.5 * lmax * (1 - np.cos(w * a)), 0.0)
    dL = np.where(inside, 0.5 * lmax * w * np.sin(w * a), 0.0)
    d2L = np.where(inside, 0.5 * lmax * w * w * np.cos(w * a), 0.0)
    return L, dL, d2L


def wrap_deg(d):
    return (d + 360.0) % 720.0 - 360.0


def synthetic_cycle():
    deg = np.arange(-360.0, 360.0, 1.0)
    phi = np.radians(deg)
    p = synthetic_pressure(phi)
    _, dx, b, beta = kinematics(phi)
    F = (p - P_ATM) * A_PIST - M_RECIP * b
    F_thr = F * np.tan(beta)
    u = OMEGA * dx
    # Eq. 6 (big end) and Eq. 9 (main bearing), this cylinder only
    B1x = -M_ROD_ROT * u * OMEGA * np.cos(beta)
    B1y = F / np.cos(beta) - M_ROD_ROT * R_CRANK * OMEGA**2 * np.cos(phi + beta)
    m_rot = M_ROD_ROT + M_CRANK
    B4x = -(F * np.tan(beta) + m_rot * R_CRANK * OMEGA**2 * np.sin(phi))
    B4y = -F + m_rot * R_CRANK * OMEGA**2 * np.cos(phi)
    B1 = np.hypot(B1x, B1y)
    B4 = np.hypot(B4x, B4y)
    # exhaust 130 deg ATDC firing -> 20 deg after gas-exchange TDC (380); intake 340 -> 580
    ex = lift_profile(np.where(deg < -200, deg + 720, deg), 130.0, 380.0)
    inl = lift_profile(np.where(deg < 0, deg + 720, deg), 340.0, 580.0)
    return dict(deg=deg, phi=phi, p=p, dx=dx, F_thr=F_thr, B1=B1, B4=B4, ex=ex, inl=inl)


KEYS = ["ring1", "ring2", "ring3", "oil1", "oil2", "ring_pack", "skirt", "pra", "big_end", "main",
        "bearings", "valve_half", "injection", "shared_aux", "total"]


def friction_function():
    x = ca.SX.sym("x", 13)
    p, dx, F_thr, B1, B4, phi = x[0], x[1], x[2], x[3], x[4], x[5]
    valves = [(x[6], x[7], x[8]), (x[9], x[10], x[11])]
    omega = x[12]
    shared = total.shared_auxiliary_torque(omega)
    r = total.cylinder_friction(p, dx, omega, F_thr, B1, B4, valves, phi=phi,
                                shared_aux_share=shared / 6)
    out = list(r["rings"]) + [r["ring_pack"], r["skirt"], r["pra"], r["big_end"], r["main"],
                              r["bearings"], 0.5 * r["valve"], r["injection"], shared / 6,
                              r["total"]]
    return ca.Function("friction", [x], [ca.vertcat(*out)])


def evaluate_cycle():
    c = synthetic_cycle()
    n = c["deg"].size
    X = np.vstack([c["p"], c["dx"], c["F_thr"], c["B1"], c["B4"], c["phi"], *c["ex"], *c["inl"],
                   np.full(n, OMEGA)])
    out = np.array(friction_function().map(n)(X))
    return c, {k: out[i] for i, k in enumerate(KEYS)}


def test_synthetic_cycle_is_ring_dominated():
    c, tr = evaluate_cycle()
    assert c["p"].max() == pytest.approx(110e5, rel=1e-3)
    fmep = {k: total.fmep_from_degree_trace(v, V_D) for k, v in tr.items()}
    for v in tr.values():
        assert np.all(np.isfinite(v))
    cf = chen_flynn.chen_flynn_fmep(c["p"].max(), chen_flynn.mean_piston_speed(OMEGA, S))
    print("\nper-component fmep at 1180 rpm, p_max 110 bar (bar):")
    for k in KEYS:
        print(f"  {k:11s} {fmep[k] / 1e5:8.4f}")
    print(f"  Chen-Flynn  {cf / 1e5:8.4f}")
    # components add up (Eq. 26)
    assert fmep["total"] == pytest.approx(fmep["pra"] + fmep["bearings"] + fmep["valve_half"]
                                          + fmep["injection"] + fmep["shared_aux"], rel=1e-10)
    # the paper's finding: the ring pack dominates every other component
    for k in ("skirt", "bearings", "valve_half", "injection", "shared_aux"):
        assert fmep["ring_pack"] > fmep[k]
    assert all(fmep[k] >= 0 for k in KEYS)
    # friction torque is a loss at every crank angle
    assert np.all(tr["total"] > -1e-9)


def test_cooler_oil_means_more_ring_friction():
    # paper Fig. 16 discussion: 60 degC oil raises the piston-ring friction
    c = synthetic_cycle()
    i = np.argmin(np.abs(c["deg"] - 90.0))
    hot = total.cylinder_friction(c["p"][i], c["dx"][i], OMEGA, c["F_thr"][i], c["B1"][i],
                                  c["B4"][i])
    cold = total.cylinder_friction(c["p"][i], c["dx"][i], OMEGA, c["F_thr"][i], c["B1"][i],
                                   c["B4"][i], T_oil=333.15)
    assert cold["ring_pack"] > hot["ring_pack"]


def test_gradients_finite_over_the_whole_cycle():
    # dead centres (u = 0, F_thr = 0), ring regime switches, xi = 1 crossings all occur here
    c = synthetic_cycle()
    f = friction_function()
    x = ca.SX.sym("x", 13)
    jac = ca.Function("J", [x], [ca.jacobian(f(x)[-1], x)])
    n = c["deg"].size
    X = np.vstack([c["p"], c["dx"], c["F_thr"], c["B1"], c["B4"], c["phi"], *c["ex"], *c["inl"],
                   np.full(n, OMEGA)])
    J = np.array(jac.map(n)(X))
    assert np.all(np.isfinite(J))
    # and at exact zeros of velocity and thrust together
    X0 = X[:, 360].copy()          # firing TDC: dx = 0, F_thr = 0
    assert X0[1] == pytest.approx(0.0, abs=1e-12) and X0[2] == pytest.approx(0.0, abs=1e-6)
    assert np.all(np.isfinite(np.array(jac(X0))))
