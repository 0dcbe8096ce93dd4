"""A test-bed point evaluated as the whole engine's steady state at the point's speed and fuel,
with exact derivatives with respect to the constants being fitted (issue 14, mode "engine").

The six-cylinder engine of :func:`engine_model.engine.assembly.build_engine` in dyno mode (a
dynamometer holds the point's speed, the fuel per cylinder and cycle is an input) runs with
its whole air path: compressor, charge pipe, aftercooler, manifolds, turbine and wastegate
on the turbocharger rotor, every cylinder with its walls, and the Chen-Flynn friction on the
crank (paper Eq. 30-31; ``models.friction = "mean_fmep"``, the default: the Chen-Flynn
constants act only with that model).  Where the point gives no fuel (a rating: speed and
torque only) the fuel is the pump's full-load delivery at that speed, as on the full-load
curve (:func:`engine_model.simulation.full_load.full_load_curve`): ``fuel_pump.map.fuel[-1]``
times the pump's speed factor, and that entry can itself be fitted.

The cycle-periodic state x* solves ``M(x, theta) - x = 0`` for every state that feeds back
(gas, combustion and turbulence states of the cylinders, the manifolds and the charge pipe,
the turbocharger speed, the friction's peak detectors, the injectors' held commands and the
108 wall-node temperatures); accumulators (work, masses, heat passed) and the rotor angle
(it feeds nothing) start at zero and are left out.  Newton shooting (:mod:`.shooting`) finds
it, slow modes included: the wall temperatures (time constants of minutes) and the rotor
(seconds) are eigenvalues of the cycle map's Jacobian near 1, which a relaxation would need
hundreds of cycles for and Newton takes in a step.  Newton starts from a short relaxation
(:meth:`EngineTestBed.relax`: the method of :mod:`engine_model.simulation.steady` - walls set
to their steady conduction profile after each cycle, the rotor with a reduced inertia - on
this bed's own compiled DAE), later evaluations from the previous periodic state and its
cycle-map Jacobian (chord Newton: a new Jacobian only when the residual stops falling
threefold per step).  The derivatives come from one IDAS forward-sensitivity run at x*
through the implicit function theorem, as in :mod:`.cylinder_bed`.

One flattened DAE serves every point and every choice of fitted constants among the default
groups: the speed (``crank.w``), the turbocharger inertia (``turbo.J``, reduced during the
relaxation only), the four cylinder constants (tied over the six cylinders) and the three
Chen-Flynn constants are free parameters of it, so the compiled code is built once.

Outputs (SI; angles in rad from each cylinder's firing TDC): ``brake_torque`` (cycle mean of
the dynamometer's torque), ``imep`` (net indicated work of the six cylinders over 720 deg /
total swept volume), ``fmep`` (cycle mean of Eq. 30's, with the friction model's held peak
pressure), ``p_max`` and ``p_max_angle`` (mean over the cylinders of each one's peak, by the
parabola through the highest sample and its neighbours), ``air_flow`` (air into the
cylinders), and the manifold states ``boost_pressure``, ``boost_temperature``,
``exhaust_pressure``, ``exhaust_temperature`` (cycle means).  A measured pressure trace is
compared with cylinder 1's.
"""
from __future__ import annotations

import math
import time as _time

import casadi as ca
import numpy as np

from engine_model.calibration import names as cnames
from engine_model.calibration.cylinder_bed import ALWAYS_FREE, OUTPUTS, PointEvaluation
from engine_model.calibration.shooting import (
    PointFailure,
    cycle_integrator,
    ift_chord,
    newton_periodic,
    parabola_peak,
    pressure_at,
    start_vector,
    state_derivative,
    total_derivative,
)
from engine_model.core.constants import RPM
from engine_model.core.flatten import flatten
from engine_model.core.simulate import Simulator
from engine_model.crank import kinematics as kin
from engine_model.engine.assembly import build_engine, cylinder_numbers, firing_offsets
from engine_model.engine.options import ModelOptions
from engine_model.fuel.fuel_pump import speed_factor
from engine_model.parameters.errors import ConfigError, did_you_mean
from engine_model.simulation import steady as _steady

