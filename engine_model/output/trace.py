"""The per-degree trace of a transient as a netCDF-4 file (HDF5 with dimension scales).

``write_trace(result, path)`` writes, on one dimension ``time`` (one entry per trace
sample; the driver's grid is uniform in time, ``720 / output_step_deg + 1`` samples
per cycle at the initial speed):

* ``time`` [s], the dimension's coordinate (float64);
* ``crank_angle`` [deg], the crankshaft angle from the load change (float64; 0 at
  cylinder 1's firing TDC at the start of the run), an auxiliary coordinate;
* ``cycle`` [1], the cycle each sample belongs to (int32): cycle k spans crank angles
  720 (k - 1) .. 720 k deg (see :mod:`engine_model.analysis.cycles`); samples past the
  last whole cycle carry the number of the unfinished one;
* one variable per traced quantity, named as in the trace (``cyl1.p``, ``turbo.w``),
  with ``units`` and, where the model states it, ``long_name``; ``crank.phi`` is not
  repeated (it is ``crank_angle`` in radians).

Precision: float32 (7 significant digits) for the in-cycle quantities; float64 for
time and crank angle, for the accumulators (``cyl<c>.work``, ``fuel_injected_total``,
``mass_intake``, ...: running integrals from the start of the run whose differences
over a cycle are the cycle's amounts, so they lose digits as the run grows) and for
the other continuous angles (``cyl<c>.phi``, ``fric<c>.phi``: they grow by 4 pi per cycle).
Every variable is gzip-compressed with the shuffle filter.

``xarray.open_dataset(path, engine="h5netcdf")`` opens it with ``time`` as the
dimension and ``crank_angle`` and ``cycle`` as coordinates (``.to_dataframe()`` gives a
table), as do netCDF-4 tools (ncdump, netCDF4-python) and plain h5py.
"""
from __future__ import annotations

import math

import numpy as np

#: names (or name endings) kept in double precision beside the accumulators
_FLOAT64_SUFFIXES = (".phi",)
COMPRESSION = {"compression": "gzip", "compression_opts": 4, "shuffle": True}


def _info(result, name):
    info = getattr(getattr(result, "dae", None), "info", None) or {}
    return info.get(name)


def is_double(result, name):
    """Whether ``name`` is written in float64 (see the module docstring)."""
    if name == "time" or name.endswith(_FLOAT64_SUFFIXES):
        return True
    inf = _info(result, name)
    return bool(getattr(inf, "accumulator", False))


def _long_name(result, name):
    meaning = getattr(_info(result, name), "meaning", "") or ""
    return meaning.strip()


def cycle_of_samples(phi):
    """Cycle number (1, 2, ...) of each crank angle [rad] from the load change."""
    return (np.floor(np.asarray(phi) / (4.0 * math.pi) + 1e-9) + 1).astype(np.int32)


def write_trace(result, path, names=None):
    """Write ``result.trace`` (or only ``names`` of it) to ``path`` (see the module docstring).

    ``result`` needs ``trace`` (with "time" and "crank.phi") and ``units``; ``dae``
    (its ``info``: accumulators, meanings) is used when present.
    """
    import h5py

    tr = result.trace
    units = getattr(result, "units", {}) or {}
    t = np.asarray(tr["time"], dtype=np.float64)
    phi = np.asarray(tr["crank.phi"], dtype=np.float64)
    chosen = [n for n in (tr if names is None else names)
              if n in tr and n not in ("time", "crank.phi")]
    with h5py.File(path, "w") as f:
        f.attrs["title"] = "per-degree trace of an engine-model transient"
        f.attrs["description"] = (
            "one sample per output step on the time grid of the run; crank_angle is the "
            "crankshaft angle from the load change (0 at cylinder 1's firing TDC), cycle k "
            "spans crank angles 720 (k - 1) .. 720 k deg; SI units")
        if t.size > 1:
            f.attrs["time_step_s"] = float(t[1] - t[0])
        time = f.create_dataset("time", data=t, **COMPRESSION)
        time.make_scale("time")
        time.attrs.update({"units": "s", "long_name": "time from the load change",
                           "standard_name": "time", "axis": "T"})
        ca = f.create_dataset("crank_angle", data=np.degrees(phi), **COMPRESSION)
        ca.attrs.update({"units": "deg", "long_name": "crank angle from the load change "
                         "(0 at cylinder 1's firing TDC)"})
        cyc = f.create_dataset("cycle", data=cycle_of_samples(phi), **COMPRESSION)
        cyc.attrs.update({"units": "1", "long_name": "engine cycle of the sample (1 = the "
                          "first after the load change)"})
        coords = "crank_angle cycle"
        for d in (ca, cyc):
            d.dims[0].attach_scale(time)
        for name in chosen:
            dtype = np.float64 if is_double(result, name) else np.float32
            d = f.create_dataset(name, data=np.asarray(tr[name], dtype=dtype), **COMPRESSION)
            d.dims[0].attach_scale(time)
            if units.get(name):  # no units attribute rather than a wrong one
                d.attrs["units"] = units[name]
            long_name = _long_name(result, name)
            if long_name:
                d.attrs["long_name"] = long_name
            d.attrs["coordinates"] = coords
    return path
