"""Composition of the working medium: balances, regimes, equilibrium, smoothness."""
import math

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import brentq

from engine_model.gas import composition as comp
from engine_model.gas import thermo
from engine_model.gas.medium import DieselGas
from engine_model.gas.species_data import (
    ATOMIC_WEIGHT,
    ELEMENTS,
    F_STOICH,
    MOLAR_MASS,
    NASA7,
    R_U,
    SPECIES,
)

M = np.array(MOLAR_MASS)
ATOMS = np.array([[ELEMENTS[s].get(el, 0) for s in SPECIES] for el in "CHON"])
F_MAX = 2.0 * F_STOICH
F_GRID = np.unique(np.concatenate([np.linspace(0.0, F_MAX, 41),
                                   [comp.f_from_phi(x) for x in (0.999, 1.0, 1.001, 1.47,
                                                                 1.48, 1.49)]]))
T_GRID = np.array([250.0, 400.0, 999.0, 1000.0, 1001.0, 1350.0, 1400.0, 1450.0,
                   1800.0, 2500.0, 3000.0, 3500.0])
P_GRID = np.array([1e4, 1e5, 3e6, 3e7])


# --- independent references (written here, not taken from the package) ----------
def atoms_of_gas(f):
    """C, H, O, N per kg of (1 - f) kg air + f kg C12H26 (air 0.2095 O2 / 0.7905 N2)."""
    m_o2 = 2 * ATOMIC_WEIGHT["O"]
    m_n2 = 2 * ATOMIC_WEIGHT["N"]
    m_air = 0.2095 * m_o2 + 0.7905 * m_n2
    m_fuel = 12 * ATOMIC_WEIGHT["C"] + 26 * ATOMIC_WEIGHT["H"]
    n_air = (1 - f) / m_air
    n_fuel = f / m_fuel
    return np.array([12 * n_fuel, 26 * n_fuel, 2 * 0.2095 * n_air, 2 * 0.7905 * n_air])


def atoms_of_Y(Y):
    return ATOMS @ (np.asarray(Y) / M)


def ln_kp_reference(T):
    """ln Kp of CO2 = CO + 1/2 O2 from the piecewise NASA fits (no blend), p0 = 1 atm."""
    def g_rt(name):
        a = NASA7[name][0 if T < 1000.0 else 1]
        h = (a[0] + a[1] * T / 2 + a[2] * T**2 / 3 + a[3] * T**3 / 4 + a[4] * T**4 / 5
             + a[5] / T)
        s = (a[0] * math.log(T) + a[1] * T + a[2] * T**2 / 2 + a[3] * T**3 / 3
             + a[4] * T**4 / 4 + a[6])
        return h - s
    return -(g_rt("CO") + 0.5 * g_rt("O2") - g_rt("CO2"))


def brentq_co(f, T, p):
    """Equilibrium CO (mol/kg) of CO2 = CO + 1/2 O2 by bracketing, from the atoms."""
    C, H, O, N = atoms_of_gas(f)
    h2o, n2 = H / 2, N / 2
    o_left = O - h2o            # O atoms for CO, CO2, O2
    ln_k = ln_kp_reference(T)

    def resid(z):
        co2 = C - z
        o2 = (o_left - z - 2 * co2) / 2
        n = n2 + h2o + C + o2
        return (math.log(z) + 0.5 * math.log(o2 / n) - math.log(co2)
                + 0.5 * math.log(p / 101325.0) - ln_k)

    lo = max(0.0, 2 * C - o_left)   # where O2 reaches zero
    span = C - lo
    return brentq(resid, lo + 1e-15 * span, C - 1e-15 * span, xtol=1e-16, rtol=1e-15,
                  maxiter=500)


# --- balances ---------------------------------------------------------------------
@pytest.mark.parametrize("p", [None, *P_GRID])
def test_sum_and_element_balance_exact(p):
    worst_sum = worst_atoms = 0.0
    for f in F_GRID:
        ref = atoms_of_gas(f)
        for T in T_GRID:
            Y = comp.mass_fractions(f, T, p)
            worst_sum = max(worst_sum, abs(Y.sum() - 1.0))
            worst_atoms = max(worst_atoms, np.max(np.abs(atoms_of_Y(Y) - ref)) / ref.max())
    assert worst_sum < 1e-14
    assert worst_atoms < 1e-13