#: the Chen-Flynn constants: the friction component's own parameters in the engine's DAE
FRICTION = {"friction.chen_flynn.alpha": "friction.alpha",
            "friction.chen_flynn.beta": "friction.beta",
            "friction.chen_flynn.gamma": "friction.gamma"}
#: the full-load delivery: fuel per cylinder and cycle at full rack (the last entry of the
#: pump's delivery map); it sets the fuel of points that give none
FUEL_FULL = "fuel_pump.map.fuel[-1]"
#: outputs an engine-mode evaluation gives (the names of the test-bed quantities)
ENGINE_OUTPUTS = OUTPUTS + ("boost_pressure", "boost_temperature", "exhaust_pressure",
                            "exhaust_temperature")
#: cycle-mean outputs: (quantity, DAE variable)
_MEANS = (("brake_torque", "crank.flange.tau"), ("fmep", "friction.fmep"),
          ("boost_pressure", "inlet_manifold.p"), ("boost_temperature", "inlet_manifold.T"),
          ("exhaust_pressure", "exhaust_manifold.p"),
          ("exhaust_temperature", "exhaust_manifold.T"))


def _component_paths(model, name):
    """DAE paths of the engine's parameters that are the parameter-set entry ``name``
    (components declare ``a.b`` as their own ``a_b``; the six cylinders' are tied)."""
    if name in FRICTION:
        return [FRICTION[name]]
    local = name.replace(".", "_")
    return [f"{c.path}.{local}" for c in model.components() if local in c.parameters]


