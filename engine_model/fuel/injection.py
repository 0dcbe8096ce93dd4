"""The pump-line-nozzle system on its own (one or several pump cycles with IDAS, and the
figures of each injection), and per injection beside the engine (:class:`InjectionSystems`).

:func:`simulate_injection` flattens an :class:`~.pump_line_nozzle.InjectionTestBench`
(:mod:`engine_model.core.flatten`), integrates it cycle by cycle with a
:class:`~engine_model.core.simulate.Simulator` and carries the whole state from each
cycle to the next, so the residual line pressure (and the valve's and needle's
positions) left by one injection is where the next starts: the pump's own transient
(paper section "Fuel pump operation").  Each cycle spans 720 deg CA from 20 deg before
the plunger starts rising; rack and speed may change from cycle to cycle.

:class:`InjectionSystems` is the coupling to the engine (``fuel_system = "detailed"``):
one such system per cylinder, each integrated as its own IDAS problem for one injection
at a time, from the state its previous injection left, at the rack and speed the engine
driver hands it (benchmarks/fuel_system_coupling.py: inside the engine DAE the lines
made the engine 27 times slower; beside it they cost about 2 times an engine cycle).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from engine_model.core.flatten import flatten
from engine_model.core.simulate import Simulator
from engine_model.fuel.parameters import detailed
from engine_model.fuel.pump_line_nozzle import InjectionTestBench, stored_excess

DEG = math.pi / 180.0
RPM = 2.0 * math.pi / 60.0
#: the rate above which, as a fraction of the cycle's peak rate, fuel counts as injecting
RATE_THRESHOLD = 0.01
#: crank angle before the plunger starts rising at which each cycle's integration starts
LEAD = 20.0 * DEG
#: results kept on each cycle's trace (the system's path is "fuel.")
TRACE = ["drive.phi", "fuel.pump.plunger.h", "fuel.pump.chamber.p", "fuel.holder.p",
         "fuel.nozzle_chamber.p", "fuel.nozzle.p_sac", "fuel.nozzle.rate", "fuel.nozzle.y",
         "fuel.valve.x", "fuel.pump.barrel.area", "fuel.pump.plunger.displaced",
         "fuel.pump.barrel.spilled", "fuel.nozzle.injected",
         "fuel.pump.chamber.rho", "fuel.pump.chamber.V", "fuel.holder.rho", "fuel.holder.V",
         "fuel.nozzle_chamber.rho", "fuel.nozzle_chamber.V", "fuel.pipe.p[*]",
         "fuel.pipe.rho[*]"]


@dataclass
class Injection:
    """The figures of one injection (SI; angles in rad from the cylinder's firing TDC)."""

    cycle: int
    rack: float
    speed: float
    start: float          # first crossing of the rate threshold
    end: float            # end of the main injection: the rate's first fall below it
    mass: float           # fuel injected in the cycle [kg]
    # of which injected after the main injection's end [kg]; slightly negative when the
    # line pressure falls below the cylinder's as the needle closes and the nozzle takes
    # back what it passes (counted as negative fuel: the model has no gas in the nozzle)
    secondary_mass: float
    last_end: float       # the rate's last fall below the threshold (end of any secondary)
    peak_pressure: float  # highest nozzle-chamber pressure [Pa]
    residual_pressure: float  # mean pipe pressure at the end of the cycle [Pa]
    displaced: float      # plunger's geometric delivery over the balance window [kg]
    spilled: float        # net fuel through the barrel ports over the window [kg]
    stored_change: float  # change of the compression mass stored in the volumes [kg]
    balance_error: float  # (displaced - injected - spilled - stored) / injected
    wall_time: float      # IDAS wall time of the cycle [s]
    # mean pipe pressure at the start of the cycle: the previous cycle's residual [Pa]
    initial_pressure: float = math.nan
    # mass-weighted mean angle of the injection rate (rad from firing TDC)
    centroid: float = math.nan
    # fuel [kg] of each of equal crank-angle parts of the main injection (rate_segments)
    segments: tuple = ()

    @property
    def duration(self):
        return self.end - self.start

    def row(self):
        """The figures in the units of a report (deg, mg, bar)."""
        return {"cycle": self.cycle, "rack": self.rack, "speed_rpm": self.speed / RPM,
                "injection_start_deg": self.start / DEG, "injection_end_deg": self.end / DEG,
                "injection_duration_deg": self.duration / DEG,
                "fuel_injected_mg": self.mass * 1e6,
                "secondary_mg": self.secondary_mass * 1e6,
                "injection_last_end_deg": self.last_end / DEG,
                "injection_pressure_max_bar": self.peak_pressure / 1e5,
                "residual_pressure_bar": self.residual_pressure / 1e5,
                "initial_pressure_bar": self.initial_pressure / 1e5,
                "injection_centroid_deg": self.centroid / DEG,
                "balance_error": self.balance_error, "wall_time_s": self.wall_time}


@dataclass
class InjectionRun:
    injections: list = field(default_factory=list)
    traces: list = field(default_factory=list)  # one SimulationResult per cycle
    angles: list = field(default_factory=list)  # crank angle from firing TDC, rad, per cycle
    final_state: np.ndarray | None = None
    build_time: float = 0.0

    @property
    def wall_time(self):
        return sum(i.wall_time for i in self.injections)


def _per_cycle(value, cycles, what):
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.size == 1:
        return np.full(cycles, arr[0])
    if arr.size != cycles:
        raise ValueError(f"{what}: one value or one per cycle ({cycles}), got {arr.size}")
    return arr


def _crossing(x, y, level, first=True):
    """x where y first (or last) crosses ``level``, linearly interpolated (nan if never)."""
    above = np.flatnonzero(y > level)
    if above.size == 0:
        return math.nan
    if first:
        k = above[0]
        if k == 0:
            return float(x[0])
        j0, j1 = k - 1, k
    else:
        k = above[-1]
        if k == len(y) - 1:
            return float(x[-1])
        j0, j1 = k + 1, k
    return float(x[j0] + (level - y[j0]) * (x[j1] - x[j0]) / (y[j1] - y[j0]))


def simulate_injection(params=None, rack=1.0, speed_rpm=1250.0, *, cycles=1, p_line=5e6,
                       points_per_deg=4, rtol=1e-6, atol=1e-8, cells=None, x0=None,
                       keep_traces=True, compiled=False):
    """Integrate one pump-line-nozzle system over ``cycles`` pump cycles.

    ``rack`` (fraction of travel) and ``speed_rpm`` (crank speed) are one value or one
    per cycle; ``p_line`` is the initial line pressure (the first cycle's residual
    pressure), or ``x0`` a state vector left by a previous run (``final_state``).
    ``compiled`` is passed to the :class:`~engine_model.core.simulate.Simulator`
    (``"auto"``: compiled C, cached on disk).  Returns an :class:`InjectionRun` with one
    :class:`Injection` per cycle.
    """
    racks = _per_cycle(rack, cycles, "rack")
    speeds = _per_cycle(speed_rpm, cycles, "speed_rpm") * RPM
    started = time.perf_counter()
    phi_start = detailed(params, "cam.rise_start") - LEAD
    beta = detailed(params, "cam.rise_duration")
    bench = InjectionTestBench(params, phi0=phi_start, p_line=p_line, cells=cells)
    n_cells = bench.fuel.pipe.n
    dae = flatten(bench)
    n_points = int(720 * points_per_deg) + 1
    angle = np.linspace(0.0, 4.0 * math.pi, n_points)
    sims = {}
    run = InjectionRun()
    x = dae.x0() if x0 is None else np.asarray(x0, dtype=float)
    names = dae.select(TRACE)
    names += [nm for nm in dae.x_names if nm not in names]  # to carry the state on
    k_top = int(np.searchsorted(angle, LEAD + beta))  # full lift: the delivery stroke's end
    for c in range(cycles):
        w = float(speeds[c])
        if w not in sims:
            sims[w] = Simulator(dae, angle / w, outputs=names, rtol=rtol, atol=atol,
                                compiled=compiled)
        if c == 0:
            run.build_time = time.perf_counter() - started
        res = sims[w].run(x0=x, u={"drive.speed": w, "rack.value": float(racks[c])},
                          t_offset=c * 4.0 * math.pi / w)
        x = np.array([res[nm][-1] for nm in dae.x_names])
        theta = phi_start + angle  # crank angle from this cylinder's firing TDC
        run.injections.append(_figures(res, theta, k_top, c, racks[c], w, n_cells, params))
        if keep_traces:
            run.traces.append(res)
            run.angles.append(theta)
    run.final_state = x
    return run


def rate_segments(res, theta, inj, n):
    """The injection's fuel in ``n`` equal crank-angle parts of its main injection [kg].

    Parts k = 0 .. n-1 span ``start + k D / n`` to ``start + (k + 1) D / n`` (D the main
    injection's duration); the first also takes what came before the start, the last the
    secondary injection after the end, so the parts add up to the cycle's injected mass.  A
    part below zero (the nozzle taking fuel back as the needle closes) is set to zero and
    the others scaled to keep the sum."""
    if n <= 1 or not (inj.duration > 0.0) or inj.mass <= 0.0:
        return (max(inj.mass, 0.0),) + (0.0,) * max(n - 1, 0)
    cum = res["fuel.nozzle.injected"] - res["fuel.nozzle.injected"][0]
    bounds = inj.start + inj.duration * np.arange(1, n) / n
    at = np.concatenate([[0.0], np.interp(bounds, theta, cum), [inj.mass]])
    parts = np.clip(np.diff(at), 0.0, None)
    return tuple(float(m) for m in parts * (inj.mass / parts.sum()))


def _figures(res, theta, k_top, cycle, rack, w, n_cells, params):
    rate = res["fuel.nozzle.rate"]
    peak = float(rate.max())
    inj = res["fuel.nozzle.injected"]
    mass = float(inj[-1] - inj[0])
    start = end = last_end = math.nan
    secondary = 0.0
    if peak > 0.0:
        level = RATE_THRESHOLD * peak
        start = _crossing(theta, rate, level)
        last_end = _crossing(theta, rate, level, first=False)
        k0 = int(np.flatnonzero(rate > level)[0])
        below = np.flatnonzero(rate[k0:] <= level)
        if below.size:
            k1 = k0 + int(below[0])
            end = float(theta[k1 - 1] + (level - rate[k1 - 1]) * (theta[k1] - theta[k1 - 1])
                        / (rate[k1] - rate[k1 - 1]))
            secondary = float(inj[-1] - inj[k1])
        else:
            end = last_end
    # the balance over the delivery stroke, or over the whole cycle if fuel is still
    # injected at full lift
    k = k_top if not (last_end > theta[k_top]) else len(theta) - 1
    D = res["fuel.pump.plunger.displaced"]
    S = res["fuel.pump.barrel.spilled"]
    E = stored_excess(res, "fuel.", n_cells, params)
    d_k, s_k, i_k, e_k = D[k] - D[0], S[k] - S[0], inj[k] - inj[0], E[k] - E[0]
    error = (d_k - i_k - s_k - e_k) / i_k if i_k > 0 else math.nan
    residual = float(np.mean([res[f"fuel.pipe.p[{i}]"][-1] for i in range(n_cells)]))
    initial = float(np.mean([res[f"fuel.pipe.p[{i}]"][0] for i in range(n_cells)]))
    centroid = (float(np.trapezoid(theta * rate, theta) / np.trapezoid(rate, theta))
                if peak > 0.0 else math.nan)
    return Injection(cycle, float(rack), w, start, end, mass, secondary, last_end,
                     float(res["fuel.nozzle_chamber.p"].max()), residual, float(d_k),
                     float(s_k), float(e_k), float(error), res.wall_time, initial, centroid)


class InjectionSystems:
    """One pump-line-nozzle system per cylinder, each integrated per injection beside the
    engine (the coupling of ``fuel_system = "detailed"``, paper section "Fuel pump
    operation").

    :meth:`inject` integrates cylinder ``c``'s system over one pump cycle (720 deg CA from
    :data:`LEAD` before its plunger starts rising, i.e. from
    ``cam.rise_start - LEAD`` = -81.5 deg before that cylinder's firing TDC with the
    packaged file) at the rack and crank speed given, from the whole state its previous
    injection left (line pressures and densities of every pipe cell, delivery valve and
    needle positions): the residual pressure of one injection is the start of the next.
    Rack and speed are held over the pump cycle (the rack turns the plunger's helix; what
    it does after spill cannot change this injection).

    Each :class:`Injection` carries the fuel of ``segments`` equal crank-angle parts of its
    main injection (:func:`rate_segments`): the rate shape the engine's injector receives.

    All systems share one flattened DAE; an IDAS integrator is built per speed, its time
    grid being the 720 deg at that speed, with the speed rounded to ``speed_step_rpm``
    (default 0.5 rpm: a change of delivery below 0.01 %, measured slope about 1.7 % per
    100 rpm) so that the integrators of a transient are reused rather than rebuilt (about
    0.2 s each) at every injection.  ``p_cyl``, the gas pressure the nozzle injects into,
    stays the parameter ``fuel_pump.detailed.nozzle.cylinder_pressure`` (60 bar): the
    cylinder's own pressure is not fed back to the nozzle.
    """

    def __init__(self, params, cylinders, *, p_line=5e6, points_per_deg=2, rtol=1e-6,
                 atol=1e-8, cells=None, compiled="auto", speed_step_rpm=0.5, max_sims=64,
                 segments=1):
        self.params = params
        self.segments = int(segments)
        self.cylinders = list(cylinders)
        self.phi_start = detailed(params, "cam.rise_start") - LEAD
        beta = detailed(params, "cam.rise_duration")
        started = time.perf_counter()
        bench = InjectionTestBench(params, phi0=self.phi_start, p_line=p_line, cells=cells)
        self.n_cells = bench.fuel.pipe.n
        self.dae = flatten(bench)
        self.angle = np.linspace(0.0, 4.0 * math.pi, int(720 * points_per_deg) + 1)
        self.theta = self.phi_start + self.angle
        self.k_top = int(np.searchsorted(self.angle, LEAD + beta))
        names = self.dae.select(TRACE)
        self.names = names + [nm for nm in self.dae.x_names if nm not in names]
        self.rtol, self.atol, self.compiled = rtol, atol, compiled
        self.speed_step = speed_step_rpm * RPM
        self.max_sims = max_sims
        self._sims = {}
        x0 = self.dae.x0()
        #: the state each cylinder's system is in (the phase of the start of its next cycle)
        self.state = {c: x0.copy() for c in self.cylinders}
        #: every injection computed, by cylinder, in order
        self.history = {c: [] for c in self.cylinders}
        self.last_trace = {}
        self.build_time = time.perf_counter() - started
        self.wall_time = 0.0  # IDAS wall time of every injection so far [s]
        self.total_time = 0.0  # with integrator set-up and figures [s]

    def _simulator(self, w):
        key = int(round(w / self.speed_step))
        sim = self._sims.pop(key, None)
        if sim is None:
            if len(self._sims) >= self.max_sims:
                self._sims.pop(next(iter(self._sims)))  # the least recently used
            sim = Simulator(self.dae, self.angle / (key * self.speed_step), outputs=self.names,
                            rtol=self.rtol, atol=self.atol, compiled=self.compiled)
        self._sims[key] = sim
        return sim, key * self.speed_step

    def run_cycle(self, x, rack, speed):
        """One pump cycle from state ``x`` at ``rack`` and crank speed ``speed`` [rad/s];
        returns (Injection, final state, trace); the state of no cylinder changes."""
        if not (math.isfinite(rack) and math.isfinite(speed) and speed > 0.0):
            raise ValueError(f"fuel system: rack = {rack!r}, speed = {speed!r} rad/s: need a "
                             "finite rack and a positive speed")
        started = time.perf_counter()
        sim, w = self._simulator(speed)
        res = sim.run(x0=x, u={"drive.speed": w, "rack.value": float(rack)})
        x_end = np.array([res[nm][-1] for nm in self.dae.x_names])
        # the crank angle of the drive restarts at the cycle's phase (a bench state like the others)
        x_end[self.dae.x_names.index("drive.phi")] = self.phi_start
        inj = _figures(res, self.theta, self.k_top, 0, rack, w, self.n_cells, self.params)
        inj.segments = rate_segments(res, self.theta, inj, self.segments)
        self.wall_time += res.wall_time
        self.total_time += time.perf_counter() - started
        return inj, x_end, res

    def inject(self, cylinder, rack, speed, cycle=0):
        """Cylinder ``cylinder``'s next injection at ``rack`` and ``speed`` [rad/s]; its
        system's state carries on to the next.  Returns the :class:`Injection`."""
        inj, x, res = self.run_cycle(self.state[cylinder], rack, speed)
        inj.cycle = cycle
        self.state[cylinder] = x
        self.history[cylinder].append(inj)
        self.last_trace[cylinder] = res
        return inj

    def warm_up(self, rack, speed, cycles=8):
        """Run one system ``cycles`` pump cycles at fixed ``rack`` and ``speed`` and give
        every cylinder that state (the steady state's periodic line); returns the last
        :class:`Injection`."""
        x = self.state[self.cylinders[0]]
        inj = None
        for _ in range(cycles):
            inj, x, _ = self.run_cycle(x, rack, speed)
        for c in self.cylinders:
            self.state[c] = x.copy()
        return inj

    def rack_for_mass(self, mass, speed, rack_guess, *, tol=1e-3, settle=3, max_iter=8):
        """The rack at which the system, in its periodic state at ``speed``, injects
        ``mass`` [kg] per cycle (within ``tol`` relative), by secant iteration; every
        evaluation runs ``settle`` cycles on from the previous one, so the line's state
        settles along with the rack.  Leaves every cylinder in the final state; returns
        (rack, last Injection)."""
        x = self.state[self.cylinders[0]]
        r, prev = float(rack_guess), None
        slope = 200e-6  # kg per unit rack: the fuelling curve's slope (benchmarks/README.md)
        inj = None
        for _ in range(max_iter):
            for _ in range(settle):
                inj, x, _ = self.run_cycle(x, r, speed)
            err = inj.mass - mass
            if abs(err) <= tol * mass:
                break
            if prev is not None and abs(r - prev[0]) > 1e-6:
                s = (inj.mass - prev[1]) / (r - prev[0])
                if s > 0.2 * slope:
                    slope = s
            prev = (r, inj.mass)
            r = float(min(1.2, max(0.0, r - err / slope)))
        else:
            raise RuntimeError(f"fuel system: no rack found for {mass * 1e6:.2f} mg at "
                               f"{speed / RPM:.1f} rpm within {max_iter} iterations "
                               f"(last: rack {r:.4f} gave {inj.mass * 1e6:.2f} mg)")
        for c in self.cylinders:
            self.state[c] = x.copy()
        return r, inj
