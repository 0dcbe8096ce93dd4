"""Gas-to-wall heat transfer: Annand's correlation (paper Eq. 2) with radiation, per surface.

Paper Eq. 2 (Annand 1963; the dT/dt term of Annand & Ma 1970-71)::

    dQ_L/dt = A { (k_g / D) Re^b [ a (T_g - T_w) + (a' / omega) dT_g/dt ] + c (T_g^4 - T_w^4) }

with A = 2 A_pist + pi D x (A_pist = pi D^2 / 4: cylinder head and piston crown
each counted as one bore area, x the gas-wetted liner height from
:mod:`engine_model.crank.kinematics`), Re = rho u D / mu with the characteristic
speed u from the 0-D k-epsilon model (:func:`characteristic_speed`) and D the
bore.  k_g and mu are inputs (:mod:`engine_model.gas.transport` has them).  Constants
(engine-data.md section 5, [L] Heywood 1988 ch. 12): b = 0.7, a' = 0.2,
c = 3.27e-8 W/(m^2 K^4) for diesels; a of order 0.1-0.8, calibrated.

The bracket is a heat flux per unit area, so each surface (head, piston, liner)
gets its own flux from its own wall temperature (:func:`annand_heat_flux`) and
the total is the area-weighted sum (:func:`annand_heat_rate`).  Positive = heat
leaving the gas into the wall.

The dT_g/dt term and the algebraic loop
---------------------------------------
The a' term makes the heat loss depend on dT_g/dt, and dT_g/dt depends on the
heat loss through the energy equation.  The dependence is *linear*:
q = q0 + q1 dT_g/dt (:func:`annand_flux_coefficients`), so it must not become
an algebraic loop (an unknown dT/dt solved by Newton at every step):

* in the implicit DAE that IDAS integrates, F(t, x, xdot) = 0, dT_g/dt is the
  state derivative itself: pass it in and the residual is linear in xdot -- no
  extra algebraic variable;
* in an explicit form (dT/dt = f), fold q1 into the heat capacity:
  (m c_v + sum_s A_s q1_s) dT/dt = (rest of the energy balance) - sum_s A_s q0_s,
  which is exact because q is linear in dT/dt;  q1 >= 0 when a' >= 0, so the
  effective heat capacity only grows and stays positive;
* or use a' = 0 (:func:`annand_heat_flux_steady`), Annand's original form.

If the lead's state is internal energy rather than T, dT/dt = (dU/dt - ...)/(m c_v)
is again linear, and the same folding applies.
"""
from __future__ import annotations

import math

import casadi as ca

from engine_model.core.smooth import smooth_max
from engine_model.cylinder.params import packaged as _default

# --- geometry and characteristic speed ---


def surface_areas(bore, liner_height):
    """(A_head, A_piston, A_liner) in m^2 for Eq. 2: pi D^2/4, pi D^2/4 and pi D x.

    ``liner_height`` is the gas-wetted liner height.  Eq. 3's displacement is 0
    at TDC, which would leave no liner area there; pass displacement + clearance
    height, as :func:`engine_model.crank.kinematics.liner_area` does.
    """
    a_pist = 0.25 * math.pi * bore * bore
    return a_pist, a_pist, math.pi * bore * liner_height


def characteristic_speed(k, K=0.0, mean_piston_speed=0.0, c_mean_flow=0.0, c_piston=0.0):
    """Characteristic speed for Re (m/s): sqrt(2/3 k + c_K 2 K + (c_p S_p)^2).

    The rms turbulence velocity u' = sqrt(2/3 k) of the k-epsilon model is the
    default (c_K = c_p = 0).  c_mean_flow adds the mean-flow speed sqrt(2 K) in
    the way Morel & Keribar (1985) combine mean and turbulent velocity near the
    wall; c_piston adds a fraction of the mean piston speed, Annand's original
    velocity scale, which keeps Re away from zero if the turbulence model is
    switched off.
    """
    return ca.sqrt((2.0 / 3.0) * k + 2.0 * c_mean_flow * K
                   + (c_piston * mean_piston_speed) ** 2)


