"""0-D K-k-epsilon turbulence model of the cylinder charge (the paper's characteristic speed for Eq. 2).

Form: the mean-flow / turbulence energy cascade of Poulos & Heywood (1983, SAE
830334) with a transported dissipation rate and the rapid-distortion
compression terms of Morel & Mansour (1982, SAE 820040), as used for 0-D engine
heat transfer by Morel & Keribar (1985, SAE 850204).  All quantities are per unit
mass of charge (mixed, spatially uniform):

* K (m^2/s^2): kinetic energy of the organised mean flow, fed by the intake jets;
* k (m^2/s^2): turbulence kinetic energy;
* eps (m^2/s^3): its dissipation rate.

Equations (m the cylinder mass, mdot_in >= 0 the inflow, v_jet the jet speed)::

    dK/dt   = (mdot_in/m) (f_j v_jet^2 / 2 - K) - P
    dk/dt   = P - eps + (2/3) k (rho_dot/rho) - (mdot_in/m) k
    deps/dt = C1 (eps/k) P - C2 eps^2/k + (4/3) eps (rho_dot/rho) - (mdot_in/m) eps + G
    P       = C_beta K sqrt(k) / L
    G       = C_L (sqrt(k)/L) eps softplus_w(ln(eps_L / eps)),   eps_L = k^(3/2) / L

* Inflow: the jets bring kinetic energy f_j v_jet^2/2 per unit mass into K
  (Poulos & Heywood take f_j = 1) and no turbulence, so they dilute k and eps
  (mass-weighted mixing of the per-mass quantities, the same rule for both).
* Outflow: gas leaves with the in-cylinder per-mass values, so it changes the
  totals m K, m k but **not** the per-mass quantities: the outflow rate does not
  appear, on purpose.  (In total-energy form, d(mK)/dt has -K mdot_out.)
* P: eddy-cascade transfer from mean flow to turbulence, with time scale
  L / sqrt(k) (Poulos & Heywood's form; C_beta lumps their numerical factor and
  calibration constant).
* Rapid distortion (isotropic compression, Morel & Mansour): angular momentum of
  the eddies with L ~ rho^(-1/3) gives k ~ rho^(2/3) and eps ~ k^(3/2)/L ~ rho^(4/3),
  hence the 2/3 and 4/3 terms.  ``rho_dot_over_rho`` should be the *distortion*
  part, -dV/dt / V (equal to drho/dt / rho while the valves are shut): while gas
  flows in, the density also rises by mass addition, which is already the
  inflow term and is not a compression of the existing eddies.
* C1 = 1.44, C2 = 1.92 (Launder & Spalding 1974).  With no inflow, no
  compression, K = 0 and the limiter off the system is the decay dk/dt = -eps,
  deps/dt = -C2 eps^2/k, solved by k = k0 (1 + t/tau)^(-n), n = 1/(C2 - 1),
  tau = n k0/eps0.
* G, length-scale limiter (an addition of this package, grade D): left alone,
  the integral scale l = k^(3/2)/eps of the equations above grows past the
  chamber (a crude intake-compression run at 1200 rpm gave l of 0.1-0.5 m and
  u' of 20-45 m/s at TDC, against the usual u' of about 0.5-0.8 mean piston
  speed).  Eddies cannot be larger than the chamber, so whenever l exceeds L
  the term G relaxes ln eps towards ln(k^(3/2)/L) -- Poulos & Heywood's
  algebraic dissipation -- at the large-eddy turnover rate C_L sqrt(k)/L.
  softplus_w(y) = w ln(1 + exp(y/w)) switches it off with exponentially small
  tails (w = 0.05: below 1e-10 once l < L/e).  With C_L = 1 the same crude run
  gives u' = 6.4 m/s at firing TDC at 1200 rpm (0.9 S_p; 5.3 at 1000, 8.0 at
  1500 rpm, i.e. proportional to the piston speed), and it depends little on f_j.
  C_L = 0 recovers the plain Morel-Mansour equations.

Positivity
----------
k and eps must stay positive (sqrt(k), eps/k).  The recommended states are
ln k and ln eps (:func:`turbulence_log_rates`): positivity is then structural,
exact, and adds no smoothing error; the decay-type terms become linear
(d ln k/dt = -eps/k ...) and the dilution terms constant rates.  K needs no
guard: every sink in dK/dt is proportional to K, so K = 0 is a barrier.  The
plain rates (:func:`turbulence_rates`) are provided for checks and for
formulations in k and eps; they assume k, eps > 0.
"""
from __future__ import annotations

import casadi as ca

from engine_model.core.smooth import (
    scaled_softplus_bounded,
    smooth_abs,
    smooth_max,
    smooth_min,
)
from engine_model.cylinder.params import packaged as _default


def characteristic_length(volume, bore,
                          limit_fraction=_default("turbulence.length_limit_fraction"),
                          eps=_default("turbulence.length_smoothing")):
    """Integral length scale L (m): instantaneous chamber height V / (pi D^2/4), at most D/2.

    The smooth minimum (band ``eps`` in m) follows the usual 0-D choice of
    clearance height near TDC, bounded by the bore radius for the open cylinder
    near BDC (Poulos & Heywood 1983 use the chamber geometry in the same spirit).
    """
    height = volume / (0.25 * ca.pi * bore * bore)
    return smooth_min(height, limit_fraction * bore, eps)


