"""The six-cylinder engine: steady point, short transient, derivatives (issue 4)."""

import numpy as np
import pytest

from engine_model.analysis.cycles import cycle_table
from engine_model.core.constants import RPM
from engine_model.engine.assembly import full_load_torque
from engine_model.parameters import load_parameter_set
from engine_model.simulation import Simulation, SolverSettings

SPEED = 1180.0


@pytest.fixture(scope="module")
def params():
    return load_parameter_set()


@pytest.fixture(scope="module")
def sim(params):
    return Simulation(params)


@pytest.fixture(scope="module")
def steady_10(sim):
    return sim.steady(SPEED, 0.10)


def test_steady_point_meets_its_load_and_conserves_mass(params, sim):
    st = sim.steady(SPEED, 0.75)
    perf = st.performance
    print({k: round(v, 4) for k, v in perf.items()})
    assert st.converged
    target = 0.75 * full_load_torque(params, SPEED * RPM)
    assert abs(perf["brake_torque_Nm"] - target) < 2e-3 * target
    # over a steady cycle, air in plus fuel equals exhaust out (acceptance 4)
    assert abs(perf["mass_balance_error"]) < 1e-3
    assert 190.0 < perf["bsfc_g_per_kWh"] < 240.0
    assert perf["air_fuel_ratio"] > 20.0
    assert perf["boost_pressure_bar"] > 1.2
    assert perf["compressor_out_of_map"] == 0.0 and perf["turbine_out_of_map"] == 0.0


def test_short_load_step_transient(params, sim, steady_10):
    res = sim.transient(speed_rpm=SPEED, load_initial=0.10, load_profile=lambda t: 0.75,
                        cycles=5, steady=steady_10, log=lambda m: None)
    assert res.complete
    rows = cycle_table(res)[:5]
    assert len(rows) >= 4
    speeds = [r["speed_rpm"] for r in rows]
    assert speeds[0] < SPEED and min(speeds) < SPEED - 10.0  # the speed droops
    assert rows[-1]["boost_bar"] > rows[0]["boost_bar"] + 0.05  # the turbocharger spools up
    assert rows[-1]["rack"] > rows[0]["rack"]  # the governor opens the rack
    fuel_cols = [k for k in rows[0] if k.startswith("fuel_cyl")]
    assert len(fuel_cols) == 6
    for r in rows[:3]:
        fuels = np.array([r[k] for k in fuel_cols])
        assert np.ptp(fuels) > 0.5, fuels  # cylinders receive different fuel in the same cycle
    for k in fuel_cols:  # and each one's fuelling changes from cycle to cycle
        assert abs(rows[1][k] - rows[0][k]) > 0.1
    for r in rows:
        assert abs(r["mass_balance_error"]) < 1e-3
        assert r["energy_balance_error"] < 5e-3


@pytest.mark.slow
def test_derivative_of_transient_final_speed_wrt_total_inertia(sim, steady_10):
    """About 3 minutes on 2 cores: two cycles of 250 states with forward sensitivities."""
    # tight tolerances: the central difference below must resolve the derivative
    tight = sim.with_changes(solver=SolverSettings(rtol=1e-8, atol=1e-10))
    f = tight.final_speed_derivative(steady_10, "crank.J", speed_rpm=SPEED, load_initial=0.10,
                                   load_final=0.75, cycles=2)
    J = 15.6
    w, dw = (float(v) for v in f(J))
    h = 0.05
    fd = (float(f(J + h)[0]) - float(f(J - h)[0])) / (2 * h)
    print(f"final speed {w / RPM:.3f} rpm, dw/dJ CasADi {dw:.6g}, central FD {fd:.6g} (rad/s)/(kg m^2)")
    assert abs(dw) > 1e-3  # the inertia matters for the speed after the step
    assert abs(dw - fd) < 0.01 * abs(fd)


@pytest.mark.slow
def test_derivative_of_steady_brake_torque_wrt_chen_flynn_alpha(params, sim):
    """About 2 minutes on 2 cores.  Through CasADi at the converged steady state, against central differences of the
    steady-state solver itself (re-solved at alpha +- h)."""
    fuel = 1.2e-4
    st = sim.steady(SPEED, fuel=fuel)
    alpha = params.value("friction.chen_flynn.alpha")
    tight = sim.with_changes(solver=SolverSettings(rtol=1e-8, atol=1e-10))
    f = tight.steady_torque_derivative(st, "friction.alpha", speed_rpm=SPEED)
    T, dT = (float(v) for v in f(alpha))
    h = 0.02e5
    def shifted(d):
        return Simulation(params.override("friction.chen_flynn.alpha", alpha + d))

    plus = shifted(h).steady(SPEED, fuel=fuel, x0=st.x0)
    minus = shifted(-h).steady(SPEED, fuel=fuel, x0=st.x0)
    fd = (plus.performance["brake_torque_Nm"] - minus.performance["brake_torque_Nm"]) / (2 * h)
    print(f"brake torque {T:.3f} N m (solver {st.performance['brake_torque_Nm']:.3f}); "
          f"dT/dalpha CasADi {dT:.6g}, FD of the steady solver {fd:.6g} N m/Pa")
    assert abs(T - st.performance["brake_torque_Nm"]) < 1e-3 * T
    assert abs(dT - fd) < 0.01 * abs(fd)
