"""Where the friction sub-models find their constants: the engine parameter set.

The friction sub-models name their constants without the ``friction.`` table
(``rings.stribeck.C``, ``valves.spring.preload``, ``aux.oil_pump.torque``; the
geometry keys as they are); in an engine parameter file they live under
``[friction]`` (``friction.rings.stribeck.C``, ``friction.valve_train.spring.preload``,
``friction.auxiliaries.oil_pump.torque``), see
:func:`engine_model.parameters.schema.friction_file_name`.  Values, units, bounds,
meanings, grades and sources are stored once, in the packaged engine file; this
module reads them from a :class:`~engine_model.parameters.ParameterSet` (the
packaged one when none is given) and holds no numbers of its own.
"""
from __future__ import annotations

from engine_model.core.parameters import Parameter
from engine_model.parameters import default_parameter_set
from engine_model.parameters.schema import FRICTION_NAMES, friction_file_name

#: friction sub-model name -> engine-file name
FILE_NAMES = {mod: f for f, mod in FRICTION_NAMES.items()}


def parameter(name: str, params=None) -> Parameter:
    """The Parameter of the friction constant ``name`` (sub-model name) from the engine
    parameter set ``params`` (default: the packaged engine)."""
    if name not in FILE_NAMES:
        raise KeyError(f"unknown friction parameter '{name}'")
    ps = default_parameter_set() if params is None else params
    return ps[friction_file_name(name)]


def value(name: str, params=None):
    """The SI value of the friction constant ``name`` (sub-model name)."""
    return parameter(name, params).value


def values(overrides=None, params=None) -> dict:
    """Sub-model name -> SI value of every friction constant, from the engine parameter
    set ``params`` (default: the packaged engine), with ``overrides`` applied.

    ``overrides`` maps sub-model names (or engine-file names) to numbers, CasADi
    symbols (calibration) or Parameters; unknown names and out-of-bounds numbers raise.
    """
    ps = default_parameter_set() if params is None else params
    out = {mod: ps[f].value for f, mod in FRICTION_NAMES.items()}
    for k, v in (overrides or {}).items():
        mod = FRICTION_NAMES.get(k, k)
        if mod not in FILE_NAMES:
            raise KeyError(f"unknown friction parameter '{k}'")
        out[mod] = v.value if isinstance(v, Parameter) else ps[FILE_NAMES[mod]].check(v)
    return out


def packaged(name: str):
    """The packaged engine's value of ``name`` (sub-model name), for module constants
    that serve as keyword defaults of the pure formula functions."""
    return value(name)