class EngineTestBed:
    """One flattened, compiled dyno-mode engine DAE for every point; :meth:`evaluate` a point.

    ``fitted``: constant names (``combustion.K``, ``friction.chen_flynn.alpha``,
    ``fuel_pump.map.fuel[-1]``, or any parameter a component of the engine declares);
    ``options``: the engine's :class:`~engine_model.engine.options.ModelOptions` (the
    Chen-Flynn constants need ``friction = "mean_fmep"``); ``points_per_cycle``: samples of the
    periodic cycle (720: 1 deg CA).  ``newton_tol``: max scaled residual of the periodic
    condition; ``rtol``/``atol``: IDAS's (scaled variables).
    """

    outputs = ENGINE_OUTPUTS
    mode = "engine"

    def __init__(self, params, fitted, *, options=None, points_per_cycle=720, rtol=1e-7,
                 atol=1e-9, compiled="auto", newton_tol=2e-5, max_newton=40,
                 relax_cycles=12, relax_tol=2e-4, turbo_speedup=20.0, sensitivity_tol=5e-6,
                 dae_paths=None):
        self.params = params
        self.fitted = list(fitted)
        self.options = ModelOptions() if options is None else options
        self.rtol, self.atol, self.compiled = rtol, atol, compiled
        self.newton_tol, self.max_newton = newton_tol, max_newton
        # the sensitivity chord's tolerance (relative to M_theta): its noise floor is about
        # 3e-6 at rtol 1e-7 (measured), tighter only costs steps that stall
        self.sensitivity_tol = sensitivity_tol
        self.relax_cycles, self.relax_tol, self.turbo_speedup = relax_cycles, relax_tol, turbo_speedup
        self.N = int(points_per_cycle)
        cnames.check(params, self.fitted)
        friction_fitted = [n for n in self.fitted if n in FRICTION]
        if friction_fitted and self.options.friction != "mean_fmep":
            raise ConfigError([(f"calibration: {', '.join(friction_fitted)} act only with the "
                                f"mean-fmep friction model (models.friction = 'mean_fmep'), not "
                                f"{self.options.friction!r}")])
        model = build_engine(params, self.options, mode="dyno", speed_rpm=1250.0, fuel0=1.5e-4)
        self.cylinders = sorted(cylinder_numbers(
            [c.path for c in model.components() if c.path.startswith("cyl")]))
        self.dae_paths, unknown = {}, []
        for name in self.fitted:
            if name == FUEL_FULL:
                continue  # not in the DAE: it sets the fuel input
            paths = (list(dae_paths[name]) if dae_paths and name in dae_paths
                     else _component_paths(model, name))
            if not paths:
                unknown.append(name)
            self.dae_paths[name] = paths
        if unknown:
            known = sorted(set(ALWAYS_FREE) | set(FRICTION) | {FUEL_FULL})
            raise ConfigError([f"calibration: '{n}' is not a constant of the engine's components "
                               "(engine mode)" + (f" ({did_you_mean(n, known)})"
                                                  if did_you_mean(n, known) else "")
                               for n in unknown])
        held = [n for n in tuple(ALWAYS_FREE) + tuple(FRICTION) if n not in self.dae_paths]
        self.held_paths = {n: _component_paths(model, n) for n in held}
        # the default groups first in a fixed order, whether fitted or not: one library for all
        free = ["crank.w", "turbo.J"]
        for n in tuple(ALWAYS_FREE) + tuple(FRICTION):
            free += _component_paths(model, n)
        for n, paths in self.dae_paths.items():
            free += [p for p in paths if p not in free]
        self.dae = dae = flatten(model, free=free)
        self.J_turbo = float(dae.info["turbo.J"].start)
        # the periodicity condition: every state that feeds back.  An accumulator or a state
        # nothing depends on (the rotor angle) only integrates: its column of the DAE's
        # Jacobian is empty, and in the condition it would make M_x - I singular
        sp = ca.jacobian_sparsity(ca.vertcat(*(dae.ode + dae.alg)), ca.vertcat(*dae.x))
        col_nnz = np.diff(np.array(sp.colind()))
        self.periodic = [i for i, n in enumerate(dae.x_names)
                         if not dae.info[n].accumulator and col_nnz[i] > 0]
        self.fixed = [i for i in range(len(dae.x_names)) if i not in self.periodic]
        v = params.value
        self.V_d = kin.swept_volume(v("geometry.bore"), v("geometry.crank_radius"))
        self.V_total = len(self.cylinders) * self.V_d
        offs = firing_offsets(list(v("engine.firing_order")), int(v("engine.strokes")))
        self.offsets = [offs[c] for c in self.cylinders]
        self.xn, self.zn = dae.nominal(dae.x_names), dae.nominal(dae.z_names)
        self._by_period = {}
        self._relaxers = {}

    # ------------------------------------------------------------------ functions
    def _pvec(self, th, pb):
        """The DAE's free parameters in its own order from the fitted ``th`` and the point's
        ``pb`` = (speed, rotor inertia, held constants...)."""
        by_path = {"crank.w": pb[0], "turbo.J": pb[1]}
        for j, paths in enumerate(self.dae_paths.values()):
            for p in paths:
                by_path[p] = th[j]
        for j, paths in enumerate(self.held_paths.values()):
            for p in paths:
                by_path[p] = pb[2 + j]
        return ca.vertcat(*[by_path[n] for n in self.dae.p_names])

    def _cycle_functions(self, period):
        key = round(period, 12)
        if key in self._by_period:
            return self._by_period[key]
        dae, N, xn, zn = self.dae, self.N, self.xn, self.zn
        F, grid = cycle_integrator(dae, period, N, rtol=self.rtol, atol=self.atol,
                                   compiled=self.compiled, max_num_steps=400000)
        xp, x0 = start_vector(dae, self.periodic, xn)
        th = ca.MX.sym("theta", len(self.dae_paths))
        fuel = ca.MX.sym("fuel")
        pb = ca.MX.sym("point", 2 + len(self.held_paths))
        pvec = self._pvec(th, pb)
        out = F(x0=x0, z0=dae.z0() / zn, p=pvec, u=ca.repmat(fuel, 1, N))
        xf = out["xf"]
        X = xf * ca.DM(xn)
        Z = out["zf"] * ca.DM(zn)
        t = ca.DM(grid[1:]).T
        traced = [f"cyl{c}.p" for c in self.cylinders] + [v for _, v in _MEANS]
        fout = dae.output_function(traced, cse=True).map(N)
        Y = fout(t, X, Z, ca.repmat(pvec, 1, N), ca.repmat(fuel, 1, N))
        end = xf[:, -1]
        r = ca.vertcat(*[end[i] - x0[i] for i in self.periodic])
        acc = [f"cyl{c}.{q}" for q in ("work", "mass_intake") for c in self.cylinders]
        acc_end = ca.vertcat(*[X[dae.x_names.index(a), -1] for a in acc])
        outs = ca.vertcat(r, ca.vec(Y.T), acc_end)
        wrt = ca.vertcat(xp, th, fuel)
        plain = ca.Function("engine_cycle", [xp, th, fuel, pb], [r, outs])
        with_jac = ca.Function("engine_cycle_jac", [xp, th, fuel, pb],
                               [r, outs, ca.jacobian(outs, wrt)])
        # derivatives along given directions only (the sensitivity chord of shooting.ift_chord:
        # n_theta + 1 IDAS sensitivity directions instead of n + n_theta + 1)
        S = ca.MX.sym("S", wrt.size1(), th.size1() + 1)
        directional = ca.Function("engine_cycle_dir", [xp, th, fuel, pb, S],
                                  [ca.jtimes(outs, wrt, S)])
        self._by_period[key] = (plain, with_jac, directional)
        return plain, with_jac, directional

    # ------------------------------------------------------------------ the point
    def speed(self, point):
        w = point.values.get("speed")
        if w is None or not math.isfinite(w):
            raise ConfigError([(f"point '{point.name}' (row {point.row}): the engine-mode "
                                "evaluation needs the speed, not measured")])
        return float(w)

    def fuel_of(self, point, values):
        """(fuel per cylinder and cycle [kg], d fuel / d full-load delivery): the measured fuel
        (derivative 0), else the pump's full-load delivery at the point's speed."""
        measured = point.fuel_per_cycle(len(self.cylinders))
        if measured is not None and math.isfinite(measured):
            return float(measured), 0.0
        full = values.get(FUEL_FULL, cnames.value(self.params, FUEL_FULL))
        factor = speed_factor(self.speed(point), self.params.value("fuel_pump.reference_speed"))
        return full * factor, factor

    def theta_of(self, values):
        """The fitted DAE constants (SI) from values by name, defaulting to the parameter set's."""
        return np.array([values.get(n, cnames.value(self.params, n)) for n in self.dae_paths],
                        dtype=float)

    def _pb(self, point, J_turbo=None):
        held = [cnames.value(self.params, n) for n in self.held_paths]
        return np.array([self.speed(point), self.J_turbo if J_turbo is None else J_turbo]
                        + held, dtype=float)

    # ------------------------------------------------------------------ relaxation start
    def relax(self, point, values=None, *, log=None):
        """A start near the periodic orbit (scaled periodic states): cycles of this bed's DAE
        from the dyno engine's start values with the walls set after each cycle to the steady
        conduction profile of their mean heat flux and the rotor's inertia reduced
        ``turbo_speedup`` times (the method of :func:`.steady.solve_steady`, without its fuel
        secant: the fuel is the point's), until the brake torque, boost pressure, rotor speed
        and exhaust temperature change by less than ``relax_tol`` from cycle to cycle, or
        ``relax_cycles`` cycles."""
        values = values or {}
        dae = self.dae
        speed = self.speed(point)
        fuel, _ = self.fuel_of(point, values)
        period = 4.0 * math.pi / speed
        key = round(period, 12)
        if key not in self._relaxers:
            grid = np.linspace(0.0, period, 181)
            outs = _steady._outputs(len(self.cylinders)) + list(dae.x_names)
            self._relaxers[key] = Simulator(dae, grid, outputs=outs, rtol=3e-6, atol=3e-8,
                                            max_num_steps=100000, compiled=self.compiled)
        sim = self._relaxers[key]
        th = self.theta_of(values)
        pb = self._pb(point, self.J_turbo / self.turbo_speedup)
        p = dict(zip(dae.p_names, np.array(self._pvec(ca.DM(th), ca.DM(pb))).ravel()))
        # first guesses of boost and rotor speed from the fuel, as steady.py's
        level = min(fuel / 1.9e-4, 1.2)
        x = self._guess(1.0e5 + 1.2e5 * level, (30000 + 60000 * level) * RPM)
        prev = None
        n_cyl = len(self.cylinders)
        swept = self.V_total
        lhv = self.params.value("combustion.lhv")
        for cycle in range(1, self.relax_cycles + 1):
            res = sim.run(x0=x, p=p, u={"fuel_cmd.value": fuel})
            perf = _steady.performance(res, n_cyl, speed / RPM, swept, lhv)
            x = {n: float(res[n][-1]) for n in dae.x_names if not dae.info[n].accumulator}
            change = _steady._relative_change(perf, prev)
            if log:
                log(f"  {point.name}: relaxation cycle {cycle}: torque "
                    f"{perf['brake_torque_Nm']:.1f} N m, boost {perf['boost_pressure_bar']:.3f} "
                    f"bar, change {change:.1e}")
            if change < self.relax_tol:
                break
            prev = perf
            _steady._wall_profiles(res, self.params, n_cyl, x)
        xs = dae.x0(x) / self.xn
        return xs[self.periodic]

    def _guess(self, boost, turbo_w):
        """Start values by name: the inlet manifold and the charge pipe at the guessed boost
        (their start masses and energies scaled from the engine's initial pressure: same
        temperature and composition), the rotor at ``turbo_w``."""
        dae = self.dae
        x = {n: dae.info[n].start for n in dae.x_names if not dae.info[n].accumulator}
        scale = boost / self.params.value("manifolds.inlet.initial_pressure")
        for vol in ("inlet_manifold", "charge_pipe"):
            for s in ("m", "U", "mX"):
                x[f"{vol}.{s}"] = dae.info[f"{vol}.{s}"].start * scale
        x["turbo.w"] = turbo_w
        return x

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, point, values=None, *, start=None, log=None, derivatives=True):
        """The engine's periodic cycle at ``point`` with the fitted constants at ``values``
        (SI, by name; the parameter set's where absent); raises :class:`PointFailure`.

        ``start``: a previous evaluation's ``extra["warm_start"]`` (periodic state and
        cycle-map Jacobian) or a scaled periodic state; None: :meth:`relax` first.
        ``derivatives=False`` skips the final sensitivity run where Newton converged on
        plain cycles (the outputs only, ``jacobian`` empty)."""
        started = _time.perf_counter()
        values = values or {}
        th = self.theta_of(values)
        fuel, dfuel = self.fuel_of(point, values)
        pb = self._pb(point)
        period = 4.0 * math.pi / pb[0]
        n = len(self.periodic)
        J0 = None
        try:
            if start is None:
                xs = self.relax(point, values, log=log)
            elif isinstance(start, dict):
                xs, J0 = np.array(start["x"], dtype=float), start.get("J")
            else:
                xs = np.array(start, dtype=float)
            plain, with_jac, directional = self._cycle_functions(period)
            args = (th, fuel, pb)
            info = {}
            xs, res, it, history = newton_periodic(
                plain, with_jac, xs, args, n, tol=self.newton_tol, max_iter=self.max_newton,
                name=point.name, log=log, chord=True, jacobian=J0, final_jacobian=False,
                refresh=0.7, info=info)
            D = None
            dx = None  # dx*/d(constants, fuel), scaled periodic states
            sens = {}
            if derivatives:
                if len(res) > 2:
                    # Newton's last step had a fresh Jacobian: the theorem directly
                    Jf = np.array(res[2])
                    dx = state_derivative(Jf, n)
                    D = total_derivative(Jf, slice(n, None), n, dx)
                else:
                    D = ift_chord(directional, xs, args, n, len(th) + 1, info["J"], log=log,
                                  name=point.name, stats=sens, rtol=self.sensitivity_tol)
                    dx = sens.pop("dx", None)
                if D is None:
                    sens["full_jacobian"] = True
                    res = with_jac(xs, *args)
                    Jf = np.array(res[2])
                    info["J"] = Jf[:n, :n]
                    dx = state_derivative(Jf, n)
                    D = total_derivative(Jf, slice(n, None), n, dx)
        except RuntimeError as err:
            if isinstance(err, PointFailure):
                raise
            raise PointFailure(f"point '{point.name}': engine cycle integration failed "
                               f"({str(err).strip().splitlines()[-1][:160]})") from err
        # res[1] stacks the residual, the traces and the accumulators: the figures come from
        # the latter two (D's rows)
        ev = self._outputs(point, np.array(res[1]).ravel()[n:], D, info["J"], xs, fuel, dfuel,
                           period, it, history, started)
        # what a steady start and its derivatives need (calibration.steady_derivatives): the
        # dynamometer's torque trace, and with the derivatives the periodic state's and the
        # trace's with respect to the DAE constants and (last column) the fuel
        nc = len(self.cylinders)
        ev.extra["torque_trace"] = np.array(res[1]).ravel()[n + nc * self.N:
                                                           n + (nc + 1) * self.N]
        if D is not None:
            ev.extra["state_derivative"] = dx
            ev.extra["torque_trace_derivative"] = D[nc * self.N:(nc + 1) * self.N]
        ev.extra["sensitivity_chord"] = sens
        return ev

    def _outputs(self, point, y, D, J_chord, xs, fuel, dfuel, period, it, history, started):
        """The figures of the periodic cycle from the cycle function's outputs ``y`` and their
        total derivatives ``D`` (rows: those outputs; columns: the DAE constants, then the
        fuel; None: no derivatives)."""
        N = self.N
        nc = len(self.cylinders)
        names = self.fitted
        n_th = len(self.dae_paths)
        has_jac = D is not None
        if has_jac:
            # columns in fitted order; the full-load delivery through the fuel
            col = {name: j for j, name in enumerate(self.dae_paths)}
            Dn = np.zeros((D.shape[0], len(names)))
            for k, name in enumerate(names):
                if name in col:
                    Dn[:, k] = D[:, col[name]]
                elif name == FUEL_FULL:
                    Dn[:, k] = D[:, n_th] * dfuel
        else:
            Dn = np.full((len(y), len(names)), np.nan)
        trace = lambda k: (y[k * N:(k + 1) * N], Dn[k * N:(k + 1) * N])
        dphi = 4.0 * math.pi / N
        phi = dphi * np.arange(1, N + 1)  # crank angle of the samples (cylinder 1 at 0)
        p_max = ang = 0.0
        dp_max = np.zeros(len(names))
        dang = np.zeros(len(names))
        for k, off in enumerate(self.offsets):
            p, dp = trace(k)
            i, delta, pk, dpk, ddelta = parabola_peak(p, np.nan_to_num(dp))
            a = (phi[i] + delta * dphi - off + math.pi) % (4.0 * math.pi) - math.pi
            p_max += pk / nc
            ang += a / nc
            dp_max += dpk / nc
            dang += ddelta * dphi / nc
        outputs = {"p_max": p_max, "p_max_angle": ang}
        jac = {"p_max": dp_max, "p_max_angle": dang}
        for j, (q, _) in enumerate(_MEANS):
            v, dv = trace(nc + j)
            outputs[q] = float(np.mean(v))  # periodic: the right-endpoint sum is the trapezoid
            jac[q] = dv.mean(axis=0)
        acc0 = (nc + len(_MEANS)) * N
        work, mass = y[acc0:acc0 + nc], y[acc0 + nc:acc0 + 2 * nc]
        dwork, dmass = Dn[acc0:acc0 + nc], Dn[acc0 + nc:acc0 + 2 * nc]
        outputs["imep"] = float(work.sum() / self.V_total)
        jac["imep"] = dwork.sum(axis=0) / self.V_total
        outputs["air_flow"] = float(mass.sum() / period)
        jac["air_flow"] = dmass.sum(axis=0) / period
        if not has_jac:
            jac = {q: np.full(len(names), np.nan) for q in jac}
        # cylinder 1's trace from its firing TDC, (-pi, 3 pi], in order (a measured trace's)
        p1, dp1 = trace(0)
        rel = (phi - self.offsets[0] + math.pi) % (4.0 * math.pi) - math.pi
        order = np.argsort(rel)
        warm = {"x": xs, "J": J_chord}
        ev = PointEvaluation({k: float(v) for k, v in outputs.items()},
                             {k: np.asarray(v, dtype=float) for k, v in jac.items()},
                             rel[order], p1[order], dp1[order], xs, it, history[-1],
                             _time.perf_counter() - started,
                             extra={"warm_start": warm, "fuel_per_cycle": fuel,
                                    "newton_history": history})
        return ev

    def pressure_at(self, evaluation, angles):
        """Cylinder 1's pressure at ``angles`` (rad from its firing TDC) and its Jacobian."""
        return pressure_at(evaluation, angles)


__all__ = ["ENGINE_OUTPUTS", "FRICTION", "FUEL_FULL", "EngineTestBed"]