def test_mass_fractions_nonnegative_in_realizable_range():
    for Phi in np.linspace(0.0, 1.46, 74):
        f = comp.f_from_phi(Phi)
        for T in T_GRID:
            for p in (None, *P_GRID):
                assert np.all(comp.mass_fractions(f, T, p) >= -1e-16), (Phi, T, p)


def test_beyond_oxygen_limit_is_finite_extrapolation():
    assert comp.PHI_REALIZABLE == pytest.approx(37.0 / 25.0)
    Y = comp.mass_fractions(F_MAX, 1800.0, 5e6)
    assert np.all(np.isfinite(Y))
    assert Y[SPECIES.index("CO2")] < 0.0   # documented: 5 species cannot hold Phi > 1.48


def test_phi_and_stoichiometry():
    from engine_model.gas.species_data import AFR_STOICH
    # 18.5 mol O2 per mol C12H26 with 0.2095 O2 / 0.7905 N2 air
    assert AFR_STOICH == pytest.approx(18.5 / 0.2095 * 28.8485 / 170.34, rel=1e-4)
    assert comp.phi(F_STOICH) == pytest.approx(1.0, rel=1e-14)
    assert comp.phi(comp.f_from_phi(1.7)) == pytest.approx(1.7, rel=1e-14)


# --- regimes ----------------------------------------------------------------------
@pytest.mark.parametrize("Phi", [0.2, 0.6, 0.9])
@pytest.mark.parametrize("T", [600.0, 1800.0, 3000.0])
def test_lean_is_complete_combustion(Phi, T):
    f = comp.f_from_phi(Phi)
    C, H, O, N = atoms_of_gas(f)
    n = comp.species_moles(f, T, 5e6)
    assert n[SPECIES.index("CO")] < 2e-4 * C
    assert n[SPECIES.index("CO2")] == pytest.approx(C, rel=2e-4)
    assert n[SPECIES.index("H2O")] == pytest.approx(H / 2, rel=1e-14)
    assert n[SPECIES.index("O2")] == pytest.approx(O / 2 - C - H / 4, rel=1e-3)


@pytest.mark.parametrize("Phi", [1.1, 1.3, 1.45])
def test_rich_cold_puts_oxygen_deficit_into_co(Phi):
    f = comp.f_from_phi(Phi)
    C, H, O, N = atoms_of_gas(f)
    n = comp.species_moles(f, 900.0, 5e6)        # below 1400 K: no equilibrium
    co_deficit = 2 * C + H / 2 - O                 # O atoms missing for all-CO2
    assert n[SPECIES.index("CO")] == pytest.approx(co_deficit, rel=1e-3)
    assert n[SPECIES.index("O2")] < 1e-4 * O / 2


def test_equilibrium_switch_thresholds():
    f = comp.f_from_phi(1.2)
    assert comp.equilibrium_weight(f, 1300.0) < 1e-3
    assert comp.equilibrium_weight(f, 1500.0) > 1 - 1e-3
    assert comp.equilibrium_weight(comp.f_from_phi(0.97), 2500.0) < 1e-2
    assert comp.equilibrium_weight(comp.f_from_phi(1.03), 2500.0) > 1 - 1e-2
    # far lean or far rich-cold: the equilibrium does not touch Y
    for f_, T in ((comp.f_from_phi(0.8), 2500.0), (f, 1000.0)):
        assert np.max(np.abs(comp.mass_fractions(f_, T, 5e6) - comp.mass_fractions(f_)))\
            < 1e-12


# --- equilibrium ------------------------------------------------------------------
RICH_HOT = [(Phi, T, p) for Phi in (1.05, 1.2, 1.4) for T in (1500.0, 2000.0, 2600.0, 3200.0)
            for p in (1e5, 3e6, 2e7)]


@pytest.mark.parametrize("Phi,T,p", RICH_HOT)
def test_equilibrium_against_brentq(Phi, T, p):
    f = comp.f_from_phi(Phi)
    z_ref = brentq_co(f, T, p)
    co, o2, co2, resid = comp.equilibrium_co(f, T, p)
    assert abs(resid) < 1e-12
    assert co == pytest.approx(z_ref, rel=1e-9)
    if Phi >= 1.1 and T >= 1600.0:
        # switch weight is 1 to 1e-8 here: the full composition is the equilibrium
        Y = comp.mass_fractions(f, T, p)
        assert Y[SPECIES.index("CO")] / MOLAR_MASS[SPECIES.index("CO")] == \
            pytest.approx(z_ref, rel=1e-7)


