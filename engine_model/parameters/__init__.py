"""Engine parameter files: one module per job.

* :mod:`.schema` -- the known keys, their SI units and kinds, the required keys,
  the names the sub-models use;
* :mod:`.derived` -- keys computed from others (:data:`FORMULAS`) and their formulas;
* :mod:`.leaves` -- one leaf of a file checked and converted to SI;
* :mod:`.formats` -- files named by parameters (map readers), TOML values written back;
* :mod:`.consistency` -- the engine-level checks, one function per subsystem;
* :mod:`.parameter_set` -- :class:`ParameterSet`: the mapping, overrides, listings,
  search, TOML writing;
* :mod:`.loading` -- :func:`load_parameter_set`, :func:`loads_parameter_set`,
  :func:`default_parameter_set` (the packaged file, the one store of default values);
* :mod:`.units`, :mod:`.errors` -- units of input files; problems and warnings.

This package imports only :mod:`engine_model.core`, the standard library and
NumPy/CasADi through the core; components import it, never the other way round.
"""
from engine_model.parameters import units
from engine_model.parameters.derived import FORMULAS, interpolate
from engine_model.parameters.errors import ConfigError, ConfigWarning
from engine_model.parameters.leaves import FileParameter
from engine_model.parameters.loading import (
    default_parameter_set,
    load_parameter_set,
    loads_parameter_set,
)
from engine_model.parameters.parameter_set import ParameterSet, Row, format_rows
from engine_model.parameters.schema import DEFAULT_ENGINE_FILE, REQUIRED_KEYS, SCHEMA
from engine_model.parameters.units import UnitError, from_si, to_si

__all__ = [
    "ConfigError",
    "ConfigWarning",
    "DEFAULT_ENGINE_FILE",
    "FORMULAS",
    "FileParameter",
    "ParameterSet",
    "REQUIRED_KEYS",
    "Row",
    "SCHEMA",
    "UnitError",
    "default_parameter_set",
    "format_rows",
    "from_si",
    "interpolate",
    "load_parameter_set",
    "loads_parameter_set",
    "to_si",
    "units",
]
