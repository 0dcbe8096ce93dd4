"""A changed parameter file takes effect in the drivers too (issue 12, acceptance 3).

The component-level checks are in tests/unit/parameters/test_defaults_once.py; here the
steady-state solver's own uses: the LHV in the indicated efficiency and the crank radius in
the swept volume behind bmep and imep (the solver once had its own ``LHV = 42.5e6``).
"""
from __future__ import annotations

import re
import shutil
import warnings

import pytest

from engine_model.crank import kinematics as kin
from engine_model.engine.options import ModelOptions
from engine_model.parameters import (
    DEFAULT_ENGINE_FILE,
    ConfigWarning,
    load_parameter_set,
)
from engine_model.simulation import Simulation, SolverSettings


def _copy_with(tmp_path, changes):
    text = DEFAULT_ENGINE_FILE.read_text()
    for key, old, new in changes:
        text, n = re.subn(rf"^{key} = {{ value = {re.escape(old)},", f"{key} = {{ value = {new},",
                          text, count=1, flags=re.M)
        assert n == 1, key
    path = tmp_path / "engine.toml"
    shutil.copy(DEFAULT_ENGINE_FILE, path)
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConfigWarning)  # stale copies of computed keys
        return load_parameter_set(path)


@pytest.fixture(scope="module")
def steady_changed(tmp_path_factory):
    P = _copy_with(tmp_path_factory.mktemp("e"), [("lhv", "42.5", "44.0"),
                                                   ("crank_radius", "90.0", "91.0"),
                                                   ("stroke", "180.0", "182.0")])
    # one rough cycle of the single-cylinder engine is enough: the figures are computed from
    # whatever cycle was run
    sim = Simulation(P, ModelOptions(cylinders_active=1), SolverSettings(steady_max_cycles=1))
    return P, sim.steady(1180.0, 0.5)


def test_steady_efficiency_uses_the_files_lhv(steady_changed):
    P, st = steady_changed
    perf = st.performance
    swept = kin.swept_volume(P.value("geometry.bore"), P.value("geometry.crank_radius"))
    work = perf["imep_bar"] * 1e5 * swept
    fuel = perf["fuel_per_cylinder_mg"] * 1e-6
    assert P.value("combustion.lhv") == pytest.approx(44.0e6)
    assert perf["indicated_efficiency"] == pytest.approx(work / (fuel * 44.0e6), rel=1e-9)
    # the packaged value would give a different number (the check can fail)
    assert perf["indicated_efficiency"] != pytest.approx(work / (fuel * 42.5e6), rel=1e-3)


def test_steady_bmep_uses_the_files_crank_radius(steady_changed):
    P, st = steady_changed
    perf = st.performance
    swept = kin.swept_volume(P.value("geometry.bore"), 0.091)
    assert perf["bmep_bar"] == pytest.approx(4 * 3.141592653589793 * perf["brake_torque_Nm"]
                                             / swept / 1e5, rel=1e-9)
