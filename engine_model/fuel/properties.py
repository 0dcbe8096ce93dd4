"""Compressibility of the fuel: a bulk modulus linear in pressure, and what follows from it.

The isentropic bulk modulus K = rho dp/drho of liquid hydrocarbons rises about linearly
with pressure (Tait-type behaviour):

    K(p) = K0 + K1 p

Integrating drho / rho = dp / K(p) from (p = 0, rho0) gives the density and its inverse
in closed form, so the model can carry mass as its state and still have the pressure
explicitly (no Newton iteration inside the residual):

    rho(p) = rho0 (1 + K1 p / K0)^(1 / K1)
    p(rho) = (K0 / K1) ((rho / rho0)^K1 - 1)

and the speed of pressure waves is a = sqrt(K / rho).  Parameters (engine file,
``fuel_pump.detailed.fuel.*``): K0 from the speed of sound of n-dodecane (grade L),
K1 grade D (see the file), rho0 the fuel density ``injection.fuel_density`` (L).
Pressures are absolute.  Below the vapour pressure the liquid cannot sustain tension:
:func:`cavitating_pressure` holds the pressure there, and a volume that loses more fuel
simply holds less mass (the deficit is its vapour cavity), so mass stays conserved.

All functions take floats, NumPy arrays or CasADi expressions.
"""
from __future__ import annotations

import numpy as np


def bulk_modulus(p, K0, K1):
    """K(p) = K0 + K1 p [Pa]."""
    return K0 + K1 * p


def density(p, rho0, K0, K1):
    """rho(p) = rho0 (1 + K1 p / K0)^(1/K1) [kg/m^3]; rho0 exp(p / K0) when K1 = 0."""
    if isinstance(K1, (int, float)) and K1 == 0.0:
        return rho0 * np.exp(p / K0)
    return rho0 * (1.0 + K1 * p / K0) ** (1.0 / K1)


def pressure(rho, rho0, K0, K1):
    """The inverse of :func:`density`: p(rho) = (K0 / K1) ((rho / rho0)^K1 - 1) [Pa]."""
    if isinstance(K1, (int, float)) and K1 == 0.0:
        return K0 * np.log(rho / rho0)
    return K0 / K1 * ((rho / rho0) ** K1 - 1.0)


def wave_speed(p, rho0, K0, K1):
    """a(p) = sqrt(K(p) / rho(p)) [m/s], the speed of small pressure waves."""
    return (bulk_modulus(p, K0, K1) / density(p, rho0, K0, K1)) ** 0.5


def cavitating_pressure(p_liquid, p_vapour, width):
    """The pressure of a volume whose liquid pressure would be ``p_liquid`` [Pa].

    smooth_max(p_liquid, p_vapour, width): above the vapour pressure the liquid's own
    pressure (error width^2 / (4 (p - p_vapour)): 5 mbar 50 bar above it for
    width = 1 bar); below, the vapour pressure, the vapour cavity absorbing the missing
    fuel (a lumped column-separation model of cavitation).
    """
    from engine_model.core.smooth import smooth_max

    return smooth_max(p_liquid, p_vapour, width)
