"""Ideal-gas properties of the five species and of their mixtures.

Every function takes floats or CasADi SX/MX and returns the same kind.

Smooth range switch
-------------------
The NASA fits (:mod:`.species_data`) are two polynomials joined at 1000 K.  Cantera
switches abruptly; here the dimensionless enthalpy and entropy are blended with a
logistic weight of width ``T_BLEND_WIDTH``::

    w(T)  = 0.5 (1 + tanh((T - 1000 K) / T_BLEND_WIDTH))
    h/R   = (1 - w) H_low(T) + w H_high(T)          (H = h/R in K, with a6)
    s/R   = (1 - w) S_low(T) + w S_high(T)
    cp/R  = d(h/R)/dT = (1 - w) cp_low + w cp_high + w'(T) (H_high - H_low)

so cp is exactly dh/dT (the energy equation may use either) and everything is
C-infinity.  The GRI fits are continuous at 1000 K to 4e-7 in cp and to 1e-3 K
in h/R; what the blend changes is mainly that each polynomial is used a few
widths beyond its range.  Measured against Cantera's piecewise evaluation
(tests/physics/test_thermo_cantera.py): cp within 4e-5, h_s and u_s within 5e-7
relative, 300-3000 K, all five species.

Reference convention (sensible properties)
------------------------------------------
The model uses SENSIBLE enthalpy, zero at ``T_REF`` = 298.15 K, and the internal
energy that goes with it::

    h_s(T) = h(T) - h(298.15 K)            (formation enthalpy removed)
    u_s(T) = h_s(T) - R T                  (so h_s - u_s = p v, du_s/dT = cv)

h - u must equal p v exactly: an open volume's first law,
d(m u)/dt = sum mdot h - p dV/dt - Q, is only right when the enthalpy carried by
the flows and the energy stored agree on it.  (With u_s = h_s - R (T - T_ref),
zero at T_ref, every kilogram entering would bring R T_ref too little energy.)
So u_s(298.15 K) = -R 298.15 K; only differences of u_s carry meaning.

Chemical energy enters the cylinder energy balance only as LHV times the burn
rate; the absolute (formation-inclusive) enthalpy :func:`h_molar` and the entropy
are used only for the CO2 = CO + 1/2 O2 equilibrium constant.
"""
from __future__ import annotations

import casadi as ca

from engine_model.core.smooth import logistic_step
from engine_model.gas.species_data import (
    MOLAR_MASS,
    N_SPECIES,
    NASA7,
    R_U,
    SPECIES,
    T_MID,
    T_REF,
)

#: tanh width of the low/high polynomial blend, K (90 % of the switch within +-15 K).
T_BLEND_WIDTH = 10.0


def _index(species):
    return SPECIES.index(species) if isinstance(species, str) else int(species)


def _coeffs(species):
    return NASA7[SPECIES[_index(species)]]


def _cp_poly(a, T):
    return a[0] + T * (a[1] + T * (a[2] + T * (a[3] + T * a[4])))


def _h_poly(a, T):
    """h/R in K (NASA form times T), including a6."""
    return T * (a[0] + T * (a[1] / 2 + T * (a[2] / 3 + T * (a[3] / 4 + T * a[4] / 5)))) + a[5]


def _s_poly(a, T):
    return a[0] * ca.log(T) + T * (a[1] + T * (a[2] / 2 + T * (a[3] / 3 + T * a[4] / 4))) + a[6]


def _weight(T):
    return logistic_step(T - T_MID, T_BLEND_WIDTH)


def _dweight(T):
    # derivative of 0.5 (1 + tanh(x / W)): 0.5 / W * (1 - tanh^2)
    t = ca.tanh((T - T_MID) / T_BLEND_WIDTH)
    return 0.5 / T_BLEND_WIDTH * (1.0 - t * t)


