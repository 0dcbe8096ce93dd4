"""Flattening: a tree of components becomes one semi-explicit index-1 DAE.

Steps, in order:

1. make one CasADi SX symbol per scalar variable, named by its path;
2. collect every component's equations (derivatives, definitions, residuals);
3. turn connections into equations: potentials equal, flows summing to zero,
   stream values bound pairwise (``X_in`` of one side is ``X`` of the other),
   signals copied from their output; unconnected flows are zero;
4. causalise: a residual in which exactly one unknown is still undetermined,
   and which is affine in it with a constant coefficient, becomes an explicit
   definition of that unknown (this is how connection equations and aliases
   vanish), unless that would close a loop of definitions;
5. check the balance: each state has one derivative, each unknown at most one
   definition, and the remaining residuals match the remaining unknowns one to
   one (maximum bipartite matching), naming the component and the variable at
   fault otherwise;
6. substitute the definitions, in dependency order, into everything.

What is left is ``x' = f(t, x, z, p, u)``, ``0 = g(t, x, z, p, u)`` with as few
algebraic variables ``z`` as the model allows, plus every named variable as an
output expression.
"""
from __future__ import annotations

import dataclasses
from collections import defaultdict
from dataclasses import dataclass
from types import SimpleNamespace

import casadi as ca
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import maximum_bipartite_matching

from engine_model.core.component import Component, ModelError, System
from engine_model.core.connectors import RealInput


@dataclass
class VarInfo:
    """What the flattener knows about one scalar variable."""

    name: str
    kind: str  # "state" | "unknown" | "input" | "parameter"
    unit: str
    owner: str  # path of the declaring component
    start: float = 0.0
    nominal: float = 1.0
    meaning: str = ""
    role: str = ""  # connector role for port variables
    accumulator: bool = False


@dataclass
class Equation:
    kind: str  # "der" | "define" | "residual"
    owner: str
    target: str | None  # variable name for der/define
    expr: ca.SX
    label: str = ""


def _as_sx(expr):
    """An SX column from a scalar, an SX, or a list of either."""
    if isinstance(expr, (list, tuple)):
        return ca.vertcat(*[ca.SX(e) for e in expr]) if expr else ca.SX(0, 1)
    return ca.SX(expr)


class EquationBuilder:
    """Collects one component's equations; handed to ``Component.equations``."""

    def __init__(self, flattener: "Flattener", owner: Component):
        self._f = flattener
        self._owner = owner

    def _names(self, sym, what):
        sym = ca.SX(sym)
        names = []
        for i in range(sym.numel()):
            e = sym[i]
            if not e.is_symbolic():
                raise ModelError(
                    f"component '{self._owner.path}': {what} needs a variable, got {e}")
            names.append(e.name())
        return names

    def _exprs(self, expr, n, what, names):
        expr = _as_sx(expr)
        if expr.numel() == 1 and n > 1:
            expr = ca.repmat(expr, n, 1)
        if expr.numel() != n:
            raise ModelError(
                f"component '{self._owner.path}': {what} of {names} has {expr.numel()} "
                f"elements, needs {n}")
        return [expr[i] for i in range(n)]

    def der(self, state, rhs, label=""):
        """d(state)/dt = rhs."""
        names = self._names(state, "der()")
        for nm, ex in zip(names, self._exprs(rhs, len(names), "der()", names)):
            info = self._f.info.get(nm)
            if info is None or info.kind != "state":
                raise ModelError(
                    f"component '{self._owner.path}': der() of '{nm}', which is not a state")
            self._f.equations.append(Equation("der", self._owner.path, nm, ex, label))

    def define(self, var, expr, label=""):
        """var = expr, explicitly; substituted away by the flattener."""
        names = self._names(var, "define()")
        for nm, ex in zip(names, self._exprs(expr, len(names), "define()", names)):
            info = self._f.info.get(nm)
            if info is None or info.kind != "unknown":
                kind = info.kind if info else "not a variable"
                raise ModelError(
                    f"component '{self._owner.path}': define() of '{nm}', which is a {kind}; "
                    "only unknowns (variables and port variables) can be defined")
            self._f.equations.append(Equation("define", self._owner.path, nm, ex, label))

    def residual(self, expr, label=""):
        """0 = expr: a genuinely implicit equation."""
        expr = _as_sx(expr)
        for i in range(expr.numel()):
            lab = label if expr.numel() == 1 else f"{label}[{i}]"
            self._f.equations.append(Equation("residual", self._owner.path, None, expr[i], lab))


