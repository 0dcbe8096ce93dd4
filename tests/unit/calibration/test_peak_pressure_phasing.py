"""The bounds and the duration rule of calibration/peak_pressure_phasing.py (the study that
checks whether the paper's 1-4 deg peak-pressure angle is reachable)."""
import importlib.util
import math
from pathlib import Path

import pytest

PATH = Path(__file__).resolve().parents[3] / "calibration" / "peak_pressure_phasing.py"
spec = importlib.util.spec_from_file_location("peak_pressure_phasing", PATH)
ppp = importlib.util.module_from_spec(spec)
spec.loader.exec_module(ppp)


def _figs(angle=2.5, delay=7.0, eta=0.45, pmax=120.0):
    return {pt: {"p_max_angle_deg": angle, "ignition_delay_deg": delay,
                 "indicated_efficiency": eta, "p_max_bar": pmax} for pt in ppp.POINTS}


def test_a_point_on_target_within_all_bounds_costs_nothing_and_counts():
    assert ppp.objective(_figs(), 150.0, 2.5) == (0.0, True)


@pytest.mark.parametrize("change", [{"angle": 4.5}, {"angle": 0.5}, {"delay": 5.0},
                                    {"delay": 9.5}, {"eta": 0.42}, {"pmax": 151.0}])
def test_leaving_the_band_or_a_bound_is_not_counted_and_costs(change):
    cost, ok = ppp.objective(_figs(**change), 150.0, 2.5)
    assert not ok and cost > 0.0


def test_the_100_percent_point_may_peak_15_bar_higher():
    figs = _figs()
    figs["100 %"]["p_max_bar"] = 164.0
    assert ppp.objective(figs, 150.0, 2.5) == (0.0, True)
    figs["100 %"]["p_max_bar"] = 166.0
    assert ppp.objective(figs, 150.0, 2.5)[1] is False


def test_proportional_duration_scales_with_the_fuel_and_fixed_keeps_the_parameter():
    from engine_model.parameters import load_parameter_set

    base = load_parameter_set()
    x = [-14.0, 0.0, math.log10(3e9), 1e4]
    full = math.degrees(base.value("injection.duration"))
    prop = ppp.parameters(base, x, "proportional", "75 %")
    assert math.degrees(prop.value("injection.duration")) == pytest.approx(full * 140.0 / 190.0)
    assert math.degrees(prop.value("injection.start")) == pytest.approx(-14.0)
    assert prop.value("combustion.K_prime") == pytest.approx(3e9)
    fixed = ppp.parameters(base, x, "fixed", "75 %")
    assert fixed.value("injection.duration") == base.value("injection.duration")
