"""The per-degree trace file (engine_model.output.trace): netCDF-4 conventions.

xarray (engine h5netcdf) must open it with the dimension ``time``, the coordinates
``time``, ``crank_angle`` and ``cycle``, the units and meanings as attributes, and give
back the values written: exactly for time, crank angle and the accumulators (float64),
to single precision for the rest (float32); every variable gzip-compressed with shuffle.
Any whole number of samples per cycle (720 / step + 1), not only 721.
"""
import math
from types import SimpleNamespace

import h5py
import numpy as np
import pytest

from engine_model.output.trace import write_trace

xr = pytest.importorskip("xarray")
pytest.importorskip("h5netcdf")

RPM = 2 * math.pi / 60


def _result(step_deg, n_cycles=3, speed_rpm=1180.0):
    w = speed_rpm * RPM
    n = int(round(720 / step_deg))
    t = np.linspace(0.0, n_cycles * 4 * math.pi / w, n * n_cycles + 1)
    phi = w * t
    tr = {"time": t, "crank.phi": phi, "cyl1.p": 1e5 + 80e5 * np.sin(phi / 2) ** 40,
          "cyl1.work": 2e3 * phi / (4 * math.pi) + 1e-7 * np.sin(phi),
          "cyl1.phi": phi - 0.5, "turbo.w": 5000.0 + np.cos(phi)}
    info = {"cyl1.p": SimpleNamespace(accumulator=False, meaning="cylinder pressure"),
            "cyl1.work": SimpleNamespace(accumulator=True, meaning="indicated work"),
            "cyl1.phi": SimpleNamespace(accumulator=False, meaning=""),
            "turbo.w": SimpleNamespace(accumulator=False, meaning="angular speed")}
    units = {"cyl1.p": "Pa", "cyl1.work": "J", "cyl1.phi": "rad", "turbo.w": "rad/s"}
    return SimpleNamespace(trace=tr, units=units, dae=SimpleNamespace(info=info))


@pytest.mark.parametrize("step", [1.0, 0.5, 3.0])
def test_xarray_opens_the_trace_with_dims_coordinates_units(tmp_path, step):
    res = _result(step)
    path = write_trace(res, tmp_path / "trace.h5")
    n = int(round(720 / step))
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert dict(ds.sizes) == {"time": 3 * n + 1}
        assert set(ds.coords) == {"time", "crank_angle", "cycle"}
        assert ds["cyl1.p"].dims == ("time",)
        assert ds["time"].attrs["units"] == "s" and ds["crank_angle"].attrs["units"] == "deg"
        assert ds["cyl1.p"].attrs["units"] == "Pa"
        assert ds["cyl1.p"].attrs["long_name"] == "cylinder pressure"
        assert ds["turbo.w"].attrs["units"] == "rad/s"
        assert "crank.phi" not in ds  # it is crank_angle
        # round trip: float64 exactly, float32 to single precision
        np.testing.assert_array_equal(ds["time"].values, res.trace["time"])
        np.testing.assert_array_equal(ds["crank_angle"].values, np.degrees(res.trace["crank.phi"]))
        np.testing.assert_array_equal(ds["cyl1.work"].values, res.trace["cyl1.work"])
        np.testing.assert_array_equal(ds["cyl1.phi"].values, res.trace["cyl1.phi"])
        assert ds["cyl1.p"].dtype == np.float32 and ds["cyl1.work"].dtype == np.float64
        np.testing.assert_allclose(ds["cyl1.p"].values, res.trace["cyl1.p"], rtol=1e-7)
        # the cycle of each sample: n samples of cycle 1 before the first of cycle 2
        cyc = ds["cycle"].values
        assert cyc[0] == 1 and np.count_nonzero(cyc == 1) == n and cyc[n] == 2
        assert cyc[-1] == 4  # the last sample starts the unfinished cycle
        # selecting one cycle by its coordinate and a pandas table work as usual
        one = ds.where(ds["cycle"] == 2, drop=True)
        assert one.sizes["time"] == n
        df = ds.to_dataframe()
        assert "cyl1.p" in df.columns and df.index.name == "time"
    tree = xr.open_datatree(path, engine="h5netcdf")
    assert "cyl1.p" in tree.to_dataset()
    tree.close()


def test_compression_and_chosen_names(tmp_path):
    res = _result(1.0)
    path = write_trace(res, tmp_path / "trace.h5", names=["cyl1.p", "not.traced"])
    with h5py.File(path) as f:
        assert set(f) == {"time", "crank_angle", "cycle", "cyl1.p"}
        for name in f:
            assert f[name].compression == "gzip" and f[name].shuffle, name
        assert f["time"].attrs["CLASS"] == b"DIMENSION_SCALE"
