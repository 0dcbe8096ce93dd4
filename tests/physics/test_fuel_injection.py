"""The pump-line-nozzle system against conservation, the analytic wave delay and the
engine's fuel need (issue 16, acceptance 1-3).

One full-rack run at 1250 rpm over two pump cycles (the second starts from the residual
state the first left) serves the conservation, delay and calibration tests; each cycle
takes a few seconds uncompiled.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from engine_model.fuel import properties as fuel
from engine_model.fuel.injection import RPM, _crossing, simulate_injection
from engine_model.fuel.pump_line_nozzle import stored_excess
from engine_model.parameters import default_parameter_set


@pytest.fixture(scope="module")
def params():
    return default_parameter_set()


@pytest.fixture(scope="module")
def full_rack(params):
    return simulate_injection(params, rack=1.0, speed_rpm=1250.0, cycles=2, p_line=5e6)


def test_fuel_mass_is_conserved_per_injection(full_rack, params):
    """Plunger delivery = injected + spilled + change of the compression mass stored in
    pump chamber, valve holder, pipe and nozzle chamber, within 0.5 % of the injected
    mass, over each cycle's delivery stroke and over each whole cycle."""
    for inj, res in zip(full_rack.injections, full_rack.traces):
        assert inj.mass > 1e-4  # a real injection
        assert inj.displaced > 3 * inj.mass  # the spill carries the rest: all terms matter
        assert abs(inj.balance_error) < 5e-3, inj.row()
        # over the whole cycle the plunger is back at its base circle: 0 = I + S + dE
        D = res["fuel.pump.plunger.displaced"]
        S = res["fuel.pump.barrel.spilled"]
        I = res["fuel.nozzle.injected"]
        E = stored_excess(res, "fuel.", int(params.value("fuel_pump.detailed.pipe.cells")), params)
        whole = (D[-1] - D[0]) - (I[-1] - I[0]) - (S[-1] - S[0]) - (E[-1] - E[0])
        assert abs(whole) < 5e-3 * inj.mass


def test_the_residual_state_is_carried_to_the_next_cycle(full_rack):
    first, second = full_rack.traces
    for name in ("fuel.holder.p", "fuel.pipe.p[12]", "fuel.nozzle.y", "fuel.valve.x"):
        assert second[name][0] == pytest.approx(first[name][-1], rel=1e-9, abs=1e-12)
    assert full_rack.injections[1].residual_pressure > 1e6  # the line stays pressurised


def test_pressure_rise_delay_is_pipe_length_over_wave_speed(full_rack, params):
    """A wave leaves the pump end of the pipe and doubles on the closed needle: the nozzle
    chamber reaches twice the pump end's pressure rise L / a later, with a = sqrt(K / rho)
    of the fuel at the residual pressure (checked before the reflection returns)."""
    res = full_rack.traces[0]
    t, pa, pb = res.t, res["fuel.holder.p"], res["fuel.nozzle_chamber.p"]
    rho0 = params.value("injection.fuel_density")
    K0 = params.value("fuel_pump.detailed.fuel.bulk_modulus")
    K1 = params.value("fuel_pump.detailed.fuel.bulk_modulus_slope")
    L = params.value("fuel_pump.detailed.pipe_length")
    a = fuel.wave_speed(pa[0], rho0, K0, K1)
    rise = 5e5  # 5 bar: the front, well before the 2 L / a return
    t1 = _crossing(t, pa, pa[0] + rise)
    t2 = _crossing(t, pb, pb[0] + 2 * rise)
    assert t2 - t1 == pytest.approx(L / a, rel=0.10)
    assert t2 - t1 < 2 * L / a


def test_full_rack_fuel_is_what_the_engine_needs(full_rack, params):
    """Full rack at 1250 rpm within 5 % of the fuel for 1520 N m: the 190 mg per cylinder
    and cycle of the pump map at its reference speed (engine-data.md section 2, the map's
    full-load stop), which the grade-D effective stroke at full rack is calibrated to."""
    assert params.value("fuel_pump.reference_speed") == pytest.approx(1250 * RPM)
    need = params.value("fuel_pump.map.fuel")[-1]
    assert params.value("fuel_pump.map.rack")[-1] == 1.0
    second = full_rack.injections[1]
    assert second.mass == pytest.approx(need, rel=0.05)
    # the pump's static timing (grade D) is set to the engine's dynamic timing table
    soi = np.interp(1250 * RPM, params.value("injection.timing.speed"),
                    params.value("injection.timing.start"))
    assert math.degrees(second.start) == pytest.approx(math.degrees(soi), abs=1.5)
    assert 3e7 < second.peak_pressure < 1.2e8  # 300-1200 bar: a pump-line-nozzle system


def test_injected_mass_rises_with_the_rack(params):
    masses = [simulate_injection(params, rack=r, speed_rpm=1250.0, p_line=5e6).injections[0].mass
              for r in (0.4, 0.7, 1.0)]
    assert np.all(np.diff(masses) > 0), masses
    assert masses[0] > 0
