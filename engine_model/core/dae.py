"""The flat DAE: what simulation, steady state, calibration and sensitivities share.

    x' = f(t, x, z, p, u)        differential states x
    0  = g(t, x, z, p, u)        algebraic variables z (only genuinely implicit ones)

``p`` holds the parameters chosen free at flattening (symbolic), ``u`` the
external inputs.  Every named variable of the model is available as an
output expression of (t, x, z, p, u).
"""
from __future__ import annotations

import fnmatch

import casadi as ca
import numpy as np

from engine_model.core.component import ModelError


def _vc(items):
    """Column of SX scalars; an empty SX column (not a DM) when there are none."""
    return ca.vertcat(*items) if items else ca.SX(0, 1)


class FlatDAE:
    def __init__(self, *, time, x, x_names, z, z_names, p, p_names, u, u_names, ode, alg,
                 alg_labels, outputs, info, parameters):
        self.time = time
        self.x, self.x_names = list(x), list(x_names)
        self.z, self.z_names = list(z), list(z_names)
        self.p, self.p_names = list(p), list(p_names)
        self.u, self.u_names = list(u), list(u_names)
        self.ode, self.alg = list(ode), list(alg)
        self.alg_labels = alg_labels
        self.outputs = outputs
        self.info = info
        self.parameters = parameters

    # ------------------------------------------------------------- summary
    @property
    def sizes(self):
        return {"x": len(self.x), "z": len(self.z), "p": len(self.p), "u": len(self.u),
                "outputs": len(self.outputs)}

    def __repr__(self):
        s = self.sizes
        return (f"<FlatDAE {s['x']} states, {s['z']} algebraic, {s['p']} free parameters, "
                f"{s['u']} inputs, {s['outputs']} named variables>")

    def unit(self, name):
        """SI unit of a named variable."""
        try:
            return self.info[name].unit
        except KeyError:
            raise KeyError(self._unknown(name)) from None

    def _unknown(self, name):
        import difflib
        close = difflib.get_close_matches(name, list(self.outputs), n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        return f"no variable named '{name}' in the model{hint}"

    def select(self, patterns):
        """Names of variables matching glob patterns (``'throw*.phi'``) or exact names."""
        if patterns is None:
            return list(self.outputs)
        names = []
        for pat in [patterns] if isinstance(patterns, str) else patterns:
            if pat in self.outputs:
                hits = [pat]
            else:
                # brackets index vector elements here; they are not character classes
                hits = fnmatch.filter(self.outputs, pat.replace("[", "[[]"))
                if not hits:
                    raise KeyError(self._unknown(pat))
            names.extend(h for h in hits if h not in names)
        return names

    # ------------------------------------------------------------- vectors
    def _vec(self, names, overrides, what):
        v = np.array([self.info[n].start for n in names], dtype=float)
        if overrides is None:
            return v
        if isinstance(overrides, dict):
            index = {n: i for i, n in enumerate(names)}
            for k, val in overrides.items():
                if k not in index:
                    raise KeyError(f"{what}: '{k}' is not one of the model's {what}")
                v[index[k]] = val
            return v
        arr = np.asarray(overrides, dtype=float).ravel()
        if arr.size != len(names):
            raise ValueError(f"{what}: expected {len(names)} values, got {arr.size}")
        return arr

    def x0(self, overrides=None):
        return self._vec(self.x_names, overrides, "states")

    def z0(self, overrides=None):
        return self._vec(self.z_names, overrides, "algebraic variables")

    def p0(self, overrides=None):
        return self._vec(self.p_names, overrides, "free parameters")

    def u0(self, overrides=None):
        return self._vec(self.u_names, overrides, "inputs")

    def nominal(self, names):
        return np.array([self.info[n].nominal for n in names], dtype=float)

    # ----------------------------------------------------------- functions
    def symbols(self):
        return (self.time, _vc(self.x), _vc(self.z), _vc(self.p), _vc(self.u))

    def function(self):
        """CasADi Function (t, x, z, p, u) -> (ode, alg)."""
        t, x, z, p, u = self.symbols()
        return ca.Function("dae", [t, x, z, p, u], [_vc(self.ode), _vc(self.alg)],
                           ["t", "x", "z", "p", "u"], ["ode", "alg"])

    def output_function(self, names, cse=False):
        """CasADi Function (t, x, z, p, u) -> the named variables, stacked.

        ``cse``: merge repeated subexpressions first (``casadi.cse``; the values agree to
        round-off).  The transient's per-degree trace (437 outputs of the six-cylinder
        engine) shrinks from 80,781 to 28,062 instructions, 0.38 -> 0.17 s per cycle of 721
        points: without it the trace cost about as much as the integration itself."""
        t, x, z, p, u = self.symbols()
        missing = [n for n in names if n not in self.outputs]
        if missing:
            raise KeyError(self._unknown(missing[0]))
        y = _vc([self.outputs[n] for n in names])
        if cse and isinstance(y, ca.SX):
            y = ca.cse(y)
        return ca.Function("outputs", [t, x, z, p, u], [y], ["t", "x", "z", "p", "u"], ["y"])

    def expression(self, name):
        """The symbolic expression of a named variable, in (t, x, z, p, u)."""
        if name not in self.outputs:
            raise KeyError(self._unknown(name))
        return self.outputs[name]

    # -------------------------------------------------------- linearisation
    def linearize(self, x=None, z=None, p=None, u=None, t=0.0):
        """State matrix A of the ODE obtained by eliminating z (index 1).

        A = f_x - f_z g_z^{-1} g_x at the given point.
        """
        ts, xs, zs, ps, us = self.symbols()
        f = _vc(self.ode)
        g = _vc(self.alg)
        jac = ca.Function("linearisation", [ts, xs, zs, ps, us],
                          [ca.jacobian(f, xs), ca.jacobian(f, zs), ca.jacobian(g, xs),
                           ca.jacobian(g, zs)])
        args = (t, self.x0(x), self.z0(z), self.p0(p), self.u0(u))
        fx, fz, gx, gz = (np.array(m) for m in jac(*args))
        if gz.size:
            return fx - fz @ np.linalg.solve(gz, gx)
        return fx

    def check_index1(self, x=None, z=None, p=None, u=None, t=0.0):
        """Raise ModelError if dg/dz is singular at the point (the DAE is not index 1)."""
        if not self.z:
            return
        ts, xs, zs, ps, us = self.symbols()
        gz = ca.Function("g_z", [ts, xs, zs, ps, us],
                         [ca.jacobian(_vc(self.alg), zs)])
        m = np.array(gz(t, self.x0(x), self.z0(z), self.p0(p), self.u0(u)))
        rank = np.linalg.matrix_rank(m)
        if rank < m.shape[0]:
            raise ModelError(f"dg/dz is singular (rank {rank} of {m.shape[0]}): "
                             "the DAE is not of index 1 at this point")
