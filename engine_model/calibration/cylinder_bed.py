"""A test-bed point evaluated as one cylinder between its measured manifold states, periodic
over one cycle, with exact derivatives with respect to the constants being fitted.

This is how combustion and heat transfer are calibrated on a test bed (paper, section
"Experimental validation": the constants were estimated from steady-state runs): the cylinder
of :func:`engine_model.engine.test_bed.single_cylinder` runs at the point's speed and fuel
with the measured boost pressure and temperature upstream of its inlet valve and the
measured exhaust-manifold pressure and temperature downstream of its exhaust valve.

The cycle-periodic state x* solves ``r(x, theta) = M(x, theta) - x = 0`` on the periodic
states (gas, turbulence and wall temperatures; the accumulators start at zero), M the cycle
map.  Newton shooting finds it with the cycle map's Jacobian from IDAS forward
sensitivities; at x* the implicit function theorem gives

    dx*/dtheta = -(M_x - I)^-1 M_theta,

and every output y(x*, theta) of the periodic cycle (the pressure trace and what follows
from it) gets ``dy/dtheta = y_x dx*/dtheta + y_theta`` from the same sensitivity run.  One
flattened DAE serves every point: the speed, the fuel and the four boundary states are free
parameters of it, so the compiled code (:mod:`engine_model.core.compiled`) is built once.

Outputs (SI; angles in rad from the cylinder's firing TDC): ``p_max`` and ``p_max_angle``
(parabola through the highest sample and its neighbours), ``imep`` (net, over 720 deg),
``air_flow`` (net mass through the inlet valve, as an engine of :data:`CYLINDERS` cylinders),
``fmep`` (Chen-Flynn, paper Eq. 30, from this cycle's p_max) and ``brake_torque``
((imep - fmep) V_d / (4 pi) per cylinder, times the cylinders), and the pressure at given
angles (a measured trace's).
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from engine_model.calibration import names as cnames
from engine_model.calibration.shooting import (
    PointFailure,
    closed_cycle_work,
    cycle_integrator,
    newton_periodic,
    parabola_peak,
    pressure_at,
    start_vector,
    state_derivative,
    total_derivative,
)
from engine_model.core.flatten import flatten
from engine_model.crank import kinematics as kin
from engine_model.engine.test_bed import single_cylinder
from engine_model.friction import chen_flynn
from engine_model.parameters.errors import ConfigError, did_you_mean

CYLINDERS = 6
#: the test bed's parameters that every point sets: (DAE path, test-bed quantity)
BOUNDARY = (("dyno.w", "speed"), ("inj.mass", "fuel_per_cycle"),
            ("inlet.p", "boost_pressure"), ("inlet.T", "boost_temperature"),
            ("exhaust.p", "exhaust_pressure"), ("exhaust.T", "exhaust_temperature"))
#: the mean-friction constants: not part of the cylinder's DAE, they enter through Eq. 30
FRICTION = {"friction.chen_flynn.alpha": "alpha", "friction.chen_flynn.beta": "beta",
            "friction.chen_flynn.gamma": "gamma"}
#: the cylinder's constants of the default groups: free symbols of every test bed's DAE whether
#: fitted or not (those not fitted get their values as inputs), so that one compiled library
#: serves every choice of fitted constants among them
ALWAYS_FREE = ("combustion.K", "combustion.K_prime", "combustion.act0", "heat_transfer.a")
#: outputs a point evaluation gives (the names of the test-bed quantities)
OUTPUTS = ("p_max", "p_max_angle", "imep", "air_flow", "fmep", "brake_torque")
#: the crank angle at t = 0 (rad from firing TDC): mid compression, valves shut, before
#: injection (the test bed's quiet start)
PHI_START = -math.pi / 2


@dataclass
class PointEvaluation:
    """The periodic cycle of one point: outputs (SI) and d output / d theta (per fitted name)."""

    outputs: dict
    jacobian: dict
    trace_angle: np.ndarray  # rad from firing TDC, the cycle's samples
    trace_pressure: np.ndarray  # Pa
    trace_pressure_jacobian: np.ndarray  # (samples, fitted)
    x_periodic: np.ndarray  # scaled periodic state (a warm start for the next evaluation)
    newton_iterations: int
    residual: float
    wall_time: float
    extra: dict = field(default_factory=dict)


def _test_bed_paths(model, name):
    """DAE paths of the test bed's parameters that are the parameter-set entry ``name``.

    Components declare a parameter-set entry ``a.b`` as their own parameter ``a_b``; the
    injector's start of injection is ``inj.injection_start``, the preparation constant
    ``cyl.combustion_K``.  A name shared by several components (a valve constant) is tied."""
    local = name.replace(".", "_")
    return [f"{c.path}.{local}" for c in model.components() if local in c.parameters]


class CylinderTestBed:
    """One flattened, compiled single-cylinder DAE for every point; :meth:`evaluate` a point.

    ``fitted``: parameter-set names (``combustion.K``, ``heat_transfer.a``,
    ``friction.chen_flynn.alpha``, ...); the cylinder's constants become free symbols of the
    DAE, the Chen-Flynn constants enter Eq. 30.  ``points_per_cycle``: samples of the periodic
    cycle (1440: 0.5 deg CA; the peak is interpolated between them).
    """

    outputs = OUTPUTS
    mode = "cylinder"

    def __init__(self, params, fitted, *, points_per_cycle=1440, rtol=1e-8, atol=1e-10,
                 compiled="auto", newton_tol=1e-7, max_newton=12, warmup_cycles=4):
        self.params = params
        self.fitted = list(fitted)
        self.rtol, self.atol, self.compiled = rtol, atol, compiled
        self.newton_tol, self.max_newton, self.warmup_cycles = newton_tol, max_newton, warmup_cycles
        self.N = int(points_per_cycle)
        model = single_cylinder(1180.0, 1.4e-4, params=params, phi_start=PHI_START)
        self.dae_paths = {}
        unknown = []
        for name in self.fitted:
            if name in FRICTION:
                continue
            paths = _test_bed_paths(model, name)
            if not paths:
                unknown.append(name)
            self.dae_paths[name] = paths
        if unknown:
            known = sorted({f"{n}" for n in FRICTION} | {"combustion.K", "combustion.K_prime",
                                                         "combustion.act0", "heat_transfer.a"})
            raise ConfigError([f"calibration: parameter '{n}' is not a constant of the test-bed "
                               f"cylinder or of Eq. 30" + (f" ({did_you_mean(n, known)})" if did_you_mean(n, known) else "") for n in unknown])
        self.held_paths = {n: _test_bed_paths(model, n) for n in ALWAYS_FREE
                           if n not in self.dae_paths}
        free = ([p for p, _ in BOUNDARY] + [p for ps in self.dae_paths.values() for p in ps]
                + [p for ps in self.held_paths.values() for p in ps])
        self.dae = dae = flatten(model, free=free)
        self.periodic = [i for i, n in enumerate(dae.x_names) if not dae.info[n].accumulator]
        self.acc = [i for i, n in enumerate(dae.x_names) if dae.info[n].accumulator]
        v = params.value
        self.bore, self.r = v("geometry.bore"), v("geometry.crank_radius")
        self.rod, self.cr = v("geometry.rod_length"), v("geometry.compression_ratio")
        self.V_d = kin.swept_volume(self.bore, self.r)
        self.xn, self.zn = dae.nominal(dae.x_names), dae.nominal(dae.z_names)
        # an integrator's grid is fixed and the period follows the speed: one integrator per
        # distinct period (cheap: the compiled residual is loaded once per process)
        self._by_period = {}

    # ------------------------------------------------------------------ functions
    def _cycle_functions(self, period):
        key = round(period, 12)
        if key in self._by_period:
            return self._by_period[key]
        dae, N = self.dae, self.N
        xn, zn = self.xn, self.zn
        F, grid = cycle_integrator(dae, period, N, rtol=self.rtol, atol=self.atol,
                                   compiled=self.compiled)
        xp, x0 = start_vector(dae, self.periodic, xn)
        th = ca.MX.sym("theta", len(self.dae_paths))
        # the point's boundary values, then the values of the held (not fitted) constants
        pb = ca.MX.sym("boundary", len(BOUNDARY) + len(self.held_paths))
        # the DAE's free parameters in its own order: boundary values, then the fitted paths
        # (a name with several paths gets one symbol for all of them: the constants are tied)
        by_path = {p: pb[k] for k, (p, _) in enumerate(BOUNDARY)}
        for j, paths in enumerate(self.dae_paths.values()):
            for p in paths:
                by_path[p] = th[j]
        for j, paths in enumerate(self.held_paths.values()):
            for p in paths:
                by_path[p] = pb[len(BOUNDARY) + j]
        pvec = ca.vertcat(*[by_path[n] for n in dae.p_names])
        out = F(x0=x0, z0=dae.z0() / zn, p=pvec, u=ca.DM(0, N))
        xf = out["xf"]
        X = xf * ca.DM(xn)
        Z = out["zf"] * ca.DM(zn)
        t = ca.DM(grid[1:]).T
        fout = dae.output_function(["cyl.p", "cyl.V"]).map(N)
        Y = fout(t, X, Z, ca.repmat(pvec, 1, N), ca.DM(0, N))
        p_trace = Y[0, :].T
        V_trace = Y[1, :].T
        end = xf[:, -1]
        r = ca.vertcat(*[end[i] - x0[i] for i in self.periodic])
        acc_end = ca.vertcat(*[X[i, -1] for i in self.acc]) if self.acc else ca.MX(0, 1)
        outs = ca.vertcat(r, p_trace, acc_end)
        wrt = ca.vertcat(xp, th)
        plain = ca.Function("cycle", [xp, th, pb], [r, p_trace, V_trace, acc_end])
        with_jac = ca.Function("cycle_jac", [xp, th, pb],
                               [r, p_trace, V_trace, acc_end, ca.jacobian(outs, wrt)])
        self._by_period[key] = (plain, with_jac)
        return plain, with_jac

    # ------------------------------------------------------------------ evaluation
    def boundary_values(self, point):
        """The point's speed, fuel and boundary states (SI) in :data:`BOUNDARY` order."""
        vals, missing = [], []
        for _, q in BOUNDARY:
            if q == "fuel_per_cycle":
                val = point.fuel_per_cycle(CYLINDERS)
            else:
                val = point.values.get(q)
            if val is None or not math.isfinite(val):
                missing.append(q)
            vals.append(val)
        if missing:
            raise ConfigError([(f"point '{point.name}' (row {point.row}): the cylinder-mode "
                                f"evaluation needs {', '.join(missing)} (the cylinder's "
                                "boundaries), not measured")])
        return np.array(vals, dtype=float)

    def theta_of(self, values: dict):
        """(DAE constants, friction constants) from values by fitted name (SI), defaulting to
        the parameter set's."""
        v = self.params.value
        th = np.array([values.get(n, cnames.value(self.params, n)) for n in self.dae_paths],
                      dtype=float)
        fr = {short: values.get(n, v(n)) for n, short in FRICTION.items()}
        return th, fr

    def start_state(self):
        """Scaled periodic states of the test bed's start."""
        return (self.dae.x0() / self.xn)[self.periodic]

    def evaluate(self, point, values=None, *, start=None, log=None):
        """The periodic cycle of ``point`` with the fitted constants at ``values`` (SI, by
        name; the parameter set's where absent); raises :class:`PointFailure`."""
        started = _time.perf_counter()
        values = values or {}
        th, fr = self.theta_of(values)
        pb = np.concatenate([self.boundary_values(point),
                             [self.params.value(n) for n in self.held_paths]])
        speed = pb[0]
        period = 4.0 * math.pi / speed
        xs = self.start_state() if start is None else np.array(start, dtype=float)
        plain, with_jac = self._cycle_functions(period)
        try:
            if start is None:
                # plain cycles first: Newton starts near the periodic orbit
                for _ in range(self.warmup_cycles):
                    r = np.array(plain(xs, th, pb)[0]).ravel()
                    xs = xs + r
            xs, res, it, history = newton_periodic(plain, with_jac, xs, (th, pb),
                                                   len(self.periodic), tol=self.newton_tol,
                                                   max_iter=self.max_newton, name=point.name,
                                                   log=log)
        except RuntimeError as err:
            if isinstance(err, PointFailure):
                raise
            raise PointFailure(f"point '{point.name}': cycle integration failed "
                               f"({str(err).strip().splitlines()[-1][:160]})") from err
        return self._outputs(point, res, xs, th, fr, pb, period, it, history[-1],
                             started)

    def _outputs(self, point, res, xs, th, fr, pb, period, it, residual, started):
        n, N = len(self.periodic), self.N
        names = self.fitted
        p = np.array(res[1]).ravel()
        V = np.array(res[2]).ravel()
        acc_end = np.array(res[3]).ravel()
        J = np.array(res[4])
        # implicit function theorem: dx*/dtheta = -(M_x - I)^-1 M_theta, with J's first rows
        # dr/d(x, theta) = (M_x - I, M_theta)
        dx = state_derivative(J, n)
        dp_dth = total_derivative(J, slice(n, n + N), n, dx)
        dacc_dth = total_derivative(J, slice(n + N, None), n, dx)
        # full Jacobian columns in fitted order (friction names: zero for the cylinder)
        col = {name: j for j, name in enumerate(self.dae_paths)}

        def full(rows):
            out = np.zeros((rows.shape[0], len(names)))
            for k, name in enumerate(names):
                if name in col:
                    out[:, k] = rows[:, col[name]]
            return out

        dp = full(dp_dth)
        dacc = full(dacc_dth) if len(self.acc) else np.zeros((0, len(names)))
        speed = pb[0]
        dphi = 4.0 * math.pi / N
        angle = PHI_START + speed * period * np.arange(1, N + 1) / N
        # peak: the parabola through the highest sample and its neighbours
        i, delta, p_max, dp_max, ddelta = parabola_peak(p, dp)
        ang = angle[i] + delta * dphi
        ang = (ang + math.pi) % (4.0 * math.pi) - math.pi
        dang = ddelta * dphi
        # net indicated work over the closed periodic cycle (trapezoid in V, wrapping)
        W, dW = closed_cycle_work(p, V, dp)
        imep, dimep = W / self.V_d, dW / self.V_d
        k_in = [self.dae.x_names[i] for i in self.acc].index("inlet.mass_out")
        m_air = acc_end[k_in]
        air = CYLINDERS * m_air / period
        dair = CYLINDERS * dacc[k_in] / period
        u_mean = chen_flynn.mean_piston_speed(speed, 2.0 * self.r)
        fmep = chen_flynn.chen_flynn_fmep(p_max, u_mean, fr["alpha"], fr["beta"], fr["gamma"])
        dfmep = fr["beta"] * dp_max
        for k, name in enumerate(names):
            if name in FRICTION:
                dfmep[k] += {"alpha": 1.0, "beta": p_max, "gamma": u_mean}[FRICTION[name]]
        torque_per_pa = CYLINDERS * self.V_d / (4.0 * math.pi)
        torque = (imep - fmep) * torque_per_pa
        dtorque = (dimep - dfmep) * torque_per_pa
        outputs = {"p_max": float(p_max), "p_max_angle": float(ang), "imep": imep,
                   "air_flow": float(air), "fmep": float(fmep), "brake_torque": float(torque)}
        jac = {"p_max": dp_max, "p_max_angle": dang, "imep": dimep, "air_flow": dair,
               "fmep": dfmep, "brake_torque": dtorque}
        # the samples in crank angle from firing TDC, (-pi, 3 pi], in order
        rel = (angle + math.pi) % (4.0 * math.pi) - math.pi
        order = np.argsort(rel)
        return PointEvaluation(outputs, {k: np.asarray(v, dtype=float) for k, v in jac.items()},
                               rel[order], p[order], dp[order], xs, it, residual,
                               _time.perf_counter() - started)

    def pressure_at(self, evaluation: PointEvaluation, angles):
        """The cycle's pressure at ``angles`` (rad from firing TDC, within the cycle) and its
        Jacobian (linear interpolation between samples)."""
        return pressure_at(evaluation, angles)


__all__ = [
    "BOUNDARY",
    "FRICTION",
    "OUTPUTS",
    "CylinderTestBed",
    "PointEvaluation",
    "PointFailure",
]