class Flattener:
    """Turns a root :class:`System` into a :class:`FlatDAE`."""

    def __init__(self, root: System, free=(), values=None):
        self.root = root
        self.free = set(free)
        self.values = dict(values or {})
        self.info: dict[str, VarInfo] = {}
        self.sym: dict[str, ca.SX] = {}
        self.equations: list[Equation] = []
        self.time = ca.SX.sym("time")
        self.info["time"] = VarInfo("time", "time", "s", "", 0.0, 1.0, "simulation time")
        self.sym["time"] = self.time
        self.param_meta = {}

    # ------------------------------------------------------------- symbols
    def _new(self, name, kind, unit, owner, start=0.0, nominal=1.0, meaning="", role="",
             size=1, accumulator=False):
        names = [name] if size == 1 else [f"{name}[{i}]" for i in range(size)]
        syms = []
        for i, nm in enumerate(names):
            if nm in self.info:
                raise ModelError(f"variable '{nm}' is declared twice (component '{owner}')")
            st = start[i] if isinstance(start, (list, tuple, np.ndarray)) else start
            s = ca.SX.sym(nm)
            self.info[nm] = VarInfo(nm, kind, unit, owner, float(st), float(nominal),
                                    meaning, role, accumulator)
            self.sym[nm] = s
            syms.append(s)
        return syms[0] if size == 1 else ca.vertcat(*syms)

    def _prefix(self, comp):
        return f"{comp.path}." if comp.path else ""

    def _namespace(self, comp: Component):
        pre = self._prefix(comp)
        ns = SimpleNamespace(time=self.time)
        for pname, par in comp.parameters.items():
            full = pre + pname
            # names are given at declaration, before the component knows its parents
            par = dataclasses.replace(par, name=full)
            self.param_meta[full] = par
            if full in self.values:
                par = par.with_value(self.values.pop(full))
                comp.parameters[pname] = par
                self.param_meta[full] = par
            if full in self.free:
                self.free.discard(full)
                val = self._new(full, "parameter", par.unit, comp.path, par.value,
                                abs(par.value) or 1.0, par.meaning)
            else:
                v = par.value
                val = ca.DM(v) if isinstance(v, (tuple, list)) else float(v)
            setattr(ns, pname, val)
        for d in comp.declarations.values():
            kind = {"variable": "unknown"}.get(d.kind, d.kind)
            setattr(ns, d.name, self._new(pre + d.name, kind, d.unit, comp.path, d.start,
                                          d.nominal, d.meaning, size=d.size,
                                          accumulator=d.accumulator))
        for pname, port in comp.ports.items():
            if port.owner is not comp:  # exposed inner port: symbols live with its owner
                continue
            pns = SimpleNamespace()
            for v in port.variables:
                full = f"{pre}{pname}.{v.name}"
                setattr(pns, v.name, self._new(full, "unknown", v.unit, comp.path, 0.0,
                                               v.nominal, v.meaning, v.role, v.size))
                if v.role == "stream":
                    setattr(pns, v.name + "_in",
                            self._new(full + "_in", "unknown", v.unit, comp.path, 0.0,
                                      v.nominal, "inflowing " + v.meaning, "stream_in",
                                      v.size))
            setattr(ns, pname, pns)
            self._port_ns[id(port)] = pns
        return ns

    # ---------------------------------------------------------- connections
    def _connections(self):
        parent = {}

        def find(p):
            while parent[id(p)][0] is not p:
                p = parent[id(p)][0]
            return p

        ports = {}
        for comp in self.root.components():
            for port in comp.ports.values():
                if port.owner is comp:
                    ports[id(port)] = port
                    parent[id(port)] = (port,)
        for comp in self.root.components():
            if isinstance(comp, System):
                for a, b in comp.connections:
                    for p in (a, b):
                        if id(p) not in ports:
                            raise ModelError(
                                f"system '{comp.path or comp.name}': port {p.path} is not "
                                "part of the model (add its component first)")
                    ra, rb = find(a), find(b)
                    if ra is not rb:
                        parent[id(ra)] = (rb,)
        sets = defaultdict(list)
        for pid, port in ports.items():
            sets[id(find(port))].append(port)

        for members in sets.values():
            first = members[0]
            label = "connect(" + ", ".join(p.path for p in members) + ")"
            owner = first.owner.path
            nss = [self._port_ns[id(p)] for p in members]
            for v in first.variables:
                vals = [getattr(ns, v.name) for ns in nss]
                if v.role == "potential":
                    for other in vals[1:]:
                        self._residual(owner, vals[0] - other, label + f" {v.name}")
                elif v.role == "flow":
                    # an open port passes no flow (Modelica's convention)
                    self._residual(owner, sum(vals[1:], vals[0]),
                                   label + f" sum {v.name}" if len(members) > 1
                                   else f"unconnected {first.path}.{v.name} = 0")
                elif v.role == "stream":
                    ins = [getattr(ns, v.name + "_in") for ns in nss]
                    if len(members) == 1:
                        # nothing flows through an open port; inStream is its own outflow
                        self._residual(owner, ins[0] - vals[0], label + f" {v.name}_in")
                    elif len(members) == 2:
                        self._residual(owner, ins[0] - vals[1], label + f" {v.name}_in")
                        self._residual(owner, ins[1] - vals[0], label + f" {v.name}_in")
                    else:
                        raise ModelError(
                            f"{label}: {len(members)} gas ports meet at one node; join three "
                            "or more gas ports inside a volume")
                elif v.role == "signal":
                    outs = [p for p in members if getattr(p, "direction", "") == "output"]
                    if len(outs) != 1 and len(members) > 1 or len(outs) > 1:
                        raise ModelError(
                            f"{label}: a signal connection needs exactly one output, has "
                            f"{len(outs)}")
                    if not outs:
                        if isinstance(first, RealInput):
                            raise ModelError(
                                f"signal input {first.path} is not connected to any output")
                    src = getattr(self._port_ns[id(outs[0])], v.name)
                    for p, val in zip(members, vals):
                        if p is not outs[0]:
                            self._residual(owner, val - src, label)

    def _residual(self, owner, expr, label):
        expr = ca.SX(expr)
        for i in range(expr.numel()):
            self.equations.append(Equation("residual", owner, None, expr[i],
                                           label if expr.numel() == 1 else f"{label}[{i}]"))

    # ------------------------------------------------------------------ run
    def flatten(self):
        from engine_model.core.dae import FlatDAE

        self._port_ns = {}
        for comp in self.root.components():
            ns = self._namespace(comp)
            comp.equations(ns, EquationBuilder(self, comp))
        unused = sorted(self.free) + sorted(self.values)
        if unused:
            known = ", ".join(sorted(self.param_meta)[:12])
            raise ModelError(f"no parameter named {', '.join(unused)} in the model "
                             f"(parameters include: {known}, ...)")
        self._connections()
        defs, ders, residuals = self._sort_equations()
        defs, residuals = self._causalise(defs, residuals)
        resolved = self._resolve(defs)
        return self._assemble(FlatDAE, defs, ders, residuals, resolved)

    def _sort_equations(self):
        defs, ders, residuals = {}, {}, []
        for e in self.equations:
            if e.kind == "der":
                if e.target in ders:
                    raise ModelError(
                        f"component '{e.owner}': state '{e.target}' has two derivative "
                        "equations (surplus equation)")
                ders[e.target] = e
            elif e.kind == "define":
                if e.target in defs:
                    first = defs[e.target]
                    raise ModelError(
                        f"component '{e.owner}': variable '{e.target}' is defined twice "
                        f"(also by component '{first.owner}'): surplus equation")
                defs[e.target] = e
            else:
                residuals.append(e)
        for nm, info in self.info.items():
            if info.kind == "state" and nm not in ders:
                raise ModelError(
                    f"component '{info.owner}': state '{nm}' has no derivative equation "
                    "(missing equation)")
        return defs, ders, residuals

    def _names_in(self, expr):
        return [s.name() for s in ca.symvar(expr)]

    def _causalise(self, defs, residuals):
        """Turn residuals that are explicit in their single open unknown into definitions."""
        deps = {nm: {d for d in self._names_in(e.expr) if self.info[d].kind == "unknown"}
                for nm, e in defs.items()}

        def reaches(start_names, target):
            seen, stack = set(), list(start_names)
            while stack:
                n = stack.pop()
                if n == target:
                    return True
                if n in seen:
                    continue
                seen.add(n)
                stack.extend(deps.get(n, ()))
            return False

        open_res = list(residuals)
        progress = True
        while progress:
            progress = False
            still = []
            for r in open_res:
                unknowns = [n for n in self._names_in(r.expr) if self.info[n].kind == "unknown"]
                undetermined = [n for n in unknowns if n not in defs]
                if len(undetermined) == 1:
                    v = undetermined[0]
                    sv = self.sym[v]
                    coef = ca.jacobian(r.expr, sv)
                    others = [n for n in unknowns if n != v]
                    if (coef.is_constant() and float(coef) != 0.0
                            and not reaches(others, v)):
                        rest = ca.substitute(r.expr, sv, ca.SX(0))
                        expr = -rest / float(coef)
                        defs[v] = Equation("define", r.owner, v, expr, r.label)
                        deps[v] = set(others)
                        progress = True
                        continue
                still.append(r)
            open_res = still
        return defs, open_res

    def _resolve(self, defs):
        """Substitute definitions into one another in dependency order (by levels)."""
        deps = {nm: [d for d in self._names_in(e.expr) if d in defs] for nm, e in defs.items()}
        level = {}
        visiting = set()

        def depth(n, trail):
            if n in level:
                return level[n]
            if n in visiting:
                loop = trail[trail.index(n):] + [n]
                owners = sorted({defs[m].owner for m in loop})
                raise ModelError("algebraic loop among explicit definitions: "
                                 + " -> ".join(loop) + f" (components {', '.join(owners)})")
            visiting.add(n)
            lv = 1 + max((depth(d, trail + [n]) for d in deps[n]), default=-1)
            visiting.discard(n)
            level[n] = lv
            return lv

        import sys
        sys.setrecursionlimit(max(10000, sys.getrecursionlimit()))
        for n in defs:
            depth(n, [])
        by_level = defaultdict(list)
        for n, lv in level.items():
            by_level[lv].append(n)
        resolved_names, resolved_vals = [], []
        resolved = {}
        for lv in sorted(by_level):
            names = by_level[lv]
            exprs = [defs[n].expr for n in names]
            if resolved_names:
                syms = [self.sym[n] for n in resolved_names]
                out = ca.substitute(exprs, syms, resolved_vals)
            else:
                out = exprs
            for n, e in zip(names, out):
                resolved[n] = e
            resolved_names.extend(names)
            resolved_vals.extend(out)
        self._resolved_lists = (resolved_names, resolved_vals)
        return resolved

    def _subst(self, exprs):
        names, vals = self._resolved_lists
        if not names or not exprs:
            return list(exprs)
        return ca.substitute(list(exprs), [self.sym[n] for n in names], vals)

    def _assemble(self, FlatDAE, defs, ders, residuals, resolved):
        states = [n for n, i in self.info.items() if i.kind == "state"]
        algebraic = [n for n, i in self.info.items() if i.kind == "unknown" and n not in defs]
        params = [n for n, i in self.info.items() if i.kind == "parameter"]
        inputs = [n for n, i in self.info.items() if i.kind == "input"]

        res_exprs = self._subst([r.expr for r in residuals])
        self._check_balance(algebraic, residuals, res_exprs)

        ode = self._subst([ders[n].expr for n in states])
        outputs = {}
        for n, info in self.info.items():
            if info.kind in ("state", "input", "parameter", "time"):
                outputs[n] = self.sym[n]
            elif n in resolved:
                outputs[n] = resolved[n]
            else:
                outputs[n] = self.sym[n]
        return FlatDAE(
            time=self.time,
            x=[self.sym[n] for n in states], x_names=states,
            z=[self.sym[n] for n in algebraic], z_names=algebraic,
            p=[self.sym[n] for n in params], p_names=params,
            u=[self.sym[n] for n in inputs], u_names=inputs,
            ode=ode, alg=res_exprs, alg_labels=[f"{r.owner}: {r.label}" for r in residuals],
            outputs=outputs, info=self.info, parameters=self.param_meta,
        )

    def _check_balance(self, algebraic, residuals, res_exprs):
        zi = {n: k for k, n in enumerate(algebraic)}
        rows, cols = [], []
        for i, e in enumerate(res_exprs):
            for n in self._names_in(e):
                if n in zi:
                    rows.append(i)
                    cols.append(zi[n])
        nr, nz = len(residuals), len(algebraic)
        problems = []
        incident = defaultdict(set)
        for r_, c_ in zip(rows, cols):
            incident[r_].add(c_)
        for i, e in enumerate(res_exprs):
            if i not in incident:
                r = residuals[i]
                problems.append(
                    f"component '{r.owner}': equation '{r.label or r.expr}' involves no "
                    "undetermined variable (surplus equation)")
        if nr and nz:
            m = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(nr, nz))
            match = maximum_bipartite_matching(m, perm_type="column")  # row -> col
            matched_cols = {c for c in match if c >= 0}
            for i, c in enumerate(match):
                r = residuals[i]
                if c < 0 and i in incident:
                    vs = sorted(algebraic[k] for k in incident[i])
                    problems.append(
                        f"component '{r.owner}': equation '{r.label or r.expr}' is surplus: "
                        f"it over-determines {', '.join(vs)}")
            unmatched = [algebraic[j] for j in range(nz) if j not in matched_cols]
        else:
            unmatched = list(algebraic)
        for v in unmatched:
            problems.append(f"component '{self.info[v].owner}': variable '{v}' has no "
                            "equation determining it (missing equation)")
        if problems:
            raise ModelError(
                f"model is not balanced ({nz} undetermined variables, {nr} implicit "
                "equations):\n  " + "\n  ".join(problems))


def flatten(root: System, free=(), values=None):
    """Flatten ``root`` into a :class:`~engine_model.core.dae.FlatDAE`.

    ``free`` names parameters (by path) that stay symbolic, for calibration and
    sensitivities; all others become numbers.  ``values`` overrides parameter
    values by path before flattening.
    """
    return Flattener(root, free, values).flatten()
