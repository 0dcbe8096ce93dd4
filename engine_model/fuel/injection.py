"""The pump-line-nozzle system on its own: one or several pump cycles with IDAS, and the
figures of each injection.

:func:`simulate_injection` flattens an :class:`~.pump_line_nozzle.InjectionTestBench`
(:mod:`engine_model.core.flatten`), integrates it cycle by cycle with a
:class:`~engine_model.core.simulate.Simulator` and carries the whole state from each
cycle to the next, so the residual line pressure (and the valve's and needle's
positions) left by one injection is where the next starts: the pump's own transient
(paper section "Fuel pump operation").  Each cycle spans 720 deg CA from 20 deg before
the plunger starts rising; rack and speed may change from cycle to cycle.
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
    return Injection(cycle, float(rack), w, start, end, mass, secondary, last_end,
                     float(res["fuel.nozzle_chamber.p"].max()), residual, float(d_k),
                     float(s_k), float(e_k), float(error), res.wall_time)
