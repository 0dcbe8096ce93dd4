"""Newton shooting for a cycle-periodic state and the implicit-function-theorem derivatives,
shared by the two evaluation modes of a test-bed point (:mod:`.cylinder_bed`, :mod:`.engine_bed`).

A mode supplies two CasADi functions of the scaled periodic state ``xs`` and its other
arguments: ``plain(xs, *args)`` whose first output is the cycle residual
``r = M(xs) - xs`` (M the cycle map), and ``with_jac(xs, *args)`` with the same outputs plus,
last, the Jacobian of ``vertcat(r, outputs...)`` with respect to ``vertcat(xs, theta)``
(IDAS forward sensitivities through the compiled residual).  Its first ``n`` rows and columns
are ``M_x - I``.

At the periodic state x* the implicit function theorem gives

    dx*/dtheta = -(M_x - I)^-1 M_theta = (I - M_x)^-1 M_theta,

and an output y(x*, theta) of the periodic cycle ``dy/dtheta = y_x dx*/dtheta + y_theta``
(:func:`total_derivative`), from the same sensitivity run.

Slow modes (wall temperatures, a turbocharger rotor) are eigenvalues of M_x close to 1: a
plain cycle-by-cycle relaxation would need hundreds of cycles, Newton takes them in a step
(``M_x - I`` is small there but well conditioned enough: it is only as singular as the mode is
slow), and the same matrix gives their share of the derivatives.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

from engine_model.core.simulate import build_integrator


class PointFailure(RuntimeError):
    """A point whose periodic cycle could not be found (integration or Newton failure)."""


def newton_periodic(plain, with_jac, xs, args, n, *, tol, max_iter, name="point", log=None,
                    chord=False, max_halvings=6, jacobian=None, final_jacobian=True,
                    refresh=0.3, info=None):
    """Newton shooting from the scaled periodic state ``xs``; returns
    ``(xs, res, iterations, history)`` with ``res`` the outputs of ``with_jac`` at the
    returned state (the derivatives are taken there) and ``history`` the max scaled
    residuals.

    ``chord=False``: a new Jacobian every iteration (cheap for one cylinder).  ``chord=True``:
    the cycle-map Jacobian (the expensive part: one sensitivity direction per state) is kept
    while the residual falls at least threefold per step, the steps in between cost a plain
    cycle each, and a last sensitivity run at the converged state gives the derivatives.
    Steps are halved (up to ``max_halvings`` times) when a full one does not lower the
    residual: a full step may leave the region where the cycle integrates.  ``jacobian``: a
    first chord matrix ``M_x - I`` (a neighbouring solution's).  ``final_jacobian=False``
    returns the plain cycle's outputs where Newton converged on one (no derivatives wanted, or
    wanted from :func:`ift_chord`); ``info`` (a dict) receives the last chord matrix as ``"J"``.
    The cycle map is
    known only to the integration tolerance: a residual within 10 x ``tol`` that has stopped
    falling is that floor and is accepted.  Raises :class:`PointFailure`.
    """
    xs = np.array(xs, dtype=float)
    history = []
    res = None
    J = None if jacobian is None else np.array(jacobian, dtype=float)
    it = 0
    out_next = None
    if J is not None:
        out_next = plain(xs, *args)
        r_next = np.array(out_next[0]).ravel()
    for it in range(1, max_iter + 1):
        fresh = False
        if not chord or J is None:
            res = with_jac(xs, *args)
            r = np.array(res[0]).ravel()
            J = np.array(res[-1])[:n, :n]
            fresh = True
        else:
            r, res = r_next, out_next
            e = float(np.max(np.abs(r)))
            # the kept Jacobian no longer gives Newton's rate: a new one at this state (not at
            # the integration's noise floor, which the test below accepts)
            at_floor = history and e < 10 * tol and e > 0.5 * history[-1]
            if (math.isfinite(e) and e >= tol and history and e > refresh * history[-1]
                    and not at_floor):
                res = with_jac(xs, *args)
                r = np.array(res[0]).ravel()
                J = np.array(res[-1])[:n, :n]
                fresh = True
        err = float(np.max(np.abs(r)))
        history.append(err)
        if log:
            log(f"  {name}: periodic Newton {it}: max scaled residual {err:.2e}"
                + (" (new Jacobian)" if chord and fresh else ""))
        if not math.isfinite(err):
            raise PointFailure(f"point '{name}': non-finite cycle residual")
        floor = len(history) > 1 and err < 10 * tol and err > 0.5 * history[-2]
        if err < tol or floor:
            if not fresh and final_jacobian:
                # the derivatives are wanted at this very state
                res = with_jac(xs, *args)
                J = np.array(res[-1])[:n, :n]
            if info is not None:
                info["J"] = J
            return xs, res, it, history
        step = np.linalg.solve(J, -r)
        lam = 1.0
        r_next = out_next = None
        for _ in range(max_halvings):
            trial = xs + lam * step
            try:
                ot = plain(trial, *args)
                rt = np.array(ot[0]).ravel()
                if np.all(np.isfinite(rt)) and np.max(np.abs(rt)) < 1.5 * err:
                    r_next, out_next = rt, ot
                    break
            except RuntimeError:
                pass
            lam *= 0.5
        xs = xs + lam * step
        if r_next is None and chord:
            # no trial was accepted: the last halved step is taken, its residual computed
            out_next = plain(xs, *args)
            r_next = np.array(out_next[0]).ravel()
    raise PointFailure(f"point '{name}': periodic Newton did not converge in {max_iter} "
                          f"iterations (residual {history[-1]:.1e})")


def ift_chord(directional, xs, args, n, m, J, *, rtol=1e-7, floor=1e-4, max_iter=15, log=None,
              name="point", stats=None):
    """The implicit-function-theorem derivatives without a new cycle-map Jacobian: solve
    ``(M_x - I) dx = -M_theta`` by the chord iteration ``dx <- dx - J^-1 D(dx)`` with
    ``D(dx) = (M_x - I) dx + M_theta``, the residual of the periodic state's sensitivity
    equation, and ``J`` a neighbouring solution's ``M_x - I``.

    ``directional(xs, *args, S)`` gives the directional derivatives of ``vertcat(r, outputs)``
    along the columns of ``S`` = ``[dx; I_m]`` (one IDAS forward-sensitivity run with ``m``
    directions instead of ``n + m``); at convergence its output rows are the total derivatives
    ``y_x dx + y_theta``, returned as an array (rows: the outputs, columns: theta).  Converged:
    every column's residual below ``rtol`` times that column's ``M_theta`` (the slow modes
    amplify what is left by up to 1 / (1 - eigenvalue), about 1e3 for the walls).  The
    sensitivities are known only to the integration tolerance: a residual below ``floor`` that
    has stopped falling (less than twofold) is that floor, and accepted (a fresh Jacobian's
    theorem would see the same noise).  Returns None where it stalls above ``floor`` or runs
    out of iterations: the caller takes a full Jacobian then."""
    dx = np.zeros((n, m))
    eye = np.eye(m)
    scale = None
    prev = math.inf
    for k in range(1, max_iter + 1):
        D = np.array(directional(xs, *args, np.vstack([dx, eye])))
        Dr = D[:n]
        if scale is None:
            scale = np.maximum(np.max(np.abs(Dr), axis=0), 1e-300)  # |M_theta| per column
        err = float(np.max(np.max(np.abs(Dr), axis=0) / scale))
        if log:
            log(f"  {name}: sensitivity chord {k}: relative residual {err:.1e}")
        if stats is not None:
            # dx*/dtheta of the returned derivatives (scaled states), for callers that need it
            stats.update(iterations=k, residual=err, dx=dx)
        if err < rtol:
            return D[n:]
        if not math.isfinite(err):
            return None
        if k > 2 and err > 0.5 * prev:
            return D[n:] if err < floor else None
        prev = err
        dx = dx - np.linalg.solve(J, Dr)
    return None


def cycle_integrator(dae, period, N, *, rtol, atol, compiled, max_num_steps=200000):
    """IDAS over one cycle of ``period`` with ``N`` output samples (the grid's right ends)
    and error-controlled forward sensitivities (the derivatives are results here, not only a
    Newton matrix); returns (integrator, grid)."""
    grid = np.linspace(0.0, period, N + 1)
    # second_order_correction off: CasADi's Newton matrix of the augmented sensitivity DAE is
    # then block-diagonal; the coupling blocks it would add are the model's second derivatives,
    # which the compiled path supplies as zeros anyway (core.compiled.EXACT_SECOND_DERIVATIVES),
    # so the correction only cost evaluations.  The sensitivities converge to the same values
    # (they are still in the error test: CasADi integrates them as states of one DAE)
    F, _, _ = build_integrator(dae, grid, rtol=rtol, atol=atol, max_num_steps=max_num_steps,
                               compiled=compiled,
                               options={"fsens_err_con": True, "second_order_correction": False})
    return F, grid


def start_vector(dae, periodic, xn):
    """The symbol of the scaled periodic states and the whole scaled start vector built from
    it, the other states (accumulators, what feeds nothing) at their start values."""
    xp = ca.MX.sym("xp", len(periodic))
    start = dae.x0() / xn
    x0 = [ca.MX(start[i]) for i in range(len(dae.x_names))]
    for k, i in enumerate(periodic):
        x0[i] = xp[k]
    return xp, ca.vertcat(*x0)


def state_derivative(J, n):
    """dx*/dtheta = -(M_x - I)^-1 M_theta from the Jacobian ``J`` of ``vertcat(r, ...)`` with
    respect to ``vertcat(x, theta)`` (its first n rows: ``(M_x - I, M_theta)``)."""
    return -np.linalg.solve(J[:n, :n], J[:n, n:])


def total_derivative(J, rows, n, dx):
    """d output / d theta of the output rows ``rows`` (a slice of J) through the periodic
    state: ``y_x dx*/dtheta + y_theta``."""
    block = J[rows]
    return block[:, :n] @ dx + block[:, n:]


def parabola_peak(p, dp):
    """Peak of a periodic sampled trace by the parabola through its highest sample and the
    two neighbours: ``(i, delta, p_max, dp_max, ddelta)`` with the peak at sample
    ``i + delta``; ``dp`` holds d p / d theta per sample (rows), the results' derivatives
    follow from it."""
    N = len(p)
    i = int(np.argmax(p))
    a, b, c = p[(i - 1) % N], p[i], p[(i + 1) % N]
    da, db, dc = dp[(i - 1) % N], dp[i], dp[(i + 1) % N]
    den = a - 2.0 * b + c
    delta = 0.5 * (a - c) / den
    ddelta = 0.5 * ((da - dc) * den - (a - c) * (da - 2.0 * db + dc)) / den ** 2
    p_max = b - 0.25 * (a - c) * delta
    dp_max = db - 0.25 * ((da - dc) * delta + (a - c) * ddelta)
    return i, float(delta), float(p_max), dp_max, ddelta


def closed_cycle_work(p, V, dp):
    """Net indicated work over a closed periodic cycle (trapezoid in V, wrapping) and its
    derivative (V does not depend on the constants)."""
    Vn = np.roll(V, -1)
    pn = np.roll(p, -1)
    W = float(np.sum(0.5 * (p + pn) * (Vn - V)))
    w = 0.5 * (Vn - V)
    dW = (w[:, None] * dp + w[:, None] * np.roll(dp, -1, axis=0)).sum(axis=0)
    return W, dW


def pressure_at(evaluation, angles):
    """A periodic cycle's pressure at ``angles`` (rad from firing TDC, within the cycle) and its
    Jacobian, by linear interpolation between the samples of ``evaluation`` (a
    :class:`~.cylinder_bed.PointEvaluation`)."""
    a, p, dp = (evaluation.trace_angle, evaluation.trace_pressure,
                evaluation.trace_pressure_jacobian)
    angles = np.asarray(angles, dtype=float)
    j = np.clip(np.searchsorted(a, angles) - 1, 0, len(a) - 2)
    w = (angles - a[j]) / (a[j + 1] - a[j])
    val = (1.0 - w) * p[j] + w * p[j + 1]
    jac = (1.0 - w)[:, None] * dp[j] + w[:, None] * dp[j + 1]
    return val, jac


__all__ = ["PointFailure", "closed_cycle_work", "cycle_integrator", "ift_chord", "newton_periodic",
           "parabola_peak", "pressure_at", "start_vector", "state_derivative",
           "total_derivative"]
