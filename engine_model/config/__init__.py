"""Configuration layer: units, engine parameter files, scenario files.

* :mod:`~engine_model.parameters.units`: the units accepted in input files and their
  conversion to SI (``to_si``, ``from_si``).
* :mod:`~engine_model.parameters.errors`: :class:`ConfigError` (all problems of a file,
  one per line, each naming file, key, value and what is allowed) and
  :class:`ConfigWarning`.
* :mod:`engine_model.parameters`: the engine parameter file format (TOML, one
  inline table per parameter with value, unit, bounds, meaning, grade, source,
  described in :mod:`~engine_model.parameters.loading`), :func:`load_parameter_set`
  and :class:`ParameterSet`.
* :mod:`~engine_model.config.scenario`: scenario files (run, load change, model
  choices, engine file, overrides), :func:`load_scenario` and :func:`apply_sets`
  for ``--set path=value``.

The packaged default engine is ``engine_model/data/engine/default_engine.toml``
(``load_parameter_set(None)``).
"""
from engine_model.config.scenario import Scenario, apply_sets, load_scenario
from engine_model.parameters import (
    DEFAULT_ENGINE_FILE,
    REQUIRED_KEYS,
    ConfigError,
    ConfigWarning,
    FileParameter,
    ParameterSet,
    load_parameter_set,
    loads_parameter_set,
)

__all__ = [
    "ConfigError",
    "ConfigWarning",
    "DEFAULT_ENGINE_FILE",
    "REQUIRED_KEYS",
    "FileParameter",
    "ParameterSet",
    "Scenario",
    "apply_sets",
    "load_parameter_set",
    "load_scenario",
    "loads_parameter_set",
]
