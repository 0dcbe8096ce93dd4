"""The boost-dependent full-load stop of the governor (models.governor = "boost_limited").

Checked against its defining formula (engine_model.governor.governor), evaluated on the
flattened engine at states with the inlet manifold pressure below, inside and above the
limiter's ramp: the stop, and the rack as the smaller of the governor's rack and the stop.
"""
import casadi as ca
import numpy as np
import pytest

from engine_model.core.flatten import flatten
from engine_model.engine.assembly import build_engine
from engine_model.engine.options import ModelOptions, OptionError
from engine_model.parameters import load_parameter_set


@pytest.fixture(scope="module")
def limited():
    params = load_parameter_set()
    dae = flatten(build_engine(params, ModelOptions(governor="boost_limited")))
    return params, dae


def _evaluate(dae, names, x):
    t, xs, zs, ps, us = dae.symbols()
    f = ca.Function("f", [t, xs, zs, ps, us], [dae.expression(n) for n in names])
    return [float(v) for v in f(0.0, x, dae.z0(), dae.p0(), dae.u0())]


def test_stop_follows_the_boost(limited):
    params, dae = limited
    v = params.value
    rack_min, p_low, p_full = (v(f"governor.boost_limiter.{k}") for k in ("rack_min", "p_low",
                                                                            "p_full"))
    stop = v("governor.full_load_stop")
    i_m = dae.x_names.index("inlet_manifold.m")
    i_s = dae.x_names.index("governor.s")
    seen = []
    for scale in (0.6, 1.0, 1.3, 1.6, 2.2):
        x = np.array(dae.x0(), dtype=float)
        x[i_m] *= scale  # more or less gas in the inlet manifold: its pressure moves with it
        x[i_s] = 0.0  # the sleeve at full fuel: the governor asks for the full rack
        p, rack_stop, rack = _evaluate(dae, ["inlet_manifold.p", "governor.rack_stop",
                                             "governor.rack"], x)
        ramp = min(max((p - p_low) / (p_full - p_low), 0.0), 1.0)
        expected = rack_min + (stop - rack_min) * ramp
        # the smooth clip (width 0.01 of the ramp) departs from the kinked one only near
        # the ramp's ends
        assert rack_stop == pytest.approx(expected, abs=0.006 * (stop - rack_min) + 1e-9)
        # the governor asks for the full rack: the stop decides (smooth minimum, width 0.01)
        assert rack <= min(rack_stop, stop) + 1e-12
        assert rack == pytest.approx(min(rack_stop, stop), abs=0.006)
        seen.append(p)
    # the points cover the three regions of the stop
    assert min(seen) < p_low < p_full < max(seen)


def test_the_fast_governor_has_no_stop_input():
    params = load_parameter_set()
    dae = flatten(build_engine(params, ModelOptions()))
    assert "governor.rack_stop" not in dae.outputs
    with pytest.raises(OptionError, match="models.governor = 'slow'"):
        ModelOptions(governor="slow")
