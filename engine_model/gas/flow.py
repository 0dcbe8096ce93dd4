"""Compressible flow through a restriction (orifice, valve, nozzle), smooth everywhere.

Isentropic nozzle flow with a discharge coefficient already folded into the
effective area A_eff (Heywood, Internal Combustion Engine Fundamentals, App. C):

    mdot = A_eff p_up / sqrt(R T_up) * sqrt(2 gamma/(gamma - 1) (pr^(2/gamma) - pr^((gamma+1)/gamma)))

with pr = p_down / p_up, held at the critical ratio (2/(gamma+1))^(gamma/(gamma-1))
when choked.  The flow direction follows the pressure difference.  To make it
smooth and odd in dp = p_a - p_b:

* upstream/downstream pressures are smooth max/min of p_a, p_b (width eps_p);
* the choking limit is a smooth max of pr and pr_crit, corrected linearly so
  that pr = 1 still maps to exactly 1 (no spurious flow at equal pressures);
* sign(dp) sqrt(.) is replaced by reg_root, linear below a flow-function
  value ``delta`` (finite slope at dp = 0, which the square root lacks);
* upstream temperature, R and gamma are blended with the complementary
  smooth step, so swapping a and b reverses the flow exactly.
"""
from __future__ import annotations

import casadi as ca

from engine_model.core.smooth import (
    reg_root,
    smooth_max,
    smooth_min,
    smooth_sign,
    smooth_step,
)


def compressible_mass_flow(A_eff, p_a, p_b, T_a, T_b, R_a, R_b, gamma_a, gamma_b,
                           eps_p=10.0, delta=1e-4, eps_choke=1e-3):
    """Mass flow from side a to side b [kg/s]; negative when the gas flows b -> a.

    ``eps_p`` [Pa] is the width of the direction switch, ``delta`` [-] the
    flow-function value below which the root is linearised, ``eps_choke`` [-]
    the width of the choking corner.  Returns (mdot, w_a) where w_a in (0, 1) is
    the weight of side a as the upstream side.
    """
    dp = p_a - p_b
    w_a = smooth_step(dp, eps_p)
    T_up = w_a * T_a + (1 - w_a) * T_b
    R_up = w_a * R_a + (1 - w_a) * R_b
    g = w_a * gamma_a + (1 - w_a) * gamma_b
    p_hi = smooth_max(p_a, p_b, eps_p)
    p_lo = smooth_min(p_a, p_b, eps_p)
    pr = p_lo / p_hi
    pr_crit = (2.0 / (g + 1.0)) ** (g / (g - 1.0))
    lift_at_one = smooth_max(1.0, pr_crit, eps_choke) - 1.0
    pr_e = smooth_max(pr, pr_crit, eps_choke) - lift_at_one * (pr - pr_crit) / (1.0 - pr_crit)
    psi2 = 2.0 * g / (g - 1.0) * (pr_e ** (2.0 / g) - pr_e ** ((g + 1.0) / g))
    mdot = A_eff * p_hi / ca.sqrt(R_up * T_up) * reg_root(smooth_sign(dp, eps_p) * psi2, delta)
    return mdot, w_a


def upwind(mdot, q_in, q_out, eps_m):
    """Stream value carried by a flow ``mdot`` into a component (Modelica's actualStream).

    q_in is the value arriving from the peer (used when mdot > 0, inflow),
    q_out the component's own (outflow).  The weights are complementary, so
    the two ends of a connection carry exactly opposite amounts.
    """
    w = smooth_step(mdot, eps_m)
    return w * q_in + (1 - w) * q_out


def restriction_flow(medium, A_eff, a, b, **widths):
    """Compressible flow from port a to port b of a restriction, from the ports' inflow states.

    ``a`` and ``b`` are the namespaces of two gas ports; the upstream state is
    what arrives at each port (``T_in``, ``X_in``).  Returns mdot [kg/s].
    """
    mdot, _ = compressible_mass_flow(A_eff, a.p, b.p, a.T_in, b.T_in, medium.R(a.X_in),
                                     medium.R(b.X_in), medium.gamma(a.T_in, a.X_in),
                                     medium.gamma(b.T_in, b.X_in), **widths)
    return mdot


def define_passthrough(eq, a, b, mdot):
    """Equations of a flow element that stores nothing: mdot from a to b, streams passed on.

    The gas leaving through either port has the state it arrived with at the
    other (adiabatic, no work): the port equations of an orifice, a valve or a
    wastegate.
    """
    eq.define(a.mdot, mdot)
    eq.define(b.mdot, -mdot)
    for q in ("h", "T", "X"):
        eq.define(getattr(a, q), getattr(b, q + "_in"))
        eq.define(getattr(b, q), getattr(a, q + "_in"))
