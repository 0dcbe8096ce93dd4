"""Steady operating points of the engine: cycle-periodic at a given speed and load.

The engine is held at the speed by a dynamometer (``mode="dyno"``) and fed a
fuel command; cycle after cycle the fuel is corrected (secant on the brake
torque) until the brake torque matches the load at that speed.  Two slow
subsystems would need tens of cycles to settle, so they are helped along:

* the wall temperature profiles are set, after each cycle, to the steady
  conduction profile for that cycle's mean gas-side heat flux (the wall's
  in-cycle swing is tiny, its cycle-mean state is exactly that profile);
* the turbocharger rotor runs with a reduced inertia (a free parameter of the
  flat DAE, so nothing is re-flattened) until the rest has settled, then with
  its real inertia for the closing cycles.

The operating point is accepted when the brake torque, boost pressure,
turbocharger speed and exhaust temperature change by less than ``tol``
(relative) from one real-inertia cycle to the next.
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import cumulative_trapezoid

from engine_model.core.constants import RPM
from engine_model.core.flatten import flatten
from engine_model.core.simulate import Simulator
from engine_model.crank import kinematics as kin
from engine_model.cylinder import wall as wall_model
from engine_model.cylinder.cylinder import WALLS
from engine_model.engine.assembly import build_engine, cylinder_names, full_load_torque
from engine_model.engine.test_bed import wall_areas
from engine_model.engine.trace_sets import add_balance_outputs, balance_layout


@dataclass
class SteadyState:
    speed_rpm: float
    load_fraction: float
    fuel_per_cylinder_kg: float
    x0: dict
    performance: dict
    cycles: int
    converged: bool
    history: list = field(default_factory=list)
    wall_time_s: float = 0.0
    #: the last cycle's trace (a SimulationResult; what the balances and figures read)
    trace: object = None
    #: the dynamometer engine's flat DAE and its cylinders
    dae: object = None
    cylinders: list = field(default_factory=list)
    #: the rotor inertia [kg m^2] the last cycle ran with (reduced while it is helped along)
    turbo_inertia: float = math.nan
    #: the model options it was solved with (to rebuild ``dae`` when it is not kept)
    options: object = None
    #: in-cycle speed offset [rad/s] of a free crank at the start of the cycle (cylinder 1's
    #: firing TDC) from the cycle-mean speed, see :func:`start_speed_offset`
    start_speed_offset: float = 0.0


def start_speed_offset(t, tau, J):
    """Speed at the cycle start minus the cycle-mean speed [rad/s] of a free crank.

    The dynamometer holds the speed; a free crank of inertia J carrying the same
    torques against a constant load (the mean brake torque) would swing by
    d(w) = integral of (tau - mean tau) dt / J over the cycle.  Starting the free
    crank at the mean speed at firing TDC, where its speed is near the bottom of
    that swing, would put the whole first cycle several rpm above the steady
    point (measured: +3.2 rpm cycle mean at 1180 rpm, 75 % load, which the
    governor then answers with a rack dip).  Periodic swing assumed; J's
    variation with the reciprocating parts is neglected (a second-order effect).
    """
    t = np.asarray(t, dtype=float)
    d = np.asarray(tau, dtype=float)
    d = d - np.trapezoid(d, t) / (t[-1] - t[0])
    swing = cumulative_trapezoid(d, t, initial=0.0) / J
    return -float(np.trapezoid(swing, t) / (t[-1] - t[0]))


def _outputs(n_cyl):
    outs = ["crank.flange.tau", "inlet_manifold.p", "inlet_manifold.T", "exhaust_manifold.p",
            "exhaust_manifold.T", "turbo.w", "compressor.mdot", "turbine.mdot",
            "compressor.out_of_map", "turbine.out_of_map", "friction.torque", "friction.fmep",
            "friction.p_max", "charge_pipe.p", "compressor.pressure_ratio"]
    for c in range(1, n_cyl + 1):
        outs += [f"cyl{c}.p", f"cyl{c}.mass_intake", f"cyl{c}.mass_exhaust",
                 f"cyl{c}.fuel_injected_total", f"cyl{c}.fuel_burnt_total", f"cyl{c}.work",
                 f"cyl{c}.heat_loss"]
        outs += [f"wall{c}_{p}.heat.Q" for p in WALLS]
    return outs


def performance(res, n_cyl, speed_rpm, swept_total, lhv):
    """Cycle figures of a one-cycle trace of the dyno engine (``lhv``: fuel's LHV [J/kg])."""
    t = np.asarray(res.t)
    span = t[-1] - t[0]
    mean = lambda n: float(np.trapezoid(res[n], t) / span)  # noqa: E731
    delta = lambda n: float(res[n][-1] - res[n][0])  # noqa: E731
    torque = mean("crank.flange.tau")
    w = speed_rpm * RPM
    power = torque * w
    fuel = sum(delta(f"cyl{c}.fuel_injected_total") for c in range(1, n_cyl + 1))
    air = sum(delta(f"cyl{c}.mass_intake") for c in range(1, n_cyl + 1))
    exhaust = sum(delta(f"cyl{c}.mass_exhaust") for c in range(1, n_cyl + 1))
    burnt = sum(delta(f"cyl{c}.fuel_burnt_total") for c in range(1, n_cyl + 1))
    work = sum(delta(f"cyl{c}.work") for c in range(1, n_cyl + 1))
    fuel_flow = fuel / span
    return {
        "speed_rpm": speed_rpm,
        "brake_torque_Nm": torque,
        "brake_power_kW": power / 1e3,
        "bmep_bar": 4 * math.pi * torque / swept_total / 1e5,
        "imep_bar": work / swept_total / 1e5,
        "fmep_bar": mean("friction.fmep") / 1e5,
        "bsfc_g_per_kWh": fuel_flow / power * 3.6e9 if power > 0 else math.inf,
        "air_fuel_ratio": air / fuel if fuel > 0 else math.inf,
        "air_flow_kg_s": air / span,
        "fuel_per_cylinder_mg": fuel / n_cyl * 1e6,
        "boost_pressure_bar": mean("inlet_manifold.p") / 1e5,
        "boost_pressure_ratio": mean("compressor.pressure_ratio"),
        "turbocharger_speed_rpm": mean("turbo.w") / RPM,
        "p_max_bar": max(float(np.max(res[f"cyl{c}.p"])) for c in range(1, n_cyl + 1)) / 1e5,
        "exhaust_temperature_K": mean("exhaust_manifold.T"),
        "exhaust_pressure_bar": mean("exhaust_manifold.p") / 1e5,
        "indicated_efficiency": work / (fuel * lhv) if fuel > 0 else math.nan,
        "mass_balance_error": (air + burnt - exhaust) / exhaust if exhaust else math.nan,
        "compressor_out_of_map": float(np.max(res["compressor.out_of_map"])),
        "turbine_out_of_map": float(np.max(res["turbine.out_of_map"])),
    }


def _wall_profiles(res, params, n_cyl, x):
    """Set each wall's nodes to the steady conduction profile for its mean heat flux."""
    areas = wall_areas(params)
    t = np.asarray(res.t)
    v = params.value
    for c in range(1, n_cyl + 1):
        for part in WALLS:
            pre = f"wall.{part}."
            q = float(np.trapezoid(res[f"wall{c}_{part}.heat.Q"], t) / (t[-1] - t[0])) / areas[part]
            n = int(v(pre + "n_nodes"))
            L, k = v(pre + "thickness"), v(pre + "conductivity")
            xs = wall_model.node_positions(n, L, v(pre + "grading"))
            T_out = v(pre + "t_out") + q / v(pre + "h_out")
            for i, xi in enumerate(xs):
                x[f"wall{c}_{part}.T_nodes[{i}]"] = T_out + q * (L - xi) / k


def steady_load_torque(params, options, speed_rpm, load_fraction):
    """Brake torque [N m] of ``load_fraction`` of full load at ``speed_rpm``.

    With fewer cylinders active the full-load torque scales with their number, as
    the brake's C2 does in build_engine (the single-cylinder version of paper Fig. 8).
    """
    n_all = params.value("engine.cylinders")
    return (load_fraction * full_load_torque(params, speed_rpm * RPM)
            * options.cylinders_active / n_all)


def check_operating_point(params, speed_rpm, load_fraction=None):
    """Refuse a speed outside the engine's range or a load fraction outside [0, 1.5].

    Raises ValueError naming the option and the value (exit status 2 at the CLI).
    """
    lo = params.value("engine.speed_min") / RPM
    hi = params.value("engine.speed_max") / RPM
    if not math.isfinite(speed_rpm) or not lo <= speed_rpm <= hi:
        raise ValueError(f"speed {speed_rpm:g} rpm is outside the engine's speed range "
                         f"[{lo:g}, {hi:g}] rpm (engine.speed_min, engine.speed_max)")
    if load_fraction is not None and (not math.isfinite(load_fraction)
                                      or not 0.0 <= load_fraction <= MAX_LOAD_FRACTION):
        raise ValueError(f"load fraction {load_fraction:g} is outside [0, {MAX_LOAD_FRACTION:g}] "
                         "(fraction of the full-load torque at that speed; above 1: overload)")


#: largest load fraction of a steady point (an overload, as test beds run 110 %)
MAX_LOAD_FRACTION = 1.5


def _dyno_model(sim, speed_rpm, fuel):
    """The dynamometer engine at ``speed_rpm`` with ``turbo.J`` free, and its first guesses."""
    level = min(fuel / 1.9e-4, 1.2)
    model = build_engine(sim.parameters, sim.options, mode="dyno", speed_rpm=speed_rpm,
                         fuel0=fuel, boost0=1.0e5 + 1.2e5 * level,
                         turbo_speed0=30000 * RPM + 60000 * RPM * level)
    return flatten(model, free=["turbo.J"])


def solve_steady(sim, speed_rpm, load_fraction=None, *, torque=None, fuel=None,
                 turbo_speedup=20.0, x0=None, log=None):
    """The cycle-periodic operating point at ``speed_rpm`` of the Simulation ``sim``.

    Give the load as ``load_fraction`` (of the full-load torque at this speed),
    as a brake ``torque`` [N m], or give the ``fuel`` per cylinder per cycle [kg]
    directly (then the torque is what comes out, as on a full-load curve).
    Tolerances, the cycles allowed and the acceptance tolerance come from
    ``sim.solver`` (:class:`~engine_model.simulation.settings.SolverSettings`).
    """
    started = _time.perf_counter()
    params, solver = sim.parameters, sim.solver
    n_cylinders = sim.options.cylinders_active
    v = params.value
    lhv = v("combustion.lhv")
    tol, max_cycles = solver.steady_tol, solver.steady_max_cycles
    if load_fraction is not None:
        torque = steady_load_torque(params, sim.options, speed_rpm, load_fraction)
    if torque is None and fuel is None:
        raise ValueError("give load_fraction, torque or fuel")
    fuel_fixed = fuel is not None
    swept = n_cylinders * kin.swept_volume(v("geometry.bore"), v("geometry.crank_radius"))
    # first guess of the fuel from an indicated efficiency of 0.45 and fmep 1.3 bar
    if fuel is None:
        bmep = 4 * math.pi * torque / swept
        fuel = max((bmep + 1.3e5) * swept / n_cylinders / (0.45 * lhv), 1e-5)
    dae = _dyno_model(sim, speed_rpm, fuel)
    J_real = float(dae.info["turbo.J"].start)
    cyl_names = cylinder_names(dae)
    add_balance_outputs(dae, cyl_names)
    period = 4 * math.pi / (speed_rpm * RPM)
    grid = np.linspace(0.0, period, solver.points_per_cycle)
    outs = _outputs(n_cylinders) + [n for n in dae.x_names]
    outs += [n for n in balance_layout(dae, cyl_names).names if n not in outs]
    integ = Simulator(dae, grid, outputs=outs, rtol=solver.rtol, atol=solver.atol,
                      options=solver.integrator_options(),
                      max_num_steps=solver.steady_max_steps_per_cycle,
                      compiled=solver.compiled)
    x = dict(x0) if x0 else None
    history = []
    slope = n_cylinders * lhv * 0.45 / (4 * math.pi)  # d(torque)/d(fuel), first guess
    prev = None
    real_cycles = 0
    converged = False
    res = None
    cycle = 0
    # A cycle is cut at cylinder 1's firing TDC, and its injection starts before TDC: the fuel
    # burnt in a cycle is the one commanded in the cycle before.  With six cylinders that lag
    # concerns one sixth of the fuel and the secant below converges; with a single cylinder it
    # concerns all of it and an update every cycle oscillates without end.  There the fuel is
    # held for two cycles per update, so the second one shows the held fuel's torque.
    hold = 2 if n_cylinders == 1 else 1
    for cycle in range(1, hold * max_cycles + 1):
        fast = real_cycles == 0
        J = J_real / turbo_speedup if fast else J_real
        res = integ.run(x0=x, p={"turbo.J": J}, u={"fuel_cmd.value": fuel})
        perf = performance(res, n_cylinders, speed_rpm, swept, lhv)
        history.append({"cycle": cycle, "fuel_mg": fuel * 1e6, "turbo_inertia": J, **perf})
        if log:
            log(f"steady {speed_rpm:.0f} rpm, cycle {cycle}: torque {perf['brake_torque_Nm']:.1f}"
                f" N m, fuel {fuel * 1e6:.2f} mg, boost {perf['boost_pressure_bar']:.3f} bar,"
                f" turbo {perf['turbocharger_speed_rpm']:.0f} rpm"
                + (" (fast rotor)" if fast else ""))
        x = {n: float(res[n][-1]) for n in dae.x_names if not dae.info[n].accumulator}
        change = _relative_change(perf, prev)
        torque_err = 0.0 if fuel_fixed else (perf["brake_torque_Nm"] - torque) / max(torque, 50.0)
        if fast and change < 20 * tol and abs(torque_err) < 20 * tol:
            real_cycles = 1  # settled with the fast rotor: go on with the real one
        elif not fast:
            real_cycles += 1
            if change < tol and abs(torque_err) < tol and real_cycles >= 2:
                converged = True
                break
        prev = perf
        if not fuel_fixed and cycle % hold == 0:
            fuel, slope = _secant_fuel(history, hold, fuel, slope, perf["brake_torque_Nm"] - torque)
        _wall_profiles(res, params, n_cylinders, x)
    perf = history[-1]
    full = steady_load_torque(params, sim.options, speed_rpm, 1.0)
    state = SteadyState(speed_rpm, (load_fraction if load_fraction is not None else
                                    perf["brake_torque_Nm"] / full),
                        fuel, x, {k: perf[k] for k in perf if k not in ("cycle", "turbo_inertia")},
                        cycle, converged, history, _time.perf_counter() - started, res,
                        dae=dae, cylinders=cyl_names, options=sim.options)
    if res is not None:
        state.start_speed_offset = start_speed_offset(res.t, res["crank.flange.tau"],
                                                      v("crankshaft.total_inertia"))
        # the rotor inertia the last cycle ran with (reduced while the rotor is helped along)
        state.turbo_inertia = J
    return state


#: the figures whose cycle-to-cycle change decides convergence
_SETTLING = ("brake_torque_Nm", "boost_pressure_bar", "turbocharger_speed_rpm",
             "exhaust_temperature_K")


def _relative_change(perf, prev):
    if not prev:
        return math.inf
    return max(abs(perf[k] - prev[k]) / max(abs(prev[k]), 1.0) for k in _SETTLING)


def _secant_fuel(history, hold, fuel, slope, torque_error):
    """Secant step on the fuel, the slope refreshed from the last two updates."""
    if len(history) > hold and abs(history[-1]["fuel_mg"] - history[-1 - hold]["fuel_mg"]) > 1e-3:
        df = (history[-1]["fuel_mg"] - history[-1 - hold]["fuel_mg"]) * 1e-6
        dT = history[-1]["brake_torque_Nm"] - history[-1 - hold]["brake_torque_Nm"]
        if dT / df > 0.2 * slope:
            slope = dT / df
    return max(fuel - torque_error / slope, 1e-6), slope