def test_ln_kp_matches_independent_evaluation():
    for T in np.linspace(300.0, 3500.0, 65):
        if abs(T - 1000.0) < 60.0:
            continue     # inside the blend the package is smooth on purpose
        assert float(comp.ln_kp_co2(T)) == pytest.approx(ln_kp_reference(T), abs=1e-9)


def _sx_function():
    f, T, p = ca.SX.sym("f"), ca.SX.sym("T"), ca.SX.sym("p")
    x = ca.vertcat(f, T, p)
    Y = comp.mass_fractions(f, T, p)
    resid = comp.equilibrium_co(f, T, p)[3]
    return ca.Function("Y", [x], [Y, ca.jacobian(Y, x), resid])


def test_newton_converged_and_finite_on_dense_grid():
    fun = _sx_function()
    f = np.concatenate([[-1e-4, 0.0], np.linspace(1e-6, F_MAX, 120),
                        [comp.f_from_phi(x) for x in np.linspace(0.98, 1.02, 21)]])
    T = np.linspace(250.0, 3500.0, 66)
    p = np.geomspace(1e4, 3e7, 7)
    grid = np.array(np.meshgrid(f, T, p, indexing="ij")).reshape(3, -1)
    Y, J, r = fun.map(grid.shape[1])(grid)
    Y, J, r = np.array(Y), np.array(J), np.array(r)
    assert np.all(np.isfinite(Y)) and np.all(np.isfinite(J)) and np.all(np.isfinite(r))
    assert np.max(np.abs(r)) < 1e-10


# --- smoothness -------------------------------------------------------------------
def _derivative(expr_fn, x0, h_jump, h_fd):
    """CasADi derivative of expr_fn at x0 -+ h_jump and x0, and a central FD at x0.

    h_jump is far below the switch width (a kink would show as a finite jump
    between the two one-sided values); h_fd is large enough for round-off and
    small enough for truncation ((h_fd / width)^2 < 1e-6).
    """
    x = ca.SX.sym("x")
    e = expr_fn(x)
    F = ca.Function("F", [x], [e, ca.jacobian(e, x)])
    vals = [np.array(F(v)[1]).ravel() for v in (x0 - h_jump, x0, x0 + h_jump)]
    fd = (np.array(F(x0 + h_fd)[0]) - np.array(F(x0 - h_fd)[0])).ravel() / (2 * h_fd)
    return vals, fd


@pytest.mark.parametrize("name", SPECIES)
def test_cp_smooth_across_1000K(name):
    (dm, d0, dp), fd = _derivative(lambda T: thermo.cp_mass(name, T), 1000.0, 1e-6, 1e-2)
    T = ca.SX.sym("T")
    dcp = ca.Function("dcp", [T], [ca.jacobian(thermo.cp_mass(name, T), T)])
    sweep = np.array([float(dcp(v)) for v in np.linspace(950.0, 1050.0, 2001)])
    assert np.all(np.isfinite(sweep)) and np.all(np.isfinite([dm, d0, dp]))
    scale = np.max(np.abs(sweep))
    assert abs(dp - dm) < 1e-4 * scale                    # no jump in dcp/dT at 1000 K
    assert np.max(np.abs(np.diff(sweep))) < 0.05 * scale  # nor anywhere in the blend
    assert d0 == pytest.approx(fd, rel=1e-5, abs=1e-9)


def _y_scale(J):
    return np.max(np.abs(J)) + 1e-30


@pytest.mark.parametrize("T,p", [(800.0, 5e6), (2200.0, 5e6), (2200.0, 1e5)])
def test_composition_smooth_across_phi_1(T, p):
    f1 = F_STOICH
    (dm, d0, dp), fd = _derivative(lambda f: comp.mass_fractions(f, T, p), f1, 1e-10, 1e-7)
    assert np.all(np.isfinite(np.concatenate([dm, d0, dp])))
    assert np.max(np.abs(dp - dm)) < 1e-3 * _y_scale(d0)
    np.testing.assert_allclose(d0, fd, rtol=1e-4, atol=1e-6 * _y_scale(d0))