def jet_speed(mdot, rho, area_eff, mdot_eps=1.0e-6, area_floor=1.0e-7):
    """Mean jet speed through a valve (m/s): |mdot| / (rho A_eff), smoothly.

    |mdot| is :func:`~engine_model.core.smooth.smooth_abs` (band ``mdot_eps`` kg/s)
    and A_eff has a smooth floor (``area_floor`` m^2, 0.01 % of the open area), so
    the 0/0 of a shut valve gives 0 instead of NaN.  If the flow element already
    has the throat velocity of its isentropic expansion, pass that instead: it is
    the same quantity without the division.
    """
    area = smooth_max(area_eff, area_floor, 0.1 * area_floor)
    return smooth_abs(mdot, mdot_eps) / (rho * area)


def production_rate(K, k, length, C_beta=_default("turbulence.C_beta")):
    """P = C_beta K sqrt(k) / L (m^2/s^3): mean-flow energy cascading into turbulence."""
    return C_beta * K * ca.sqrt(k) / length


def _limiter_rate(ln_k, ln_eps, length, C_L, width):
    """G / eps (1/s): relaxation of ln eps towards ln(k^1.5 / L) when l = k^1.5/eps > L."""
    excess = 1.5 * ln_k - ca.log(length) - ln_eps  # ln(eps_L / eps) = ln(l / L)
    return C_L * ca.exp(0.5 * ln_k) / length * scaled_softplus_bounded(excess, width)


def turbulence_rates(K, k, eps, mass, mdot_in, v_jet, length, rho_dot_over_rho,
                     C_beta=_default("turbulence.C_beta"), C1=_default("turbulence.C1"),
                     C2=_default("turbulence.C2"),
                     jet_fraction=_default("turbulence.jet_fraction"),
                     C_L=_default("turbulence.C_L"),
                     limiter_width=_default("turbulence.limiter_width")):
    """(dK/dt, dk/dt, deps/dt) in m^2/s^3, m^2/s^3, m^2/s^4 (equations in the module docstring).

    ``mass`` (kg), ``mdot_in`` (kg/s, >= 0: the sum of all inflows, both valves,
    backflow included), ``v_jet`` (m/s, the inflow's mass-weighted rms jet
    speed), ``length`` (m), ``rho_dot_over_rho`` (1/s; pass -dV/dt/V).
    Assumes k, eps > 0; prefer :func:`turbulence_log_rates` in a DAE.
    """
    dK, dlnk, dlneps = turbulence_log_rates(K, ca.log(k), ca.log(eps), mass, mdot_in, v_jet,
                                            length, rho_dot_over_rho, C_beta, C1, C2,
                                            jet_fraction, C_L, limiter_width)
    return dK, k * dlnk, eps * dlneps


def turbulence_log_rates(K, ln_k, ln_eps, mass, mdot_in, v_jet, length, rho_dot_over_rho,
                         C_beta=_default("turbulence.C_beta"), C1=_default("turbulence.C1"),
                         C2=_default("turbulence.C2"),
                         jet_fraction=_default("turbulence.jet_fraction"),
                         C_L=_default("turbulence.C_L"),
                         limiter_width=_default("turbulence.limiter_width")):
    """(dK/dt, d ln k/dt, d ln eps/dt): the model with ln k and ln eps as states.

    d ln k/dt = P/k - eps/k + (2/3) rho_dot/rho - mdot_in/m,
    d ln eps/dt = C1 P/k - C2 eps/k + (4/3) rho_dot/rho - mdot_in/m + G/eps,
    with k = exp(ln_k), eps = exp(ln_eps) and P/k = C_beta K / (L sqrt(k)).
    """
    sqrt_k = ca.exp(0.5 * ln_k)
    dilution = mdot_in / mass
    prod_over_k = C_beta * K / (length * sqrt_k)
    eps_over_k = ca.exp(ln_eps - ln_k)
    dK = dilution * (0.5 * jet_fraction * v_jet * v_jet - K) - prod_over_k * sqrt_k * sqrt_k
    dlnk = prod_over_k - eps_over_k + (2.0 / 3.0) * rho_dot_over_rho - dilution
    dlneps = (C1 * prod_over_k - C2 * eps_over_k + (4.0 / 3.0) * rho_dot_over_rho - dilution
              + _limiter_rate(ln_k, ln_eps, length, C_L, limiter_width))
    return dK, dlnk, dlneps


def decay_solution(t, k0, eps0, C2=_default("turbulence.C2")):
    """Analytic decay of isotropic turbulence (no production, inflow or compression): (k, eps).

    k = k0 (1 + t/tau)^(-n), eps = eps0 (1 + t/tau)^(-n-1), n = 1/(C2 - 1), tau = n k0/eps0.
    """
    n = 1.0 / (C2 - 1.0)
    tau = n * k0 / eps0
    base = 1.0 + t / tau
    return k0 * base ** (-n), eps0 * base ** (-n - 1.0)
