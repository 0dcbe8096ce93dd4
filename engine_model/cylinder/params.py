"""Where cylinder components find their parameters.

Components take an optional ``params`` mapping (dotted name -> Parameter, e.g.
a loaded parameter file) and fall back on the packaged defaults.  A component
declares each one under a local name (dots become underscores), so the
flattened model shows it as ``cyl3.combustion_K`` with its unit, bounds,
meaning and grade intact.
"""
from __future__ import annotations

from engine_model.cylinder.defaults import CYLINDER_DEFAULTS
from engine_model.cylinder.geometry import GEOMETRY_DEFAULTS

DEFAULTS = {**CYLINDER_DEFAULTS, **GEOMETRY_DEFAULTS}


def lookup(params, name):
    """The Parameter called ``name`` from ``params`` or the defaults."""
    if params is not None and name in params:
        return params[name]
    try:
        return DEFAULTS[name]
    except KeyError:
        import difflib

        close = difflib.get_close_matches(name, list(DEFAULTS), n=3)
        raise KeyError(f"no cylinder parameter '{name}'"
                       + (f" (did you mean {', '.join(close)}?)" if close else "")) from None


def declare(component, params, names):
    """Declare ``names`` on ``component`` as parameters; returns {dotted: local}."""
    local = {}
    for name in names:
        loc = name.replace(".", "_")
        component.parameter(loc, lookup(params, name), "")
        local[name] = loc
    return local