@pytest.mark.parametrize("Phi", [1.05, 1.2, 1.4])
def test_composition_smooth_across_1400K(Phi):
    f = comp.f_from_phi(Phi)
    (dm, d0, dp), fd = _derivative(lambda T: comp.mass_fractions(f, T, 5e6), 1400.0, 1e-6,
                                   1e-2)
    assert np.all(np.isfinite(np.concatenate([dm, d0, dp])))
    assert np.max(np.abs(dp - dm)) < 1e-3 * _y_scale(d0)
    np.testing.assert_allclose(d0, fd, rtol=1e-4, atol=1e-6 * _y_scale(d0))


def test_composition_smooth_across_1000K():
    f = comp.f_from_phi(1.2)
    (dm, d0, dp), fd = _derivative(lambda T: comp.mass_fractions(f, T, 5e6), 1000.0, 1e-6,
                                   1e-2)
    assert np.all(np.isfinite(np.concatenate([dm, d0, dp])))
    assert np.max(np.abs(dp - dm)) < 1e-3 * _y_scale(d0) + 1e-18


# --- types and the medium ---------------------------------------------------------
def test_types_follow_inputs():
    assert isinstance(comp.mass_fractions(0.05, 2000.0, 1e6), np.ndarray)
    assert isinstance(thermo.cp_mass("CO2", 1500.0), float)
    for sym in (ca.SX, ca.MX):
        f, T, p = sym.sym("f"), sym.sym("T"), sym.sym("p")
        Y = comp.mass_fractions(f, T, p)
        assert isinstance(Y, sym) and Y.shape == (5, 1)
        assert isinstance(thermo.mix_cp(T, Y), sym)
    f, T, p = ca.MX.sym("f"), ca.MX.sym("T"), ca.MX.sym("p")
    fun = ca.Function("cp", [f, T, p], [thermo.mix_cp(T, comp.mass_fractions(f, T, p))])
    Y = comp.mass_fractions(0.07, 2100.0, 4e6)
    assert float(fun(0.07, 2100.0, 4e6)) == pytest.approx(thermo.mix_cp(2100.0, Y), rel=1e-13)


def test_diesel_gas_methods_consistent():
    gas = DieselGas()
    assert gas.n_composition == 1
    for X, T, p in (([0.0], 300.0, None), ([0.04], 1200.0, None), ([0.07], 2300.0, 6e6)):
        Y = comp.mass_fractions(X[0], T, p)
        R = gas.R(X, T, p)
        assert R == pytest.approx(R_U * np.sum(Y / M), rel=1e-14)
        assert gas.cv(T, X, p) == pytest.approx(gas.cp(T, X, p) - R, rel=1e-13)
        assert gas.gamma(T, X, p) == pytest.approx(gas.cp(T, X, p) / gas.cv(T, X, p),
                                                   rel=1e-13)
        assert gas.u(T, X, p) == pytest.approx(gas.h(T, X, p) - R * T, rel=1e-12)  # h - u = p v
        np.testing.assert_allclose(gas.species_mass_fractions(T, X, p), Y, rtol=0, atol=0)
    assert gas.h(298.15, [0.05]) == pytest.approx(0.0, abs=1e-9)
    assert gas.temperature(1e5, [0.0]) is None
    # two-species air at 300 K: cp 1010 J/(kg K), R 288.2 J/(kg K); real dry air has
    # 1005-1007 and 287.05: lumping Ar into N2 raises both by about 0.4 %
    assert gas.cp(300.0, [0.0]) == pytest.approx(1010.1, rel=1e-3)
    assert gas.R([0.0]) == pytest.approx(288.2, rel=1e-3)


def test_co_chemical_energy():
    f = comp.f_from_phi(1.3)
    n_co = comp.species_moles(f)[SPECIES.index("CO")]
    # Delta h_r(298 K) of CO + 1/2 O2 -> CO2 = -282.98 kJ/mol (JANAF), minus 1/2 R T in u
    du = 282.98e3 - 0.5 * R_U * 298.15
    assert comp.co_chemical_energy(f) == pytest.approx(n_co * du, rel=1e-3)
