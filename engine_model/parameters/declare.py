"""Parameters of a component taken from the engine parameter set by their dotted names.

Shared by every component package (cylinder, crank, ...): a component declares
each parameter under a local name (dots become underscores), so the flattened
model shows it as ``cyl3.combustion_K`` with its unit, bounds, meaning and grade.
"""
from __future__ import annotations

from engine_model.core.parameters import Parameter
from engine_model.parameters.loading import default_parameter_set


def lookup(params, name) -> Parameter:
    """The Parameter called ``name`` from ``params`` or the packaged engine file."""
    if params is not None and name in params:
        return params[name]
    try:
        return default_parameter_set()[name]
    except KeyError as exc:
        raise KeyError(f"no engine parameter '{name}' ({exc.args[0]})") from None


def declare(component, params, names):
    """Declare ``names`` on ``component`` as parameters; returns {dotted: local}."""
    local = {}
    for name in names:
        loc = name.replace(".", "_")
        component.parameter(loc, lookup(params, name), "")
        local[name] = loc
    return local
