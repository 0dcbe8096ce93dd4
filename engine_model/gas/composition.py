"""Composition of the working medium from one state per gas volume.

State: ``f``, the burnt-fuel mass fraction (kg of fuel burnt per kg of gas).  The
gas is (1 - f) kg of air plus the products of f kg of C12H26.  Per kg of gas
(amounts in mol/kg)::

    n_F = f / M_F,  O2_air = 0.2095 (1 - f) / M_air,  N2 = 0.7905 (1 - f) / M_air
    atoms:  C = 12 n_F,  H = 26 n_F,  O = 2 O2_air,  N = 2 N2
    Phi = (f / (1 - f)) / FAR_st

Products (paper, "General process description"): O2, N2, CO2, H2O, CO.  All H goes
to H2O (13 n_F).  With E = 2 O2_air - 37 n_F = 37 n_F (1/Phi - 1) (twice the O2
left over by complete combustion) every product set with CO = z satisfies the
C, H, O, N balances exactly::

    CO = z,  CO2 = C - z,  O2 = (E + z) / 2,  H2O = 13 n_F,  N2 = N2_air

so one number, z, is all that differs between the regimes:

* frozen complete combustion: z_c = max(0, -E) (lean: excess O2, no CO; rich: no
  O2, O deficit as CO), with the corner at Phi = 1 rounded as
  z_c = 0.5 (sqrt(E^2 + 4 rho^2) - E) = smooth_max(0, -E, 2 rho),
  rho = PHI_CORNER_WIDTH / 2 * 37 n_F, so z_c (E + z_c) = rho^2: the O2 and CO
  "tails" fall off as 1/|1/Phi - 1|; 0.77 % of the carbon is CO at Phi = 1,
  0.017 % at Phi = 0.9, and rich frozen gas keeps O2 = rho^2/(2|E|) (0.0045 % of
  the O2 of its air at Phi = 1.2);
* CO2 = CO + 1/2 O2 equilibrium (:func:`equilibrium_co`), with
  Kp(T) = exp(-(g_CO + g_O2/2 - g_CO2) / (R_u T)) from the NASA data at p° = 1 atm::

      x_CO x_O2^(1/2) / x_CO2 * (p / p°)^(1/2) = Kp

  applied only where Phi > 1 and T > 1400 K [P], switched in with
  w = logistic_step(T - 1400 K, T_EQ_WIDTH) * logistic_step(Phi - 1, PHI_EQ_WIDTH)::

      z = (1 - w) z_c + w z_eq

  A convex blend of two points of the same element-balanced line, so the balance
  stays exact and every amount stays positive.

Realizable range.  With only these five species the gas can hold at most the
fuel whose H burns to H2O and C to CO: Phi <= PHI_REALIZABLE = 37/25 = 1.48.
Beyond it the element balance forces CO2 < 0.  The functions stay smooth and
finite up to f = 2 f_st (Phi = 2.14) and beyond, keeping the balance exact, but
the species vector there is an extrapolation (negative Y_CO2); the combustion
model must not burn fuel past the oxygen available (see :func:`oxygen_limit`).

Energy bookkeeping.  Sensible properties carry no formation enthalpy; CO present
in the gas holds chemical energy that LHV times the burn rate counts as released
(:func:`co_chemical_energy` gives it, for the caller to decide).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from engine_model.core.smooth import logistic_step, softplus, softplus_wide
from engine_model.gas import thermo
from engine_model.gas.species_data import (
    FAR_STOICH,
    FUEL_C,
    FUEL_H,
    I_CO,
    I_CO2,
    I_H2O,
    I_N2,
    I_O2,
    M_AIR,
    M_FUEL,
    MOLAR_MASS,
    N_SPECIES,
    O2_PER_FUEL,
    P_REF,
    R_U,
    T_REF,
    X_N2_AIR,
    X_O2_AIR,
)

#: Highest Phi the five species can represent (all C to CO, all H to H2O): 37/25.
PHI_REALIZABLE = 2.0 * O2_PER_FUEL / (FUEL_C + FUEL_H / 2.0)
#: Rounding of the lean/rich corner of complete combustion, in units of 1/Phi - 1.
PHI_CORNER_WIDTH = 0.005
#: Equilibrium switch: temperature threshold [P], K, and tanh width, K
#: (weight 0.05 -> 0.95 over 1363-1437 K).
T_EQ = 1400.0
T_EQ_WIDTH = 25.0
#: Equilibrium switch: tanh width in Phi around Phi = 1 [P threshold]
#: (weight 0.05 -> 0.95 over Phi = 0.985-1.015).
PHI_EQ_WIDTH = 0.01
#: Softplus width (relative to the carbon amount) keeping the equilibrium's CO2
#: capacity C + E positive past PHI_REALIZABLE.  Relative error of the capacity
#: exp(-x) / x, x = (C + E) / (width C): 2e-28 at Phi = 1.4, 2e-11 at 1.45, 1e-4
#: at 1.47; the rounded corner spans about +-0.0015 in Phi around 1.48.
CO2_LIMIT_WIDTH = 0.002
#: Floor of the carbon amount used inside the equilibrium (f <= 0), mol/kg.
CARBON_FLOOR = 1e-9
#: Floors that keep every intermediate of the equilibrium solve (and its
#: derivatives) inside the double range far from the physical range: the CO2
#: capacity is floored at 1e-30 of the carbon (below round-off), and Kp is
#: evaluated at T_k = 400 K + 20 K softplus((T - 400 K) / 20 K), which differs
#: from T by 4e-21 K at 1400 K and by 1e-3 K at 600 K, where the switch weight
#: is 2e-28.
CAPACITY_FLOOR = 1e-30
T_KP_FLOOR = 400.0
T_KP_FLOOR_WIDTH = 20.0
#: Newton steps of the equilibrium solve, step limit and initial-guess clamp.
NEWTON_STEPS = 6
NEWTON_MAX_STEP = 5.0
THETA_CLAMP = 600.0

_MW = MOLAR_MASS


# --- helpers -------------------------------------------------------------------
def _numeric(*args):
    return all(a is None or isinstance(a, (int, float, np.floating, np.integer))
               for a in args)


def _pack(values, numeric):
    if numeric:
        return np.array([float(v) for v in values])
    return ca.vertcat(*values)


def _sigmoid(x):
    return logistic_step(x, 2.0)  # 1 / (1 + exp(-x))


def _split(r, E):
    """(z, E + z) with z (E + z) = r^2, z > 0, E + z > 0, without cancellation."""
    eta = ca.asinh(E / (2.0 * r))
    return r * ca.exp(-eta), r * ca.exp(eta)


# --- mixture state from f ------------------------------------------------------
def phi(f):
    """Equivalence ratio of gas with burnt-fuel mass fraction f: (f / (1 - f)) / FAR_st."""
    return f / ((1.0 - f) * FAR_STOICH)


def f_from_phi(Phi):
    """Inverse of :func:`phi`: f = Phi FAR_st / (1 + Phi FAR_st)."""
    far = Phi * FAR_STOICH
    return far / (1.0 + far)


def oxygen_limit():
    """Burnt-fuel fraction at PHI_REALIZABLE (the most fuel the 5 species can hold)."""
    return f_from_phi(PHI_REALIZABLE)


def element_moles(f):
    """Atoms per kg of gas, mol/kg: dict with C, H, O, N (air plus burnt fuel)."""
    nF = f / M_FUEL
    air = (1.0 - f) / M_AIR
    return {"C": FUEL_C * nF, "H": FUEL_H * nF, "O": 2.0 * X_O2_AIR * air,
            "N": 2.0 * X_N2_AIR * air}


def _base(f):
    nF = f / M_FUEL
    air = (1.0 - f) / M_AIR
    o2_air = X_O2_AIR * air
    n2 = X_N2_AIR * air
    C = FUEL_C * nF
    h2o = 0.5 * FUEL_H * nF
    E = 2.0 * o2_air - 2.0 * O2_PER_FUEL * nF
    # carbon kept positive for the logarithms and widths (f <= 0); exact to 1e-9 mol/kg
    Ce = 0.5 * (C + ca.sqrt(C * C + CARBON_FLOOR * CARBON_FLOOR))
    return C, Ce, E, h2o, n2


def _complete(C, E):
    """(z_c, E + z_c): CO and twice the O2 of smoothed complete combustion.

    z_c = (S - E)/2, E + z_c = (S + E)/2, S = sqrt(E^2 + 4 rho^2), rho proportional
    to the carbon C, so pure air (C = 0) gets exactly no CO.  Each form loses
    precision only where it is below 1e-16 of |E| (lean CO, rich O2), and both
    stay >= 0 because sqrt(E^2 + 4 rho^2) >= |E| in floating point too.
    """
    rho = 0.5 * PHI_CORNER_WIDTH * (2.0 * O2_PER_FUEL / FUEL_C) * C
    S = ca.sqrt(E * E + 4.0 * rho * rho)
    return 0.5 * (S - E), 0.5 * (S + E)


# --- equilibrium -----------------------------------------------------------------
def ln_kp_co2(T):
    """ln Kp of CO2 = CO + 1/2 O2, p° = 1 atm: -(g_CO + g_O2/2 - g_CO2) / (R_u T)."""
    return -(thermo.g_over_RT("CO", T) + 0.5 * thermo.g_over_RT("O2", T)
             - thermo.g_over_RT("CO2", T))


def _eq_solve(Ce, E, inert, T, p, steps):
    """Solve the Kp relation for given carbon Ce, excess-O measure E, inert moles.

    Unknown: theta with q = z (E + z) = q_max sigma(theta), q_max = Ce W, where
    W ~ Ce + E is the CO2 capacity (softplus-floored).  Then
    z, E + z follow from :func:`_split` (both > 0 for any theta) and
    CO2 = (q_max - q) / (W + z) > 0 (an identity when W = Ce + E), so the logs in
    F(theta) = ln z + ln(E+z)/2 - ln CO2 - ln(n_tot)/2 + ln(p/p°)/2 - ln 2/2 - ln Kp
    are finite for all theta.  F is strictly increasing and nearly linear in
    theta; Newton from an asymptotic start, with steps limited smoothly to
    NEWTON_MAX_STEP, converges to round-off in the steps used (checked in
    tests/unit/gas/test_composition.py).  Returns (z, E + z, CO2, residual F).
    """
    wW = CO2_LIMIT_WIDTH * Ce
    W = wW * softplus_wide((Ce + E) / wW) + CAPACITY_FLOOR * Ce
    ln_qmax = ca.log(Ce) + ca.log(W)
    T_k = T_KP_FLOOR + T_KP_FLOOR_WIDTH * softplus_wide((T - T_KP_FLOOR) / T_KP_FLOOR_WIDTH)
    kappa = 0.5 * ca.log(p / P_REF) - 0.5 * np.log(2.0) - ln_kp_co2(T_k)

    def state(theta):
        ln_q = ln_qmax - softplus(-theta)
        a, b = _split(ca.exp(0.5 * ln_q), E)
        ln_c = ln_qmax - softplus(theta) - ca.log(W + a)
        c = ca.exp(ln_c)
        n = inert + c + a + 0.5 * b
        F = ca.log(a) + 0.5 * ca.log(b) - ln_c - 0.5 * ca.log(n) + kappa
        return a, b, c, n, F

    # initial guess: CO2 and n_tot frozen at complete combustion, z^2 (E + z) = G
    zc, bc = _complete(Ce, E)
    c0 = Ce * W / (Ce + W)
    n0 = inert + Ce + 0.5 * bc
    ln_G = 2.0 * ca.log(c0) + ca.log(n0) - 2.0 * kappa
    g3 = ca.exp(ln_G / 3.0)
    e = E / g3
    # q/G^(2/3): sqrt(e) lean, 1/|e| rich, 1 at e = 0
    ln_phi0 = ca.asinh(0.5 * e) * (1.0 - 0.5 * _sigmoid(e))
    theta0 = 2.0 * ln_G / 3.0 + ln_phi0 - ln_qmax
    # keep |theta| < THETA_CLAMP + steps * NEWTON_MAX_STEP < 700 (exp stays finite for
    # any input); changes theta0 by < 0.03 % while |theta0| < 0.45 THETA_CLAMP
    theta = theta0 / (1.0 + (theta0 / THETA_CLAMP) ** 8) ** 0.125

    for _ in range(steps):
        a, b, c, n, F = state(theta)
        sm = _sigmoid(-theta)           # d ln q / d theta
        dla = sm * b / (a + b)          # d ln z / d theta
        dlb = sm * a / (a + b)          # d ln(E+z) / d theta
        da = a * dla
        dlc = -_sigmoid(theta) - da / (W + a)
        dn = c * dlc + da + 0.5 * b * dlb
        dF = dla + 0.5 * dlb - dlc - 0.5 * dn / n
        step = -F / dF
        theta = theta + NEWTON_MAX_STEP * ca.tanh(step / NEWTON_MAX_STEP)
    a, b, c, n, F = state(theta)
    return a, b, c, F


def equilibrium_co(f, T, p, steps=None):
    """CO2 = CO + 1/2 O2 equilibrium of the gas f at (T, p), without the switch.

    Returns (n_CO, n_O2, n_CO2, residual) in mol per kg of gas; n_CO2 = C - n_CO so
    the element balance is exact; residual is the Kp relation in log form.
    """
    C, Ce, E, h2o, n2 = _base(f)
    steps = NEWTON_STEPS if steps is None else steps
    a, b, _c, F = _eq_solve(Ce, E, n2 + h2o, T, p, steps)
    return a, 0.5 * b, C - a, F


def equilibrium_weight(f, T):
    """Switch weight of the equilibrium: logistic in T at 1400 K and in Phi at 1."""
    return (logistic_step(T - T_EQ, T_EQ_WIDTH)
            * logistic_step(phi(f) - 1.0, PHI_EQ_WIDTH))


def _moles(f, T, p):
    C, Ce, E, h2o, n2 = _base(f)
    zc, bc = _complete(C, E)
    if p is None:
        z, b = zc, bc
    else:
        if T is None:
            raise ValueError("the equilibrium needs T as well as p")
        za, ba, _c, _F = _eq_solve(Ce, E, n2 + h2o, T, p, NEWTON_STEPS)
        w = equilibrium_weight(f, T)
        z = (1.0 - w) * zc + w * za
        b = (1.0 - w) * bc + w * ba
    n = [None] * N_SPECIES
    n[I_O2] = 0.5 * b
    n[I_N2] = n2
    n[I_CO2] = C - z
    n[I_H2O] = h2o
    n[I_CO] = z
    return n


def species_moles(f, T=None, p=None):
    """Amounts of O2, N2, CO2, H2O, CO per kg of gas, mol/kg.

    With ``p`` None: frozen complete combustion (no equilibrium, T unused).
    With T and p: the CO2 = CO + 1/2 O2 equilibrium switched in where Phi > 1 and
    T > 1400 K.  Floats give a NumPy array, CasADi input a column vector.
    """
    return _pack(_moles(f, T, p), _numeric(f, T, p))


def mass_fractions(f, T=None, p=None):
    """Species mass fractions Y (O2, N2, CO2, H2O, CO); sum Y = 1, atoms balanced.

    Same regimes as :func:`species_moles`.
    """
    n = _moles(f, T, p)
    return _pack([n[i] * _MW[i] for i in range(N_SPECIES)], _numeric(f, T, p))


def mole_fractions(f, T=None, p=None):
    """Species mole fractions x (O2, N2, CO2, H2O, CO)."""
    n = _moles(f, T, p)
    tot = sum(n)
    return _pack([ni / tot for ni in n], _numeric(f, T, p))


def co_chemical_energy(f, T=None, p=None):
    """Chemical energy held by the CO of the gas, J/kg of gas.

    n_CO [u_CO + u_O2/2 - u_CO2](298.15 K) with u = h - R_u T: the energy that
    burning the CO to CO2 would still release, i.e. what LHV times the burn rate
    overstates when the products contain CO.  283 kJ per mol of CO.
    """
    n = _moles(f, T, p)
    du = R_U * (thermo.h_over_R("CO", T_REF) + 0.5 * thermo.h_over_R("O2", T_REF)
                - thermo.h_over_R("CO2", T_REF) - 0.5 * T_REF)
    return n[I_CO] * du
