"""Working media: what a gas volume or flow element needs to know about its gas.

A medium gives, as smooth CasADi-compatible functions of temperature T [K] and
composition X (a list or SX column of length ``n_composition``):
``R(X)`` [J/(kg K)], ``cp``/``cv`` [J/(kg K)], sensible ``h`` [J/kg], zero at
T_REF = 298.15 K, the internal energy ``u = h - R T`` that goes with it (h - u
must be p v for the first law of an open volume to hold), and ``gamma``.  ``temperature(u, X)`` returns
T explicitly when the medium allows it, else None (the volume then carries T
as an algebraic variable with the residual u(T, X) = u).
"""
from __future__ import annotations

from engine_model.gas import composition as _comp
from engine_model.gas import thermo as _thermo

T_REF = 298.15  # K, reference of sensible enthalpy and energy


class PerfectGas:
    """Calorically perfect gas: constant R and cp (composition is carried, ignored).

    Default values are air at moderate temperature (R = 287.05 J/(kg K),
    cp = 1004.7 J/(kg K)); for plumbing tests and simple volumes.
    """

    n_composition = 1

    def __init__(self, R=287.05, cp=1004.7, name="air (perfect gas)"):
        self._R = float(R)
        self._cp = float(cp)
        self.name = name

    def __repr__(self):
        return f"PerfectGas({self.name}, R={self._R}, cp={self._cp})"

    def R(self, X):
        return self._R

    def cp(self, T, X):
        return self._cp

    def cv(self, T, X):
        return self._cp - self._R

    def gamma(self, T, X):
        return self._cp / (self._cp - self._R)

    def h(self, T, X):
        return self._cp * (T - T_REF)

    def u(self, T, X):
        return self._cp * (T - T_REF) - self._R * T

    def temperature(self, u, X):
        return (u + self._cp * T_REF) / (self._cp - self._R)


class DieselGas:
    """The engine's working medium: air plus the products of burnt C12H26.

    Composition X = [f], f the burnt-fuel mass fraction (kg fuel burnt / kg gas,
    :mod:`.composition`).  Species O2, N2, CO2, H2O, CO with the smoothed NASA
    polynomials of :mod:`.thermo`; sensible h and u relative to 298.15 K, so the
    energy equation adds LHV times the burn rate (CO held in the gas:
    :meth:`u_chemical`).

    Every method takes an optional pressure ``p`` [Pa].  Without it the
    composition is frozen complete combustion (lean: CO2, H2O, excess O2; rich:
    the O deficit as CO), a function of f alone.  With it the CO2 = CO + 1/2 O2
    equilibrium is switched in where Phi > 1 and T > 1400 K, so the properties
    then depend on T and p through the composition too; cp and cv stay the
    FROZEN values sum(Y_i cp_i) (d h/dT would add the reaction term).
    """

    n_composition = 1

    def __init__(self, name="diesel gas (air + burnt C12H26)"):
        self.name = name

    def __repr__(self):
        return f"DieselGas({self.name})"

    @staticmethod
    def _Y(T, X, p):
        return _comp.mass_fractions(X[0], T, p)

    def species_mass_fractions(self, T, X, p=None):
        """Y of O2, N2, CO2, H2O, CO (NumPy array for floats, CasADi column else)."""
        return self._Y(T, X, p)

    def R(self, X, T=None, p=None):
        return _thermo.mix_R(self._Y(T, X, p))

    def cp(self, T, X, p=None):
        return _thermo.mix_cp(T, self._Y(T, X, p))

    def cv(self, T, X, p=None):
        return _thermo.mix_cv(T, self._Y(T, X, p))

    def gamma(self, T, X, p=None):
        return _thermo.mix_gamma(T, self._Y(T, X, p))

    def h(self, T, X, p=None):
        """Sensible enthalpy, J/kg, zero at 298.15 K."""
        return _thermo.mix_hs(T, self._Y(T, X, p))

    def u(self, T, X, p=None):
        """Internal energy h - R T, J/kg (so that h - u = p v)."""
        return _thermo.mix_us(T, self._Y(T, X, p))

    def u_chemical(self, T, X, p=None):
        """Chemical energy of the CO in the gas, J/kg (see composition.co_chemical_energy)."""
        return _comp.co_chemical_energy(X[0], T, p)

    def temperature(self, u, X):
        """No explicit inverse: the volume carries T with the residual u(T, X) = u."""
        return None
