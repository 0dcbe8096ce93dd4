"""Names of fitted constants: a dotted parameter path, or one entry of a table parameter.

A fitted constant is a positive scalar (the fit works in its logarithm).  Most are scalar
parameters of the engine file (``combustion.K``); a table parameter takes part by one entry,
written ``path[i]`` (Python indexing, ``-1`` the last): ``fuel_pump.map.fuel[-1]`` is the
pump's delivery at full rack, the full-load fuel.  The entry's unit, bounds and grade are the
table's.
"""
from __future__ import annotations

import re

import numpy as np

from engine_model.parameters.errors import ConfigError

_ELEMENT = re.compile(r"^(?P<path>[^\[\]]+)\[(?P<index>-?\d+)\]$")


def split(name):
    """``(path, index)`` of ``name``; index None for a whole (scalar) parameter."""
    m = _ELEMENT.match(name)
    if m:
        return m["path"], int(m["index"])
    return name, None


def problem(params, name):
    """Why ``name`` cannot be fitted (a sentence), or None."""
    path, index = split(name)
    if path not in params.names():
        return f"{path!r} is not a parameter of the engine"
    val = np.asarray(params.value(path), dtype=float) if _numeric(params, path) else None
    if val is None:
        return f"{path!r} is not a number (a file key cannot be fitted)"
    if index is None:
        if val.ndim:
            return (f"{path!r} is a table of {val.size} entries: name one entry, e.g. "
                    f"'{path}[-1]'")
        return None
    if not val.ndim:
        return f"{path!r} is a scalar: drop the index [{index}]"
    if not -val.size <= index < val.size:
        return f"{name!r}: index {index} is outside the table's {val.size} entries"
    return None


def _numeric(params, path):
    try:
        np.asarray(params.value(path), dtype=float)
        return True
    except (TypeError, ValueError):
        return False


def check(params, names, where="calibration"):
    """Raise :class:`ConfigError` naming every name that cannot be fitted."""
    bad = [f"{where}: {p}" for p in (problem(params, n) for n in names) if p]
    if bad:
        raise ConfigError(bad)


def value(params, name):
    """The SI value of the constant ``name``."""
    path, index = split(name)
    v = params.value(path)
    return float(v if index is None else np.asarray(v, dtype=float)[index])


def leaf(params, name):
    """The parameter (unit, bounds, grade, meaning) the constant ``name`` belongs to."""
    return params[split(name)[0]]


def bounds(params, name):
    """Bounds (SI) of ``name`` (a table entry: the table's)."""
    return tuple(leaf(params, name).bounds)


def override(params, name, v, origin="override"):
    """A copy of ``params`` with the constant ``name`` set to ``v`` (SI)."""
    path, index = split(name)
    if index is None:
        return params.override(path, v, origin=origin)
    table = np.array(params.value(path), dtype=float)
    table[index] = v
    return params.override(path, table.tolist(), origin=origin)


__all__ = ["bounds", "check", "leaf", "override", "problem", "split", "value"]
