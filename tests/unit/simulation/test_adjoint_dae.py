"""The hand-built adjoint DAE's pieces (engine_model.simulation.adjoint_dae), on a small model:
its splines against SciPy's, its right-hand side against J^T lambda from a Jacobian formed by
central differences, its Jacobian function against differences of the right-hand side."""
import casadi as ca
import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from engine_model.simulation import adjoint_dae as ad


def _toy_residual():
    """(t, x, z, p, u) -> (ode, alg, quad, zero): two states, one algebraic, two parameters."""
    t, x, z = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("z", 1)
    p, u = ca.SX.sym("p", 2), ca.SX.sym("u", 1)
    ode = ca.vertcat(-p[0] * x[0] * x[1] + z[0] + u[0], ca.sin(x[0]) - p[1] * x[1] ** 2 + t)
    alg = ca.vertcat(z[0] ** 3 + 2 * z[0] - x[0] * p[1])
    e = ca.SX(0, 1)
    return ca.Function("res", [t, x, z, p, u], [ode, alg, e, e],
                       ["t", "x", "z", "p", "u"], ["ode", "alg", "quad", "zero"])


@pytest.mark.parametrize("clamped", [True, False])
def test_spline_coefficients_give_scipys_cubic_spline(clamped):
    t = np.linspace(0.0, 2.0, 17)
    h = t[1] - t[0]
    Y = np.vstack([np.sin(3 * t), np.exp(-t)])
    slopes = ([3.0, -1.0], [3 * np.cos(6.0), -np.exp(-2.0)]) if clamped else (None, None)
    C = ad.spline_coefficients(Y, h, *slopes)
    bc = ((1, slopes[0]), (1, slopes[1])) if clamped else "natural"
    ref = CubicSpline(t, Y.T, bc_type=bc)
    tt = np.linspace(0.0, 2.0, 97)
    basis = np.array([[float(ad._bspline3(x / h - (j - 1))) for j in range(C.shape[1])]
                      for x in tt])
    np.testing.assert_allclose(basis @ C.T, ref(tt), atol=1e-12)


def test_right_hand_side_is_the_transposed_jacobian_along_the_spline():
    res = _toy_residual()
    G = 4
    adjres, _jac = ad.backward_functions(res, group=G)
    m = 6  # output intervals of the stretch: a full column and a short one
    t = np.linspace(0.3, 0.3 + 0.05 * m, m + 1)
    X = np.vstack([1 + 0.2 * np.sin(5 * t), 0.5 + t ** 2])
    Z = np.vstack([0.4 + 0.1 * t])
    u = np.full((1, m), 0.2)
    p = np.array([1.3, 0.7])
    CX = ad.spline_coefficients(X, t[1] - t[0])
    CZ = ad.spline_coefficients(Z, t[1] - t[0])
    cols, ends = ad.columns(CX, CZ, t, u, 0.0, group=G)
    np.testing.assert_allclose(ends, [G * 0.05, m * 0.05])
    sx, sz = CubicSpline(t, X.T, bc_type="natural"), CubicSpline(t, Z.T, bc_type="natural")
    rng = np.random.default_rng(3)
    lam, nu = rng.normal(size=2), rng.normal(size=1)
    for tau in (0.01, 0.12, 0.21, 0.27):
        c = cols[:, 0] if tau < ends[0] else cols[:, 1]
        tf = t[-1] - tau
        x, z = sx(tf), sz(tf)
        # the model's Jacobian by central differences, independent of CasADi's AD
        def r(v, tf=tf):
            o = res(tf, v[:2], v[2:3], v[3:], u[:, 0])
            return np.concatenate([np.asarray(o[0]).ravel(), np.asarray(o[1]).ravel()])
        v0 = np.concatenate([x, z, p])
        J = np.array([(r(v0 + e) - r(v0 - e)) / 2e-6 for e in 1e-6 * np.eye(5)]).T
        w = np.concatenate([lam, nu])
        out = adjres(tau, np.concatenate([lam, [0.0, 0.0]]), nu, p, c)
        np.testing.assert_allclose(np.asarray(out[0]).ravel(),
                                   np.concatenate([J[:, :2].T @ w, J[:, 3:].T @ w]), rtol=1e-6,
                                   atol=1e-8)
        np.testing.assert_allclose(np.asarray(out[1]).ravel(), J[:, 2:3].T @ w, rtol=1e-6,
                                   atol=1e-8)


def test_jacobian_function_is_the_derivative_in_lambda_and_nu():
    res = _toy_residual()
    adjres, jac = ad.backward_functions(res, group=3)
    t = np.linspace(0.0, 0.3, 4)
    X = np.vstack([1 + t, 0.5 - t])
    Z = np.vstack([0.3 + 0.2 * t])
    CX, CZ = ad.spline_coefficients(X, 0.1), ad.spline_coefficients(Z, 0.1)
    cols, _ = ad.columns(CX, CZ, t, np.full((1, 3), 0.1), 0.0, group=3)
    p = np.array([0.9, 1.1])
    args = [0.13, np.array([0.4, -0.7, 0.0, 0.0]), np.array([0.25]), p, cols[:, 0]]
    outs = adjres(*args)
    blocks = dict(zip(jac.name_out(), jac(*args, *outs)))

    def f(lz):
        o = adjres(args[0], lz[:4], lz[4:], p, args[4])
        return np.concatenate([np.asarray(o[0]).ravel(), np.asarray(o[1]).ravel()])
    v0 = np.concatenate([args[1], args[2]])
    D = np.array([(f(v0 + e) - f(v0 - e)) / 2e-6 for e in 1e-6 * np.eye(5)]).T
    got = np.block([[np.asarray(ca.densify(blocks["jac_ode_x"])),
                     np.asarray(ca.densify(blocks["jac_ode_z"]))],
                    [np.asarray(ca.densify(blocks["jac_alg_x"])),
                     np.asarray(ca.densify(blocks["jac_alg_z"]))]])
    np.testing.assert_allclose(got, D, rtol=1e-6, atol=1e-8)
    # the blocks IDAS does not use are declared structurally zero
    assert blocks["jac_ode_u"].nnz() == 0 and blocks["jac_ode_p"].nnz() == 0
