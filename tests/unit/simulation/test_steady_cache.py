"""The steady-state cache: a second solve of the same point comes from disk, anything that
changes the solution changes the key, and a damaged entry is solved again."""
from __future__ import annotations

import pytest

from engine_model.analysis.balances import steady_balances
from engine_model.engine.options import ModelOptions
from engine_model.parameters import load_parameter_set
from engine_model.simulation import Simulation, SolverSettings, steady_cache
from engine_model.simulation import steady as steady_module


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv(steady_cache.ENV_DIR, str(tmp_path))
    monkeypatch.setenv(steady_cache.ENV_SWITCH, "1")
    return tmp_path


@pytest.fixture(scope="module")
def sim():
    # one rough cycle of the single-cylinder engine: what is cached does not depend on it
    return Simulation(load_parameter_set(), ModelOptions(cylinders_active=1),
                      SolverSettings(steady_max_cycles=1, steady_cache=True))


def test_a_second_solve_comes_from_the_cache(cache, sim, monkeypatch):
    first = sim.steady(1180.0, 0.5)
    assert len(list(cache.glob("*.pickle"))) == 1
    calls = []
    monkeypatch.setattr(steady_module, "solve_steady", lambda *a, **k: calls.append(a))
    again = sim.steady(1180.0, 0.5)
    assert calls == []  # not solved again
    assert again.x0 == first.x0 and again.performance == first.performance
    assert again.dae is None  # the DAE is rebuilt where needed:
    assert steady_balances(again, sim.parameters) == steady_balances(first, sim.parameters)


def test_what_changes_the_solution_changes_the_key(sim):
    base = steady_cache.key(sim, {"speed_rpm": 1180.0, "load_fraction": 0.5})
    other_point = steady_cache.key(sim, {"speed_rpm": 1180.0, "load_fraction": 0.6})
    other_param = steady_cache.key(sim.with_changes(parameters=sim.parameters.override(
        "friction.chen_flynn.alpha", 1.2e4)), {"speed_rpm": 1180.0, "load_fraction": 0.5})
    other_tol = steady_cache.key(sim.with_changes(solver=sim.solver.replace(rtol=1e-7)),
                                 {"speed_rpm": 1180.0, "load_fraction": 0.5})
    other_model = steady_cache.key(sim.with_changes(options=sim.options.replace(
        friction="detailed")), {"speed_rpm": 1180.0, "load_fraction": 0.5})
    keys = {base, other_point, other_param, other_tol, other_model}
    assert len(keys) == 5
    assert base == steady_cache.key(sim, {"load_fraction": 0.5, "speed_rpm": 1180.0})


def test_a_damaged_entry_is_solved_again(cache, sim, capsys):
    sim.steady(1180.0, 0.5)
    (entry,) = cache.glob("*.pickle")
    entry.write_bytes(b"not a pickle")
    state = sim.steady(1180.0, 0.5)
    assert state.cycles >= 1 and state.dae is not None  # solved, not loaded
    assert "could not be read" in capsys.readouterr().err


def test_off_when_the_environment_says_so(tmp_path, sim, monkeypatch):
    monkeypatch.setenv(steady_cache.ENV_DIR, str(tmp_path))
    monkeypatch.setenv(steady_cache.ENV_SWITCH, "0")
    sim.steady(1180.0, 0.5)
    assert not list(tmp_path.glob("*.pickle"))
