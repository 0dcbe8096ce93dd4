"""Unit checks of the cylinder formulas against independent references.

Each reference is written out here (analytic solutions, the published formula in
plain NumPy, hand-evaluated numbers, SciPy integrators), never taken from the
module under test.
"""
from __future__ import annotations

import inspect
import math

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq

from engine_model.cylinder import (
    combustion,
    heat_transfer,
    params,
    turbulence,
    valves,
    wall,
)

DEG = math.pi / 180.0
CYCLE = 4.0 * math.pi
P = params.value


# ------------------------------------------------------------------------------- wall ----

def _wall_args(part):
    return dict(thickness=P(f"wall.{part}.thickness"), conductivity=P(f"wall.{part}.conductivity"),
                density=P(f"wall.{part}.density"), heat_capacity=P(f"wall.{part}.heat_capacity"),
                h_out=P(f"wall.{part}.h_out"), t_out=P(f"wall.{part}.t_out"))


def _affine_wall_system(n, q_in, grading, **args):
    """Matrix M and vector b with dT/dt = M T + b, read off the (affine) model by probing."""
    def rates(t):
        return np.asarray(wall.wall_node_rates(np.asarray(t, float), q_in, grading=grading, **args))
    b = rates(np.zeros(n))
    m = np.column_stack([rates(np.eye(n)[j]) - b for j in range(n)])
    return m, b


@pytest.mark.parametrize("part,grading", [("liner", 1.0), ("piston", 1.0), ("head", 1.6)])
def test_wall_steady_state_is_series_resistance(part, grading):
    args = _wall_args(part)
    n, q = 9, 1.2e6
    m, b = _affine_wall_system(n, q, grading, **args)
    t_steady = np.linalg.solve(m, -b)
    # analytic: T_outer = T_c + q/h, T_inner = T_outer + q L/k, linear in between
    t_outer = args["t_out"] + q / args["h_out"]
    t_inner = t_outer + q * args["thickness"] / args["conductivity"]
    x = np.array(wall.node_positions(n, args["thickness"], grading))
    expected = t_inner - (t_inner - t_outer) * x / args["thickness"]
    assert t_steady[0] == pytest.approx(t_inner, abs=1e-9)
    assert t_steady[-1] == pytest.approx(t_outer, abs=1e-9)
    np.testing.assert_allclose(t_steady, expected, atol=1e-9)
    assert wall.wall_steady_state(q, args["thickness"], args["conductivity"], args["h_out"],
                                  args["t_out"]) == pytest.approx((t_inner, t_outer), abs=1e-12)


def _slab_series(x_star, fo, bi, terms=60):
    """Plane wall, insulated at x* = 0, convection (Biot bi) at x* = 1, uniform start.

    theta* = sum C_n exp(-zeta_n^2 Fo) cos(zeta_n x*), zeta_n tan zeta_n = Bi,
    C_n = 4 sin zeta_n / (2 zeta_n + sin 2 zeta_n) (e.g. Incropera & DeWitt, section 5.5).
    """
    total = 0.0
    for i in range(terms):
        lo, hi = i * math.pi + 1e-12, i * math.pi + math.pi / 2 - 1e-12
        zeta = brentq(lambda z: z * math.tan(z) - bi, lo, hi, xtol=1e-15)
        c_n = 4.0 * math.sin(zeta) / (2.0 * zeta + math.sin(2.0 * zeta))
        total += c_n * math.exp(-zeta * zeta * fo) * math.cos(zeta * x_star)
    return total


