"""Droop sensitivities (issue 15): the parameter directions, the cycle-end crossings, and
(slow) the derivatives against central finite differences of plain runs."""
from __future__ import annotations

import math

import numpy as np
import pytest

from engine_model.engine.assembly import build_engine
from engine_model.engine.options import ModelOptions
from engine_model.parameters import load_parameter_set
from engine_model.simulation.droop_sensitivity import (
    DEFAULT_PARAMETERS,
    SensitivityError,
    _crossings,
    parameter_directions,
)


@pytest.fixture(scope="module")
def params():
    return load_parameter_set()


def _model(params, **options):
    return build_engine(params, ModelOptions(**options), mode="transient", speed_rpm=1180.0,
                        fuel0=6e-5, rack0=0.3, load_fraction0=0.1)


@pytest.mark.parametrize("friction", ["mean_fmep", "detailed"])
def test_every_default_parameter_reaches_the_model(params, friction):
    model = _model(params, friction=friction)
    for name in DEFAULT_PARAMETERS[friction]:
        d = parameter_directions(model, name)
        assert d, name
        if name.startswith("friction.") and friction == "detailed" and "chen_flynn" not in name:
            # a per-cylinder friction constant: tied over the six cylinders
            assert len(d) == 6, (name, d)


def test_mean_fmep_constants_do_not_act_with_detailed_friction(params):
    # the Chen-Flynn component only computes a comparison there (active = 0)
    assert parameter_directions(_model(params, friction="detailed"),
                                "friction.chen_flynn.alpha") == []


def test_total_inertia_direction_keeps_the_split(params):
    for shaft in ("two_mass", "chain"):
        d = parameter_directions(_model(params, crankshaft=shaft), "crankshaft.total_inertia")
        assert not any(p.startswith("turbo") for p, _, _ in d)
        assert sum(w for _, _, w in d) == pytest.approx(1.0, rel=1e-12)
        J = {p: w for p, _, w in d}
        # weights proportional to the inertias: J_i / J_total
        assert J["load_inertia"] == pytest.approx(params.value("crankshaft.brake_inertia")
                                                  / params.value("crankshaft.total_inertia"))


def test_cycle_end_crossings_by_linear_interpolation():
    t = np.linspace(0.0, 0.1, 11)
    phi = 4 * math.pi * 1.5 * t / 0.1  # 1.5 cycles in the chunk
    out = _crossings(t, phi, 1, 5)
    assert [k for k, _, _ in out] == [1]
    k, i, f = out[0]
    assert t[i] + f * (t[i + 1] - t[i]) == pytest.approx(0.1 / 1.5, rel=1e-12)
    assert _crossings(t, phi, 2, 5) == []
    assert _crossings(t, phi + 4 * math.pi, 2, 2) == [(2, *out[0][1:])]


def test_unused_parameter_is_refused(params):
    from engine_model.simulation import Simulation, SolverSettings
    from engine_model.simulation.droop_sensitivity import droop_sensitivities

    sim = Simulation(params, ModelOptions(friction="mean_fmep"), SolverSettings())
    with pytest.raises(SensitivityError, match="friction.oil.vogel.C"):
        droop_sensitivities(sim, speed_rpm=1180.0, load_initial=0.1,
                            load_profile=lambda t: 0.75, cycles=1,
                            names=["friction.oil.vogel.C"], steady=_FakeSteady())


class _FakeSteady:
    """Just what the sensitivity needs before it integrates anything."""

    fuel_per_cylinder_kg = 6e-5
    speed_rpm = 1180.0


@pytest.mark.slow
@pytest.mark.parametrize("friction,names", [
    ("mean_fmep", ["friction.study.torque_scale", "friction.chen_flynn.alpha",
                   "crankshaft.total_inertia"]),
    ("detailed", ["friction.oil.temperature", "friction.rings.stribeck.C",
                  "friction.bearings.main.clearance"]),
])
def test_derivatives_match_central_differences(params, friction, names, monkeypatch):
    """Two cycles of the 10 -> 75 % step, rtol 1e-7: every cycle's mean-speed derivative
    against a central difference of two plain runs from the same (held) start, 2 %."""
    from engine_model.analysis.cycles import cycle_table
    from engine_model.simulation import Simulation, SolverSettings
    from engine_model.simulation.droop_sensitivity import droop_sensitivities
    from engine_model.simulation.transient import run_transient

    monkeypatch.setenv("ENGINE_MODEL_COMPILE", "1")
    cycles = 2
    sim = Simulation(params, ModelOptions(friction=friction),
                     SolverSettings(compiled="auto", rtol=1e-7, atol=1e-9))
    steady = sim.steady(1180.0, 0.10)
    res = droop_sensitivities(sim, speed_rpm=1180.0, load_initial=0.10,
                              load_profile=lambda t: 0.75, cycles=cycles, names=names,
                              steady=steady)

    def speeds(ps):
        r = run_transient(sim.with_changes(parameters=ps), speed_rpm=1180.0, load_initial=0.10,
                          load_profile=lambda t: 0.75, cycles=cycles, steady=steady,
                          trace="none", log=lambda m: None)
        return np.array([row["speed_rpm"] for row in cycle_table(r, ps)[:cycles]])

    np.testing.assert_allclose(res.speeds_rpm, speeds(params), atol=2e-3)
    for j, n in enumerate(names):
        if n == "crankshaft.total_inertia":
            keys = ("crankshaft.engine_inertia", "crankshaft.brake_inertia")
            rel = 1e-2

            def pert(sign, keys=keys, rel=rel):
                ps = params
                for k in keys:
                    ps = ps.override(k, params.value(k) * (1 + sign * rel))
                return ps
            h = rel * params.value("crankshaft.total_inertia")
        else:
            v = params.value(n)
            h = 2e-2 * abs(v)

            def pert(sign, n=n, v=v, h=h):
                return params.override(n, v + sign * h)
        fd = (speeds(pert(+1)) - speeds(pert(-1))) / (2 * h)
        np.testing.assert_allclose(res.speed_derivatives[:, j], fd, rtol=0.02,
                                   err_msg=f"d speed / d {n}")