def reynolds_number(rho, u_char, bore, mu):
    """Re = rho u D / mu with D the bore (paper: characteristic length = piston diameter)."""
    return rho * u_char * bore / mu


# --- Annand, Eq. 2 ---


def annand_flux_coefficients(t_gas, t_wall, rho, u_char, omega, bore, k_gas, mu,
                             a=_default("heat_transfer.a"),
                             a_prime=_default("heat_transfer.a_prime"),
                             b=_default("heat_transfer.b"), c=_default("heat_transfer.c"),
                             omega_floor=_default("heat_transfer.omega_floor")):
    """(q0, q1) with q = q0 + q1 dT_g/dt the Eq. 2 heat flux (W/m^2, q1 in J/(m^2 K)).

    q0 = (k_g/D) Re^b a (T_g - T_w) + c (T_g^4 - T_w^4),  q1 = (k_g/D) Re^b a'/omega.
    ``omega`` (rad/s) is smoothly floored at ``omega_floor`` because a'/omega is
    singular at standstill.
    """
    re = reynolds_number(rho, u_char, bore, mu)
    conv = k_gas / bore * re ** b
    q0 = conv * a * (t_gas - t_wall) + c * (t_gas ** 4 - t_wall ** 4)
    q1 = conv * a_prime / smooth_max(omega, omega_floor, 0.1 * omega_floor)
    return q0, q1


def annand_heat_flux(t_gas, t_wall, dtgas_dt, rho, u_char, omega, bore, k_gas, mu,
                     a=_default("heat_transfer.a"), a_prime=_default("heat_transfer.a_prime"),
                     b=_default("heat_transfer.b"), c=_default("heat_transfer.c"),
                     omega_floor=_default("heat_transfer.omega_floor")):
    """Eq. 2 heat flux from gas to one surface (W/m^2), given that surface's temperature.

    ``t_gas``, ``t_wall`` (K), ``dtgas_dt`` (K/s), ``rho`` (kg/m^3), ``u_char``
    (m/s), ``omega`` (rad/s), ``bore`` (m), ``k_gas`` (W/(m K)), ``mu`` (Pa s).
    See the module docstring for how to feed dT_g/dt without an algebraic loop.
    """
    q0, q1 = annand_flux_coefficients(t_gas, t_wall, rho, u_char, omega, bore, k_gas, mu,
                                      a, a_prime, b, c, omega_floor)
    return q0 + q1 * dtgas_dt


def annand_heat_flux_steady(t_gas, t_wall, rho, u_char, bore, k_gas, mu,
                            a=_default("heat_transfer.a"), b=_default("heat_transfer.b"),
                            c=_default("heat_transfer.c")):
    """Eq. 2 with a' = 0 (Annand 1963): no dT_g/dt, no loop to manage (W/m^2)."""
    re = reynolds_number(rho, u_char, bore, mu)
    return k_gas / bore * re ** b * a * (t_gas - t_wall) + c * (t_gas ** 4 - t_wall ** 4)


def annand_heat_rate(t_gas, wall_temperatures, areas, dtgas_dt, rho, u_char, omega, bore,
                     k_gas, mu, a=_default("heat_transfer.a"),
                     a_prime=_default("heat_transfer.a_prime"), b=_default("heat_transfer.b"),
                     c=_default("heat_transfer.c"),
                     omega_floor=_default("heat_transfer.omega_floor")):
    """Total gas-to-wall heat rate dQ_L/dt (W) and the per-surface rates (W).

    ``wall_temperatures`` and ``areas`` are matching sequences, e.g.
    (T_head, T_piston, T_liner) and :func:`surface_areas`.  Returns
    ``(total, [Q_head, Q_piston, Q_liner])``.  With one common wall temperature
    this is exactly paper Eq. 2.
    """
    rates = [area * annand_heat_flux(t_gas, t_w, dtgas_dt, rho, u_char, omega, bore,
                                     k_gas, mu, a, a_prime, b, c, omega_floor)
             for t_w, area in zip(wall_temperatures, areas, strict=True)]
    total = rates[0]
    for r in rates[1:]:
        total = total + r
    return total, rates