@pytest.mark.parametrize("n_nodes,tol", [(41, 2e-4), (6, 1e-2)])
def test_wall_transient_matches_analytic_slab(n_nodes, tol):
    """Cooling of a uniformly hot liner with an adiabatic gas side (q_in = 0).

    Tolerance on theta* = (T - T_c)/(T_i - T_c) at the surfaces and mid-wall for
    Fo = 0.05-2: 2e-4 with 41 nodes (measured 8e-5: spatial discretisation only),
    1e-2 with the default 6 nodes (measured 6.2e-3).
    """
    args = _wall_args("liner")
    t_i = 520.0
    alpha = args["conductivity"] / (args["density"] * args["heat_capacity"])
    tau = args["thickness"] ** 2 / alpha
    bi = args["h_out"] * args["thickness"] / args["conductivity"]
    sol = solve_ivp(lambda t, y: np.asarray(wall.wall_node_rates(y, 0.0, **args)),
                    (0.0, 2.0 * tau), np.full(n_nodes, t_i), method="Radau",
                    rtol=1e-10, atol=1e-10, dense_output=True)
    worst = 0.0
    for fo in (0.05, 0.1, 0.3, 1.0, 2.0):
        y = sol.sol(fo * tau)
        for node, x_star in ((0, 0.0), (n_nodes // 2, None), (n_nodes - 1, 1.0)):
            if x_star is None:
                x_star = wall.node_positions(n_nodes, args["thickness"])[node] / args["thickness"]
            theta_model = (y[node] - args["t_out"]) / (t_i - args["t_out"])
            worst = max(worst, abs(theta_model - _slab_series(x_star, fo, bi)))
    assert worst < tol


def test_wall_energy_conservation_over_a_run():
    """Heat in = change of stored heat + heat out, with a pulsed gas-side flux (SX path)."""
    args = _wall_args("piston")
    n = 7
    temps = ca.SX.sym("T", n)
    t = ca.SX.sym("t")
    # combustion-like flux pulses every 0.1 s plus a small negative part (intake)
    q_in = 3.0e6 * ca.exp(-((ca.sin(math.pi * t / 0.1)) ** 2) / 0.01) - 1.0e5
    rates = wall.wall_node_rates(temps, q_in, grading=1.3, **args)
    q_out = wall.wall_outer_flux(temps, args["h_out"], args["t_out"])
    f = ca.Function("f", [t, temps], [ca.vertcat(rates, q_in, q_out)])
    y0 = np.concatenate([np.linspace(480.0, 420.0, n), [0.0, 0.0]])
    sol = solve_ivp(lambda tt, y: np.asarray(f(tt, y[:n])).ravel(), (0.0, 3.0), y0,
                    method="LSODA", rtol=1e-10, atol=1e-8, max_step=2e-3)
    y_end = sol.y[:, -1]
    stored = (wall.wall_stored_energy(y_end[:n], args["thickness"], args["density"],
                                      args["heat_capacity"], grading=1.3)
              - wall.wall_stored_energy(y0[:n], args["thickness"], args["density"],
                                        args["heat_capacity"], grading=1.3))
    heat_in, heat_out = y_end[n], y_end[n + 1]
    assert heat_in > 1e5  # the run really moved heat (J/m^2)
    assert stored + heat_out == pytest.approx(heat_in, rel=1e-7)


# -------------------------------------------------------------------------- injection ----

_INJ = [
    (1.9e-4, -12.0 * DEG, 25.0 * DEG),   # full load, straddles phi = 0
    (3.0e-5, 700.0 * DEG, 8.0 * DEG),    # small, written as an angle of the previous cycle
    (5.0e-6, -3.0 * DEG, 2.0 * DEG),     # pilot-like, flanks wider than the pulse
]


def _cycle_integral(f, lo):
    # split at many points so quad sees every feature of the narrow pulse
    edges = np.linspace(lo, lo + CYCLE, 721)
    return sum(quad(f, a, b, epsabs=1e-18, epsrel=1e-13, limit=200)[0]
               for a, b in zip(edges[:-1], edges[1:]))


@pytest.mark.parametrize("mass,start,duration", _INJ)
def test_injection_integral_is_injected_mass(mass, start, duration):
    for cycle_start in (0.0, 37 * CYCLE + 1.234):
        total = _cycle_integral(lambda p: combustion.injection_rate(p, mass, start, duration),
                                cycle_start)
        assert total == pytest.approx(mass, rel=1e-10, abs=0.0)


@pytest.mark.parametrize("mass,start,duration", _INJ)
def test_injection_periodic_and_smooth(mass, start, duration):
    phi = ca.SX.sym("phi")
    rate = combustion.injection_rate(phi, mass, start, duration)
    d1 = ca.jacobian(rate, phi)
    d2 = ca.jacobian(d1, phi)
    f = ca.Function("f", [phi], [rate, d1, d2])
    # periodicity at 0 / 4 pi and far down the run, values and derivatives
    for a in (0.0, 1.0, 2.0 * math.pi, start, start + duration):
        ref = [float(v) for v in f(a)]
        for k in (1, 25):
            got = [float(v) for v in f(a + k * CYCLE)]
            scale = [mass / duration, mass / duration / DEG, mass / duration / DEG ** 2]
            for g, r, s in zip(got, ref, scale):
                assert abs(g - r) <= 1e-9 * s
    # finite derivatives everywhere, including the wrap 360 deg away from the pulse
    grid = np.linspace(-CYCLE, 2 * CYCLE, 30001)
    out = np.array(f.map(grid.size)(grid))
    assert np.all(np.isfinite(out))
    assert out[0].min() >= 0.0
    # the first derivative is the derivative (central differences of the rate)
    h = 1e-6
    for p in np.linspace(start - 5 * DEG, start + duration + 5 * DEG, 41):
        fd = (float(f(p + h)[0]) - float(f(p - h)[0])) / (2 * h)
        assert fd == pytest.approx(float(f(p)[1]), rel=1e-5, abs=1e-6 * mass / duration / DEG)


def test_injected_fraction_is_the_running_integral():
    mass, start, duration = _INJ[0]
    f = lambda p: combustion.injection_rate(p, mass, start, duration)  # noqa: E731
    lo = start - 40 * DEG
    for p in np.array([-20.0, -10.0, 0.0, 5.0, 12.0, 30.0, 90.0, 120.0]) * DEG:
        running = quad(f, lo, p, epsabs=1e-22, epsrel=1e-12, limit=400,
                       points=[start, start + duration])[0]
        # the reset gate (180 deg after the pulse centre) costs 2e-9 at 120 deg
        tol = 1e-9 if p < 100 * DEG else 3e-9
        assert combustion.injected_mass(p, mass, start, duration) == pytest.approx(
            running, rel=tol, abs=1e-12 * mass)
    # reset: back to zero before the next injection, and periodic
    assert combustion.injected_fraction(start + 300 * DEG, start, duration) < 1e-9
    assert combustion.injected_fraction(5 * DEG + 3 * CYCLE, start, duration) == pytest.approx(
        combustion.injected_fraction(5 * DEG, start, duration), rel=1e-12)


# ------------------------------------------------------------------------------ valves ----

def _valve(kind):
    return (P(f"valves.{kind}.opens"), P(f"valves.{kind}.closes"), P(f"valves.{kind}.max_lift"))


@pytest.mark.parametrize("kind", ["inlet", "exhaust"])
def test_valve_lift_zero_outside_window(kind):
    opens, closes, lmax = _valve(kind)
    for cycle in (0, 11):
        base = cycle * CYCLE
        outside = np.linspace(closes, opens + CYCLE, 20001) + base
        lift = np.array([valves.valve_lift(p, opens, closes, lmax) for p in outside])
        assert np.all(lift >= 0.0)
        assert lift.max() <= 1e-9 * lmax


@pytest.mark.parametrize("kind", ["inlet", "exhaust"])
def test_valve_lift_periodic_and_peak_at_centre(kind):
    opens, closes, lmax = _valve(kind)
    centre = 0.5 * (opens + closes)
    grid = np.linspace(opens, closes, 4001)
    lift = np.array([valves.valve_lift(p, opens, closes, lmax) for p in grid])
    assert valves.valve_lift(centre, opens, closes, lmax) == pytest.approx(lmax, rel=1e-14, abs=0.0)
    assert abs(grid[np.argmax(lift)] - centre) <= (grid[1] - grid[0])
    assert lift.max() <= lmax * (1 + 1e-14)
    for p in grid[::97]:
        for k in (-3, 1, 40):
            assert valves.valve_lift(p + k * CYCLE, opens, closes, lmax) == pytest.approx(
                valves.valve_lift(p, opens, closes, lmax), rel=1e-9, abs=1e-12 * lmax)
    # a cam-like profile: area / (L_max x duration) near a cosine cam's 0.5
    area = quad(lambda p: valves.valve_lift(p, opens, closes, lmax), opens, closes, limit=200)[0]
    assert 0.45 < area / (lmax * (closes - opens)) < 0.6


def test_valve_lift_derivatives_are_derivatives():
    opens, closes, lmax = _valve("inlet")
    h = 1e-5
    lift = lambda p: valves.valve_lift(p, opens, closes, lmax)  # noqa: E731
    for p in np.linspace(opens + 5 * DEG, closes - 5 * DEG, 23):
        value, d1, d2 = valves.valve_lift_derivatives(p, opens, closes, lmax)
        assert value == pytest.approx(lift(p), rel=1e-14, abs=0.0)
        assert d1 == pytest.approx((lift(p + h) - lift(p - h)) / (2 * h), rel=1e-6,
                                   abs=1e-9 * lmax)
        assert d2 == pytest.approx((lift(p + h) - 2 * lift(p) + lift(p - h)) / h ** 2,
                                   rel=1e-3, abs=1e-5 * lmax)
    _, d1, d2 = valves.valve_lift_derivatives(0.5 * (opens + closes), opens, closes, lmax)
    assert abs(d1) < 1e-12 * lmax and d2 < 0.0
    # symbolic path returns SX
    phi = ca.SX.sym("phi")
    assert isinstance(valves.valve_lift_derivatives(phi, opens, closes, lmax)[2], ca.SX)


def test_valve_effective_area_limits():
    d_v, d_p, d_s = P("valves.inlet.diameter"), P("valves.inlet.port_diameter"), P(
        "valves.stem_diameter")
    assert valves.effective_flow_area(0.0, d_v, d_p, d_s) == 0.0
    small = 0.2e-3
    assert valves.geometric_flow_area(small, d_v, d_p, d_s) == pytest.approx(
        math.pi * d_v * small, rel=1e-6)
    big = 0.1
    assert valves.geometric_flow_area(big, d_v, d_p, d_s) == pytest.approx(
        math.pi / 4 * (d_p ** 2 - d_s ** 2), rel=1e-6)
    assert valves.discharge_coefficient(0.0, d_v) == pytest.approx(0.70, abs=2e-3)
    assert valves.discharge_coefficient(0.5 * d_v, d_v) == pytest.approx(0.60, abs=1e-4)


def test_event_angles_from_timing():
    angles = valves.event_angles(20 * DEG, 40 * DEG, 50 * DEG, 20 * DEG)
    assert np.allclose(np.array(angles) / DEG, [340.0, 580.0, 130.0, 380.0])


# -------------------------------------------------------------------------- turbulence ----

@pytest.mark.parametrize("form", ["log", "plain"])
def test_turbulence_free_decay_matches_analytic(form):
    k0, eps0, c2 = 60.0, 4.0e3, P("turbulence.C2")
    kwargs = dict(mass=3e-3, mdot_in=0.0, v_jet=0.0, length=0.02, rho_dot_over_rho=0.0,
                  C2=c2, C_L=0.0)

    def rhs(t, y):
        if form == "log":
            _, dlnk, dlneps = turbulence.turbulence_log_rates(0.0, y[0], y[1], **kwargs)
            return [dlnk, dlneps]
        _, dk, deps = turbulence.turbulence_rates(0.0, y[0], y[1], **kwargs)
        return [dk, deps]

    y0 = [math.log(k0), math.log(eps0)] if form == "log" else [k0, eps0]
    times = np.array([1e-3, 5e-3, 2e-2, 0.1])
    sol = solve_ivp(rhs, (0.0, times[-1]), y0, method="LSODA", rtol=1e-11, atol=1e-12,
                    t_eval=times)
    k_num = np.exp(sol.y[0]) if form == "log" else sol.y[0]
    eps_num = np.exp(sol.y[1]) if form == "log" else sol.y[1]
    # dk/dt = -eps, deps/dt = -C2 eps^2/k  =>  k = k0 (1 + t/tau)^-n, n = 1/(C2-1), tau = n k0/eps0
    n = 1.0 / (c2 - 1.0)
    tau = n * k0 / eps0
    np.testing.assert_allclose(k_num, k0 * (1 + times / tau) ** -n, rtol=1e-7)
    np.testing.assert_allclose(eps_num, eps0 * (1 + times / tau) ** (-n - 1), rtol=1e-7)


def test_turbulence_length_limiter():
    """l = k^1.5/eps > L: ln eps relaxes towards ln(k^1.5/L) at C_L sqrt(k)/L; off for l << L."""
    k, length = 50.0, 0.02
    eps = k ** 1.5 / (math.e ** 2 * length)  # l = e^2 L
    args = dict(mass=1e-3, mdot_in=0.0, v_jet=0.0, length=length, rho_dot_over_rho=0.0)
    _, _, with_lim = turbulence.turbulence_log_rates(0.0, math.log(k), math.log(eps), **args)
    _, _, without = turbulence.turbulence_log_rates(0.0, math.log(k), math.log(eps), C_L=0.0,
                                                     **args)
    # softplus_0.05(2) = 2 + 0.05 ln(1 + e^-40)
    assert with_lim - without == pytest.approx(math.sqrt(k) / length * 2.0, rel=1e-12)
    eps_small_l = k ** 1.5 / (0.2 * length)  # l = L/5
    _, _, a = turbulence.turbulence_log_rates(0.0, math.log(k), math.log(eps_small_l), **args)
    _, _, b = turbulence.turbulence_log_rates(0.0, math.log(k), math.log(eps_small_l), C_L=0.0,
                                              **args)
    assert abs(a - b) < 1e-10 * abs(b)
    # the plain and log forms agree
    _, dk, deps = turbulence.turbulence_rates(3.0, k, eps, 1e-3, 0.01, 80.0, length, -20.0)
    _, dlnk, dlneps = turbulence.turbulence_log_rates(3.0, math.log(k), math.log(eps), 1e-3,
                                                      0.01, 80.0, length, -20.0)
    assert dk == pytest.approx(k * dlnk, rel=1e-12)
    assert deps == pytest.approx(eps * dlneps, rel=1e-12)


def test_turbulence_rapid_compression_scaling():
    """Without dissipation, inflow or mean flow, k ~ rho^(2/3) and eps ~ rho^(4/3)."""
    rate = 50.0  # 1/s, d ln rho/dt
    _, dlnk, dlneps = turbulence.turbulence_log_rates(0.0, math.log(10.0), math.log(1e-12),
                                                      1e-3, 0.0, 0.0, 0.02, rate, C_L=0.0)
    assert dlnk == pytest.approx(2.0 / 3.0 * rate, rel=1e-9)
    assert dlneps == pytest.approx(4.0 / 3.0 * rate, rel=1e-6)


# ------------------------------------------------------------------- Whitehouse-Way ----

def test_whitehouse_way_integration_matches_written_out_formula():
    """Constant p_O2, T and speed: CasADi CVODES on the model vs SciPy on the formula."""
    K, Kp, act, x, m = (P("combustion.K"), P("combustion.K_prime"), P("combustion.act0"),
                        P("combustion.x"), P("combustion.m"))
    p_o2, temp, rpm = 14.0e5, 900.0, 1200.0
    omega = rpm * 2 * math.pi / 60
    mass, start, duration = 1.5e-4, -12 * DEG, 25 * DEG
    phi0 = -40 * DEG
    t_end = (150 * DEG - phi0) / omega

    # model: states (m_u, m_r, m_b), m_i in closed form
    t = ca.SX.sym("t")
    y = ca.SX.sym("y", 3)
    phi = phi0 + omega * t
    m_i = combustion.injected_mass(phi, mass, start, duration)
    mdot_inj = omega * combustion.injection_rate(phi, mass, start, duration)
    prep = combustion.preparation_rate_per_time(m_i, y[0], p_o2, omega, K, x, m)
    react = combustion.reaction_rate_per_time(y[1], p_o2, temp, Kp, act)
    dy = ca.vertcat(*combustion.fuel_state_derivatives(mdot_inj, prep, react, y[0], y[1]))
    times = np.linspace(0.0, t_end, 41)[1:]
    integ = ca.integrator("ww", "cvodes", {"x": y, "t": t, "ode": dy}, 0.0, times,
                          {"abstol": 1e-16, "reltol": 1e-10, "max_num_steps": 100000})
    model = np.array(integ(x0=[0.0, 0.0, 0.0])["xf"])

    # reference: the published formulas, per crank angle, in plain NumPy; m_i integrated
    def ref_rhs(tt, z):
        mi, mu, mr, mb = z
        ph = phi0 + omega * tt
        p_bar = p_o2 / 1e5
        prep_angle = K * max(mi, 0.0) ** (1 - x) * max(mu, 0.0) ** x * p_bar ** m
        react_angle = Kp * p_bar / (rpm * math.sqrt(temp)) * math.exp(-act / temp) * mr
        inj_angle = combustion.injection_rate(ph, mass, start, duration)  # the input shape
        return [omega * inj_angle, omega * (inj_angle - prep_angle),
                omega * (prep_angle - react_angle), omega * react_angle]

    ref = solve_ivp(ref_rhs, (0.0, t_end), [0.0] * 4, method="LSODA", rtol=1e-10,
                    atol=1e-16, t_eval=times, max_step=0.1 * DEG / omega)
    # model vs reference, each mass to 2e-6 of the injected mass
    # measured 3e-7: the regularised powers (1 ug) and the closed-form m_i vs its integral
    np.testing.assert_allclose(model, ref.y[1:], atol=2e-6 * mass)
    # everything injected, nearly all burnt by 150 deg ATDC at 900 K
    assert ref.y[0, -1] == pytest.approx(mass, rel=1e-8, abs=0.0)
    assert model[2, -1] > 0.99 * mass
    assert abs(model.sum(axis=0)[-1] - mass) < 1e-8 * mass


def test_sauter_mean_diameter_at_a_sample_point():
    # Hiroyasu-Kadota written out: 25.1 dp[MPa]^-0.135 rho^0.121 V[mm^3]^0.131 (um)
    dp_mpa, rho, v_mm3 = 80.0, 30.0, 100.0
    expected = 25.1 * dp_mpa ** -0.135 * rho ** 0.121 * v_mm3 ** 0.131 * 1e-6
    got = combustion.sauter_mean_diameter(dp_mpa * 1e6, rho, v_mm3 * 1e-9)
    assert got == pytest.approx(expected, rel=1e-6, abs=0.0)
    assert got == pytest.approx(38.33e-6, rel=1e-3, abs=0.0)  # hand-evaluated: 38.33 um
    # K ~ (1/SMD)^2.5: half the droplet size, 2^2.5 = 5.657 times the preparation constant
    assert combustion.preparation_constant(2.0, 20e-6, 40e-6) == pytest.approx(2.0 * 2 ** 2.5)


def test_activation_correction_eq1():
    assert combustion.activation_temperature(0.7, 1e4) == pytest.approx(1e4, rel=1e-14)
    assert combustion.activation_temperature(0.8, 1e4, 0.5, 0.3) == pytest.approx(
        1e4 * (0.8 / 0.5) ** 0.3, rel=1e-6)


def test_regularised_power_limits():
    assert combustion.reg_power(0.0, 0.5, 1e-9) == 0.0
    assert combustion.reg_power(1e-4, 0.5, 1e-9) == pytest.approx(1e-2, rel=1e-9)
    y = ca.SX.sym("y")
    slope = ca.Function("s", [y], [ca.jacobian(combustion.reg_power(y, 0.5, 1e-9), y)])
    assert float(slope(0.0)) == pytest.approx(1e-9 ** -0.5, rel=1e-12)


# ---------------------------------------------------------------------------- Annand ----

def test_annand_hand_evaluated_point():
    """T_g 1500 K, T_w 450 K, dT/dt 5e4 K/s, rho 20, u 5 m/s, D 0.14 m, mu 5e-5, k 0.09, 1200 rpm.

    By hand: Re = 2.8e5, Re^0.7 = 6501.46, k/D Re^b = 4179.51 W/(m^2 K);
    convection 0.5 x 1050 x 4179.51 = 2.19424e6, phase term 0.2/125.664 x 5e4 x 4179.51
    = 3.32595e5, radiation 3.27e-8 (1500^4 - 450^4) = 1.64203e5; total 2.69104e6 W/m^2.
    """
    omega = 1200 * 2 * math.pi / 60
    args = (1500.0, 450.0, 5.0e4, 20.0, 5.0, omega, 0.14, 0.09, 5.0e-5)
    q = heat_transfer.annand_heat_flux(*args, a=0.5, a_prime=0.2, b=0.7, c=3.27e-8)
    assert q == pytest.approx(2.69104e6, rel=2e-6)
    q0, q1 = heat_transfer.annand_flux_coefficients(*args[:2], *args[3:], a=0.5, a_prime=0.2)
    assert q0 == pytest.approx(2.19424e6 + 1.64203e5, rel=2e-6)
    assert q1 * 5.0e4 == pytest.approx(3.32595e5, rel=2e-6)
    steady = heat_transfer.annand_heat_flux_steady(1500.0, 450.0, 20.0, 5.0, 0.14, 0.09, 5e-5)
    assert steady == pytest.approx(q0, rel=1e-12)
    # per surface: three walls at one temperature reproduce Eq. 2 with A = 2 A_pist + pi D x
    areas = heat_transfer.surface_areas(0.14, 0.05)
    total, parts = heat_transfer.annand_heat_rate(1500.0, (450.0,) * 3, areas, 5.0e4, 20.0, 5.0,
                                                  omega, 0.14, 0.09, 5e-5)
    a_total = 2 * math.pi * 0.14 ** 2 / 4 + math.pi * 0.14 * 0.05
    assert total == pytest.approx(a_total * q, rel=1e-12)
    assert len(parts) == 3


def test_characteristic_speed():
    assert heat_transfer.characteristic_speed(24.0) == pytest.approx(4.0)
    assert heat_transfer.characteristic_speed(24.0, K=8.0, c_mean_flow=1.0) == pytest.approx(
        math.sqrt(32.0))


# -------------------------------------------------------------------------- defaults ----

def test_defaults_are_valid_parameters():
    # the cylinder's defaults are the packaged engine file's entries
    vals = params.values()
    assert len(vals) > 60
    for name in vals:
        p = params.lookup(None, name)
        assert p.name == name and p.meaning and p.source and p.unit
        assert p.grade in ("P", "L", "D", "derived")
    with pytest.raises(KeyError):
        params.values({"combustion.nonexistent": 1.0})
    with pytest.raises(ValueError):
        params.values({"combustion.x": 2.0})


def test_keyword_defaults_read_the_right_keys():
    # the formulas' keyword defaults are read from the packaged file; this checks that
    # each argument reads its own key (a swapped or mistyped name shows here)
    def kw(fn, name):
        return inspect.signature(fn).parameters[name].default

    pairs = [
        (combustion.preparation_rate, "x", "combustion.x"),
        (combustion.preparation_rate, "m", "combustion.m"),
        (combustion.preparation_rate, "mass_delta", "combustion.mass_delta"),
        (combustion.preparation_rate, "p_delta", "combustion.p_delta"),
        (combustion.reaction_rate, "omega_floor", "combustion.omega_floor"),
        (combustion.activation_temperature, "phi_floor", "combustion.phi_floor"),
        (combustion.injection_rate, "flank_width", "injection.flank_width"),
        (combustion.injected_fraction, "flank_width", "injection.flank_width"),
        (combustion.injection_rate, "gate_width", "injection.gate_width"),
        (combustion.injected_fraction, "reset_width", "injection.reset_width"),
        (combustion.sauter_mean_diameter, "delta_p_floor", "injection.delta_p_floor"),
        (combustion.sauter_mean_diameter, "volume_floor", "injection.volume_floor"),
        (valves.valve_lift, "beta", "valves.profile.beta"),
        (valves.valve_lift, "edge", "valves.profile.edge"),
        (valves.discharge_coefficient, "cd_low", "valves.cd.low_lift"),
        (valves.discharge_coefficient, "cd_high", "valves.cd.high_lift"),
        (valves.discharge_coefficient, "ld_transition", "valves.cd.ld_transition"),
        (valves.discharge_coefficient, "ld_width", "valves.cd.ld_width"),
        (valves.geometric_flow_area, "sharpness", "valves.area.sharpness"),
        (heat_transfer.annand_heat_flux, "a", "heat_transfer.a"),
        (heat_transfer.annand_heat_flux, "a_prime", "heat_transfer.a_prime"),
        (heat_transfer.annand_heat_flux, "b", "heat_transfer.b"),
        (heat_transfer.annand_heat_flux, "c", "heat_transfer.c"),
        (heat_transfer.annand_heat_flux, "omega_floor", "heat_transfer.omega_floor"),
        (turbulence.turbulence_rates, "C1", "turbulence.C1"),
        (turbulence.turbulence_rates, "C2", "turbulence.C2"),
        (turbulence.turbulence_rates, "C_beta", "turbulence.C_beta"),
        (turbulence.turbulence_rates, "jet_fraction", "turbulence.jet_fraction"),
        (turbulence.turbulence_rates, "C_L", "turbulence.C_L"),
        (turbulence.turbulence_log_rates, "limiter_width", "turbulence.limiter_width"),
        (turbulence.characteristic_length, "limit_fraction", "turbulence.length_limit_fraction"),
        (turbulence.characteristic_length, "eps", "turbulence.length_smoothing"),
    ]
    for fn, arg, name in pairs:
        assert kw(fn, arg) == P(name), (fn.__name__, arg, name)
