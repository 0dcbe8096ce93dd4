"""Derivatives through the engine model, taken by CasADi (IDAS forward sensitivities).

The same flat DAE that is simulated is differentiated: a parameter chosen free
at flattening stays symbolic, the cycle integrators are chained symbolically,
and CasADi differentiates the chain.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

from engine_model.core.flatten import flatten
from engine_model.core.simulate import build_integrator, input_segments
from engine_model.engine.assembly import RPM, build_engine
from engine_model.fuel.fuel_pump import rack_for_fuel


def transient_final_speed(params, steady, name, *, speed_rpm, load_initial, load_final, cycles=2,
                          rtol=1e-8, atol=1e-10):
    """Function value -> (final crank speed [rad/s], its derivative) for free parameter ``name``.

    The run is the load step of :func:`.transient.run_transient` (constant
    governor setting, step to ``load_final`` at t = 0) over ``cycles`` chunks of
    one cycle at the initial speed, started from the steady state ``steady``.
    """
    v = params.value
    w0 = speed_rpm * RPM
    rack0 = rack_for_fuel(steady.fuel_per_cylinder_kg, w0, v("fuel_pump.map.rack")[0],
                          v("fuel_pump.map.fuel")[-1], v("fuel_pump.reference_speed"))
    model = build_engine(params, mode="transient", speed_rpm=speed_rpm,
                         fuel0=steady.fuel_per_cylinder_kg, rack0=rack0,
                         load_fraction0=load_initial)
    dae = flatten(model, free=[name])
    x0 = {k: val for k, val in steady.x0.items() if k in dae.info and dae.info[k].kind == "state"}
    x0.update({"crank.w": w0, "crank.phi": 0.0, "governor.s": 1.0 - rack0, "governor.s_dot": 0.0})
    period = 4 * math.pi / w0
    F, xn, zn = build_integrator(dae, [0.0, period], rtol=rtol, atol=atol,
                                 options={"fsens_err_con": True})
    p = ca.MX.sym("p")
    x = ca.DM(dae.x0(x0) / xn)
    u = input_segments(dae, {"load_fraction.value": load_final}, 1)
    z = dae.z0() / zn
    for _ in range(cycles):
        out = F(x0=x, z0=z, p=p, u=u)
        x = out["xf"][:, -1]
        z = out["zf"][:, -1]
    k = dae.x_names.index("crank.w")
    w_final = x[k] * xn[k]
    return ca.Function("final_speed", [p], [w_final, ca.jacobian(w_final, p)])


def steady_brake_torque(params, state, name, *, speed_rpm, rtol=1e-8, atol=1e-10):
    """Function value -> (cycle-mean brake torque [N m], derivative) at the steady state ``state``.

    One cycle of the dynamometer engine from the converged periodic state, with
    parameter ``name`` symbolic; the mean torque is the trapezoid over the
    cycle's output grid.  Parameters that change the periodic state itself
    enter through the state's sensitivity over that cycle.
    """
    model = build_engine(params, mode="dyno", speed_rpm=speed_rpm,
                         fuel0=state.fuel_per_cylinder_kg)
    dae = flatten(model, free=[name])
    period = 4 * math.pi / (speed_rpm * RPM)
    grid = np.linspace(0.0, period, 181)
    F, xn, zn = build_integrator(dae, grid, rtol=rtol, atol=atol)
    p = ca.MX.sym("p")
    xv = dae.x0({k: val for k, val in state.x0.items() if k in dae.info
                 and dae.info[k].kind == "state"})
    u = input_segments(dae, {"fuel_cmd.value": state.fuel_per_cylinder_kg}, grid.size - 1)
    out = F(x0=xv / xn, z0=dae.z0() / zn, p=p, u=u)
    X = ca.horzcat(ca.DM(xv), out["xf"] * ca.DM(xn))
    Z = ca.horzcat(ca.DM(dae.z0()), out["zf"] * ca.DM(zn))
    U = ca.horzcat(ca.DM(u[:, :1]), ca.DM(u))
    fout = dae.output_function(["crank.flange.tau"]).map(grid.size)
    tau = fout(ca.DM(grid).T, X, Z, ca.repmat(p, 1, grid.size), U)
    # periodic integrand on a uniform grid: the right-endpoint sum is the trapezoid rule,
    # and it avoids the first point, whose algebraic variables are only a guess
    dt = np.diff(grid)
    mean = ca.sum2(tau[:, 1:] * ca.DM(dt).T) / period
    return ca.Function("brake_torque", [p], [mean, ca.jacobian(mean, p)])