# --- per species, dimensionless ------------------------------------------------
def cp_over_R(species, T):
    """cp/R of one species (name or index), exact derivative of :func:`h_over_R`."""
    lo, hi = _coeffs(species)
    w = _weight(T)
    return ((1.0 - w) * _cp_poly(lo, T) + w * _cp_poly(hi, T)
            + _dweight(T) * (_h_poly(hi, T) - _h_poly(lo, T)))


def h_over_R(species, T):
    """Absolute h/R in K (formation enthalpy included, GRI/NASA reference)."""
    lo, hi = _coeffs(species)
    w = _weight(T)
    return (1.0 - w) * _h_poly(lo, T) + w * _h_poly(hi, T)


def s_over_R(species, T):
    """Standard-state entropy s°/R at P_REF (1 atm)."""
    lo, hi = _coeffs(species)
    w = _weight(T)
    return (1.0 - w) * _s_poly(lo, T) + w * _s_poly(hi, T)


def g_over_RT(species, T):
    """Standard Gibbs energy g°/(R T) = h/(R T) - s°/R (for equilibrium constants)."""
    return h_over_R(species, T) / T - s_over_R(species, T)


# --- per species, molar (J/mol, J/(mol K)) -------------------------------------
def cp_molar(species, T):
    """Molar cp, J/(mol K)."""
    return R_U * cp_over_R(species, T)


def h_molar(species, T):
    """Absolute molar enthalpy (with formation enthalpy), J/mol."""
    return R_U * h_over_R(species, T)


def hs_molar(species, T):
    """Sensible molar enthalpy h(T) - h(298.15 K), J/mol."""
    return R_U * (h_over_R(species, T) - h_over_R(species, T_REF))


def us_molar(species, T):
    """Sensible molar internal energy h_s(T) - R_u T, J/mol (h_s - u_s = p v)."""
    return hs_molar(species, T) - R_U * T


def s_molar(species, T):
    """Standard-state molar entropy at 1 atm, J/(mol K)."""
    return R_U * s_over_R(species, T)


# --- per species, mass-specific (J/kg, J/(kg K)) -------------------------------
def cp_mass(species, T):
    return cp_molar(species, T) / MOLAR_MASS[_index(species)]


def hs_mass(species, T):
    return hs_molar(species, T) / MOLAR_MASS[_index(species)]


def us_mass(species, T):
    return us_molar(species, T) / MOLAR_MASS[_index(species)]


# --- mixtures from mass fractions Y (5-vector in SPECIES order) ----------------
def _check(Y):
    n = Y.numel() if hasattr(Y, "numel") else len(Y)
    if n != N_SPECIES:
        raise ValueError(f"mass-fraction vector must have {N_SPECIES} entries "
                         f"({', '.join(SPECIES)}), got {n}")


def mix_R(Y):
    """Specific gas constant R = R_u sum(Y_i / M_i), J/(kg K)."""
    _check(Y)
    return R_U * sum(Y[i] / MOLAR_MASS[i] for i in range(N_SPECIES))


def mix_cp(T, Y):
    """Frozen mixture cp = sum(Y_i cp_i), J/(kg K)."""
    _check(Y)
    return sum(Y[i] * cp_mass(i, T) for i in range(N_SPECIES))


def mix_cv(T, Y):
    """Frozen mixture cv = cp - R, J/(kg K)."""
    return mix_cp(T, Y) - mix_R(Y)


def mix_hs(T, Y):
    """Sensible mixture enthalpy sum(Y_i h_s,i), J/kg, zero at 298.15 K."""
    _check(Y)
    return sum(Y[i] * hs_mass(i, T) for i in range(N_SPECIES))


def mix_us(T, Y):
    """Sensible mixture internal energy h_s - R T, J/kg (h_s - u_s = p v)."""
    return mix_hs(T, Y) - mix_R(Y) * T


def mix_gamma(T, Y):
    """Ratio of specific heats cp / cv (frozen)."""
    cp = mix_cp(T, Y)
    return cp / (cp - mix_R(Y))
