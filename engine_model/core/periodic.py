"""Cycle-periodic steady states by Newton shooting on the flat DAE.

Find x0 with  x(T; x0) - x0 - shift = 0  for the periodic states, where T is
the cycle period.  ``shift`` allows states that advance by a fixed amount per
cycle (a crank angle grows by 4 pi).  Accumulators (work, heat, mass passed)
are bookkeeping: they start at zero and are left out of the condition.

The Jacobian of the cycle map comes from IDAS forward sensitivities through
CasADi, so the same code differentiates through the steady state: at the
solution, dx0/dp = -(M_x - I)^{-1} M_p with M the cycle map.
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from engine_model.core.dae import FlatDAE
from engine_model.core.simulate import IntegrationError, build_integrator


@dataclass
class PeriodicSolution:
    x0: np.ndarray  # full state vector at the start of the periodic cycle
    residual: float  # max |x(T) - x0 - shift| / nominal over the periodic states
    iterations: int
    history: list
    wall_time: float


def periodic_states(dae: FlatDAE):
    """Indices of the states that take part in the periodicity condition."""
    return [i for i, n in enumerate(dae.x_names) if not dae.info[n].accumulator]


def cycle_map(dae: FlatDAE, period, *, p=None, u=None, rtol=1e-8, atol=1e-10,
              max_num_steps=100000, options=None):
    """CasADi Function xs0 (scaled, all states) -> xs(T) (scaled), with p and u fixed."""
    # sensitivities without their own error control: the Newton iteration
    # only needs a good Jacobian, and the residual itself is integrated tightly
    opts = {"fsens_err_con": False}
    opts.update(options or {})
    F, xn, zn = build_integrator(dae, [0.0, period], rtol=rtol, atol=atol,
                                 max_num_steps=max_num_steps, options=opts)
    pv = dae.p0(p)
    uv = dae.u0(u)
    xs = ca.MX.sym("xs", len(dae.x))
    args = {"x0": xs, "p": pv, "u": uv}
    if len(zn):
        args["z0"] = dae.z0() / zn
    out = F(**args)
    return ca.Function("cycle_map", [xs], [out["xf"][:, -1]]), xn


def solve_periodic(dae: FlatDAE, period, *, x0=None, p=None, u=None, shift=None, tol=1e-6,
                   max_iter=25, warmup_cycles=10, rtol=1e-8, atol=1e-10, log=None,
                   jacobian="finite_difference", fd_step=1e-4):
    """Newton shooting for the periodic steady state; returns :class:`PeriodicSolution`.

    ``x0`` is the starting guess (dict by name or vector); ``shift`` a dict of
    per-cycle advances by state name.  ``warmup_cycles`` plain cycles are run
    first, to land near the periodic orbit before Newton starts.  Convergence:
    max scaled residual below ``tol`` (keep it well above the integration
    tolerance ``rtol``: the cycle map is only known to that accuracy).

    ``jacobian``: ``"finite_difference"`` (one extra cycle per periodic state,
    forward differences of step ``fd_step`` in scaled variables) or
    ``"sensitivity"`` (IDAS forward sensitivities).  Measured on one cylinder
    with walls (27 periodic states): 4 s against 25 s per Jacobian; both give
    Newton the same convergence.
    """
    started = _time.perf_counter()
    M, xn = cycle_map(dae, period, p=p, u=u, rtol=rtol, atol=atol)
    idx = periodic_states(dae)
    acc = [i for i in range(len(dae.x)) if i not in idx]
    sh = np.zeros(len(dae.x))
    for name, val in (shift or {}).items():
        sh[dae.x_names.index(name)] = val
    sh_s = sh / xn
    xs = dae.x0(x0) / xn
    xs[acc] = dae.x0()[acc] / xn[acc]

    def advance(x):
        try:
            y = np.array(M(x)).ravel()
        except RuntimeError as err:
            raise IntegrationError(f"cycle integration failed: {err}") from err
        y[acc] = x[acc]
        return y

    for _ in range(warmup_cycles):
        y = advance(xs)
        xs = y - sh_s
        xs[acc] = dae.x0()[acc] / xn[acc]

    xsym = ca.MX.sym("x", len(idx))
    full = ca.MX(ca.DM(xs))
    full = ca.vertcat(*[xsym[idx.index(i)] if i in idx else full[i] for i in range(len(xs))])
    Mf = M(full)
    res = ca.vertcat(*[Mf[i] - full[i] - sh_s[i] for i in idx])
    G = ca.Function("periodic_residual", [xsym], [res, ca.jacobian(res, xsym)])
    R = ca.Function("periodic_residual_only", [xsym], [res])
    history = []
    xp = xs[idx].copy()
    it = 0
    J = None
    for it in range(1, max_iter + 1):
        # chord Newton: the cycle-map Jacobian (IDAS forward sensitivities, the
        # expensive part) is refreshed only when convergence slows down
        if J is None or (len(history) > 1 and history[-1] > 0.3 * history[-2]):
            if jacobian == "sensitivity":
                r, J = G(xp)
                r, J = np.array(r).ravel(), np.array(J)
            else:
                r = np.array(R(xp)).ravel()
                J = np.empty((len(idx), len(idx)))
                for j in range(len(idx)):
                    xj = xp.copy()
                    xj[j] += fd_step
                    J[:, j] = (np.array(R(xj)).ravel() - r) / fd_step
            jac_fresh = True
        else:
            r = np.array(R(xp)).ravel()
            jac_fresh = False
        err = float(np.max(np.abs(r)))
        history.append(err)
        if log:
            log(f"periodic Newton {it}: max scaled residual {err:.3e}"
                + (" (new Jacobian)" if jac_fresh else ""))
        if err < tol:
            break
        dx = np.linalg.solve(J, -r)
        # damp large steps: a Newton step may not leave the region where the
        # cycle integrates (negative masses, temperatures)
        step = 1.0
        for _ in range(8):
            trial = xp + step * dx
            try:
                r_t = np.array(R(trial)).ravel()
                if np.all(np.isfinite(r_t)) and np.max(np.abs(r_t)) < max(err, 1e-300) * 1.5:
                    break
            except RuntimeError:
                pass
            step *= 0.5
        xp = xp + step * dx
    else:
        r = np.array(R(xp)).ravel()
        history.append(float(np.max(np.abs(r))))
    xs[idx] = xp
    return PeriodicSolution(xs * xn, history[-1], it, history, _time.perf_counter() - started)
