"""The adjoint DAE of the flat engine model, built by hand and integrated backward by IDAS.

Why not CasADi's reverse mode through the chunk integrator (IDAS's own adjoint module)?
Measured (``docs/sensitivity.md``): it integrates every chunk forward again with checkpoints
and controls the adjoint states with the states' own absolute tolerance, so the backward
pass took 3.5 times the plain pass's steps, and every backward residual evaluated the full
compiled Jacobian: a chunk backward cost 15.5 plain chunks.  Here

* the forward trajectory is the plain run's own output (every state and algebraic variable
  at the 1 deg output points, kept from the plain pass: no second forward pass);
* the adjoint DAE is written out: in reversed time tau = T - t, for the scaled model
  x' = f(t, x, z, p, u), 0 = g(t, x, z, p, u),

      d lambda / d tau = f_x^T lambda + g_x^T nu,     0 = f_z^T lambda + g_z^T nu,
      d q / d tau      = f_p^T lambda + g_p^T nu,

  (the continuous adjoint of a semi-explicit index-1 DAE, as in Cao, Li, Petzold and
  Serban, SIAM J. Sci. Comput. 24 (2003) 1076-1089, which IDAS's adjoint module implements),

  with x, z between the output points from cubic splines through them (clamped to the
  model's own x' at a chunk's ends, natural for z; a piecewise-linear trajectory gave the
  adjoint a kink at every output point and 1.7 times the steps), their B-spline coefficients
  handed to the integrator as its piecewise-constant input, :data:`GROUP` output intervals
  per column (IDAS restarts where its input changes);
* the right-hand side is one reverse sweep of the residual (compiled, 2.7 times a
  residual's instructions), the parameter integral q is carried as states (a quadrature
  evaluates the sweep a second time per step), and the Newton matrix is the transposed
  model Jacobian (compiled, ``jac_adjres``);
* the adjoint states have their own tolerances (the seeds are normalised so lambda is of
  order one).

Measured (``benchmarks/adjoint_dae.py``, docs/sensitivity.md): it needs about twice the
forward pass's steps at the accuracy wanted (error-test failures on 12 % of them), each
backward residual costs 3.2 and each Jacobian 3.9 forward ones, so it is no cheaper than
CasADi's reverse mode at the same accuracy; ``droop_sensitivities(adjoint="dae")`` offers it
for comparison, the default stays ``"casadi"``.

lambda(t) is the derivative of the output functional with respect to the scaled state at t;
a functional's point weights on the crank angle at output points are jumps of lambda there.
The derivative with respect to the DAE parameters is the sum of q over the chunks, and with
respect to the start state lambda(0).

The Jacobian function declares the blocks with respect to the interval data, the time and
the parameters structurally zero: IDAS differentiates with respect to lambda and nu only
(nothing else depends on them), and those blocks would be the model's second derivatives.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from engine_model.core import compiled as _compiled

#: version of what an adjoint library holds (part of its cache key)
SCHEME = "adjres+jac_adjres/1"
NAME = "adjres"


#: output intervals per column of the backward integrator's input: IDAS restarts where its
#: input changes, and a restart every output interval (1 deg) cost 14 steps an interval
GROUP = 30


def interval_layout(nx, nz, nu, group=GROUP):
    """Slices of one input column of the backward integrator: ``group`` + 1 states and
    algebraics at consecutive output points, latest first (node k at forward time
    ``t_top - k h``), the model input of each of the ``group`` intervals, the column's start
    in reversed time ``tau0``, the output spacing ``h`` and ``T`` = t_top + tau0."""
    o = 0
    out = {}
    for key, n in (("X", (group + 3) * nx), ("Z", (group + 3) * nz), ("u", group * nu),
                   ("tau0", 1), ("h", 1), ("T", 1)):
        out[key] = slice(o, o + n)
        o += n
    out["size"] = o
    out["group"] = group
    return out


def _bspline3(y):
    """The cardinal cubic B-spline (support -2 .. 2, knots at the integers)."""
    a = ca.fabs(y)
    return ca.if_else(a < 1, 2.0 / 3.0 - a ** 2 + 0.5 * a ** 3,
                      ca.if_else(a < 2, (2 - a) ** 3 / 6.0, 0.0))


def spline_coefficients(Y, h, slope_start=None, slope_end=None):
    """Coefficients c_-1 .. c_m (columns) of the cubic spline on equally spaced nodes
    (spacing ``h``) through the columns of ``Y`` (n, m + 1): S(t_k) = (c_(k-1) + 4 c_k +
    c_(k+1)) / 6.  Ends clamped to the given slopes [1/s], else natural (S'' = 0)."""
    from scipy.linalg import solve_banded

    n, m1 = Y.shape
    M = m1 + 2
    ab = np.zeros((3, M))
    rhs = np.zeros((M, n))
    # interior rows k = 0 .. m: unknown index k + 1 (c_(k-1), c_k, c_(k+1))
    ab[0, 2:] = 1.0 / 6.0
    ab[1, 1:-1] = 4.0 / 6.0
    ab[2, :-2] = 1.0 / 6.0
    rhs[1:-1] = Y.T
    # first row: c_-1 and c_1 (a band of width one: written through the super-diagonal)
    if slope_start is None:  # c_-1 - 2 c_0 + c_1 = 0
        ab[1, 0], ab[0, 1] = 1.0, -2.0
        row0 = (0, 2, 1.0)
    else:  # (c_1 - c_-1) / (2 h) = slope
        ab[1, 0], ab[0, 1] = -1.0, 0.0
        row0 = (0, 2, 1.0)
        rhs[0] = 2 * h * np.asarray(slope_start)
    if slope_end is None:
        ab[1, -1], ab[2, -2] = 1.0, -2.0
        rowm = (M - 1, M - 3, 1.0)
    else:
        ab[1, -1], ab[2, -2] = 1.0, 0.0
        rowm = (M - 1, M - 3, -1.0)
        rhs[-1] = 2 * h * np.asarray(slope_end)
    # the end rows reach two unknowns away: solve with a general banded (2, 2) layout
    ab2 = np.zeros((5, M))
    ab2[1:4] = ab
    ab2[0, row0[1]] = row0[2]  # row 0, column 2
    ab2[4, rowm[1]] = rowm[2]  # row M - 1, column M - 3
    return solve_banded((2, 2), ab2, rhs).T


def backward_functions(res: ca.Function, group=GROUP):
    """(adjres, jac_adjres) SX Functions for the scaled residual ``res`` (t, x, z, p, u) ->
    (ode, alg, quad, zero) of :func:`engine_model.core.compiled.residual_function`.

    ``adjres(t=tau, x=[lambda; q], z=nu, p, u=column) -> (ode, alg, quad, zero)``, the
    adjoint DAE of the module notes with the parameter integral q as states (a quadrature
    would evaluate the reverse sweep a second time per step); ``jac_adjres`` its Jacobian in
    CasADi's layout for ``jac_<name>`` (blocks with respect to lambda and nu; the others
    structurally zero).  x and z between the nodes: linear (hat functions of
    s = (tau - tau0) / h).
    """
    nx, nz = res.numel_in(1), res.numel_in(2)
    npar, nu = res.numel_in(3), res.numel_in(4)
    lay = interval_layout(nx, nz, nu, group)
    tau = ca.SX.sym("t")
    lam = ca.SX.sym("x", nx + npar)
    nu_ = ca.SX.sym("z", nz)
    p = ca.SX.sym("p", npar)
    col = ca.SX.sym("u", lay["size"])
    tau0, h, T = col[lay["tau0"]], col[lay["h"]], col[lay["T"]]
    t_fwd = T - tau
    s = (tau - tau0) / h
    Xn = ca.reshape(col[lay["X"]], nx, group + 3)
    Zn = ca.reshape(col[lay["Z"]], nz, group + 3)
    Un = ca.reshape(col[lay["u"]], nu, group)
    hats = ca.vertcat(*[_bspline3(s - (k - 1)) for k in range(group + 3)])
    boxes = ca.vertcat(*[ca.logic_and(s >= k, s < k + 1) if k < group - 1 else s >= k
                         for k in range(group)])
    x = ca.mtimes(Xn, hats)
    z = ca.mtimes(Zn, hats)
    um = ca.mtimes(Un, boxes) if nu else ca.SX(0, 1)
    # one reverse sweep of the residual, written out in SX (then merged by cse)
    ts, xs, zs = ca.SX.sym("ts"), ca.SX.sym("xs", nx), ca.SX.sym("zs", nz)
    ps, us = ca.SX.sym("ps", npar), ca.SX.sym("us", nu)
    ode, alg = res(ts, xs, zs, ps, us)[:2]
    r = ca.vertcat(ode, alg)
    w = ca.vertcat(ca.SX.sym("wl", nx), ca.SX.sym("wn", nz))
    back = ca.jtimes(r, ca.vertcat(xs, zs, ps), w, True)
    sweep = ca.Function("sweep", [ts, xs, zs, ps, us, w], [back])
    jblocks = ca.Function("blocks", [ts, xs, zs, ps, us],
                          [ca.jacobian(ode, xs), ca.jacobian(ode, zs), ca.jacobian(ode, ps),
                           ca.jacobian(alg, xs), ca.jacobian(alg, zs), ca.jacobian(alg, ps)])
    b = sweep(t_fwd, x, z, p, um, ca.vertcat(lam[:nx], nu_))
    b = ca.cse(b)
    empty = ca.SX(0, 1)
    names_in, names_out = ["t", "x", "z", "p", "u"], ["ode", "alg", "quad", "zero"]
    adjres = ca.Function(NAME, [tau, lam, nu_, p, col],
                         [ca.vertcat(b[:nx], b[nx + nz:]), b[nx:nx + nz], empty, empty],
                         names_in, names_out)
    fx, fz, fp, gx, gz, gp = jblocks(t_fwd, x, z, p, um)
    outs_sym = [ca.SX.sym("out_ode", nx + npar), ca.SX.sym("out_alg", nz),
                ca.SX.sym("out_quad", 0), ca.SX.sym("out_zero", 0)]
    sizes_in = {"t": 1, "x": nx + npar, "z": nz, "p": npar, "u": lay["size"]}
    sizes_out = {"ode": nx + npar, "alg": nz, "quad": 0, "zero": 0}
    filled = {("ode", "x"): ca.horzcat(ca.vertcat(fx.T, fp.T), ca.SX(nx + npar, npar)),
              ("ode", "z"): ca.vertcat(gx.T, gp.T),
              ("alg", "x"): ca.horzcat(fz.T, ca.SX(nz, npar)), ("alg", "z"): gz.T}
    blocks, bnames = [], []
    for o in names_out:
        for i in names_in:
            blk = filled.get((o, i))
            blocks.append(blk if blk is not None else ca.SX(sizes_out[o], sizes_in[i]))
            bnames.append(f"jac_{o}_{i}")
    jac = ca.Function(f"jac_{NAME}", [tau, lam, nu_, p, col] + outs_sym, blocks,
                      names_in + [f"out_{o}" for o in names_out], bnames)
    return adjres, jac


def _source(adjres, jac):
    cg = ca.CodeGenerator(f"{NAME}.c", {"with_header": False})
    cg.add(adjres)
    cg.add(jac)
    return cg.dump()


def compiled_backward(res: ca.Function, point, *, directory=None, stats=None):
    """The adjoint DAE's functions compiled and cached (as the model's, by
    :func:`engine_model.core.compiled.cached_library`); raises
    :class:`~engine_model.core.compiled.CompileError` without a working compiler.  ``point``:
    (tau, lambda, nu, p, u column) for the self-check against the SX functions."""
    adjres, jac = backward_functions(res)
    return _compiled.cached_library(
        _compiled.fingerprint(adjres) + "\0" + SCHEME, lambda: _source(adjres, jac), _load,
        lambda ext: _self_check(adjres, jac, ext, point), memo_tag="adjoint",
        directory=directory, stats=stats)


def _load(so_path):
    with _compiled.fresh_link(so_path) as link:
        ext = ca.external(NAME, link)
    _compiled._KEEP.append(ext)
    return ext


def _self_check(adjres, jac, ext, point):
    args = [ca.DM(a) for a in point]
    ref, got = adjres.call(args), ext.call(args)
    for i, (r, g) in enumerate(zip(ref, got)):
        _compiled._close(g, r, f"adjoint output '{adjres.name_out(i)}'")
    jg = ext.jacobian()
    if jg.class_name() != "External":
        raise _compiled.CompileError(f"jac_{NAME} is not taken from the library")
    for i, (r, g) in enumerate(zip(jac.call(args + ref), jg.call(args + ref))):
        _compiled._close(g, r, f"adjoint '{jac.name_out(i)}'")


def columns(CX, CZ, t, u, tau_start, group=GROUP):
    """The backward integrator's input columns for a stretch of a chunk: ``CX`` (nx, m + 3)
    and ``CZ`` (nz, m + 3) the spline coefficients (:func:`spline_coefficients`) of the
    scaled states over the stretch's forward output times ``t`` (m + 1, equally spaced),
    ``u`` (nu, m) the model input of each forward interval, ``tau_start`` the reversed time
    at ``t[-1]``.  Returns (columns, reversed times at the columns' ends): column j covers
    the output intervals j group .. (j + 1) group - 1 counted backward; a shorter last
    column repeats its last coefficient (never reached)."""
    m = t.size - 1
    h = float(t[1] - t[0])
    ub = np.asarray(u, dtype=float).reshape(-1, m)[:, ::-1]
    cols, ends = [], []
    for j0 in range(0, m, group):
        g = min(group, m - j0)
        kt = m - j0  # forward node at the column's start
        idx = np.maximum(kt - np.arange(group + 3) + 2, 0)  # coefficient columns (c_-1 at 0)
        iv = np.minimum(np.arange(j0, j0 + group), j0 + g - 1)
        tau0 = tau_start + j0 * h
        t_top = float(t[kt])
        cols.append(np.concatenate([CX[:, idx].ravel(order="F"), CZ[:, idx].ravel(order="F"),
                                    ub[:, iv].ravel(order="F"), [tau0, h, t_top + tau0]]))
        ends.append(tau_start + (j0 + g) * h)
    return np.array(cols).T, np.array(ends)
