"""Reading an engine parameter file into a :class:`ParameterSet`.

File format
-----------
An engine parameter file is TOML.  Parameters are grouped in nested tables
(``[geometry]``, ``[friction.rings]``, ...) and every leaf is an inline table::

    [geometry]
    bore = { value = 140, unit = "mm", bounds = [50, 500], meaning = "cylinder bore D", grade = "P", source = "paper Table 1" }

    [injection.timing]
    speed = { value = [1000, 1250, 1500], unit = "rpm", bounds = [500, 3000], meaning = "...", grade = "D", source = "..." }

    [turbocharger.maps]
    compressor = { value = "maps/compressor.csv", unit = "file", meaning = "...", grade = "D", source = "..." }

The dotted name of a leaf is its table path plus its key (``geometry.bore``,
``injection.timing.speed``); ``[a]`` followed by ``b.c = {...}`` is the same as
``[a.b]`` followed by ``c = {...}``.  The fields of a leaf:

``value``
    a number, or an array of numbers for a table (``injection.timing.start``);
    counts and the firing order must be whole numbers.  Booleans, strings, NaN and
    inf are refused.
``unit``
    one of the units of :mod:`engine_model.parameters.units` measuring the quantity the
    parameter needs (``mm`` or ``m`` for a length, ``bar`` or ``kPa`` for a pressure,
    ``degC`` or ``K`` for a temperature, ``deg`` for crank angles...).  The value is
    converted to SI once, on reading.  ``file`` marks a file name (below).
``bounds``
    ``[lower, upper]`` in the same unit as ``value``, inclusive; ``inf``/``-inf``
    allowed.  For tables every element must lie within them.
``meaning``
    what the parameter is (non-empty text).
``grade``
    ``P`` stated in the paper, ``L`` from the wider literature (name the source),
    ``D`` an engineering default chosen here (``source`` gives the reason),
    ``derived`` computed from other values (``source`` gives the formula).
``source``
    where the number comes from, or why it was chosen (non-empty text).

File leaves (``unit = "file"``) take no ``bounds``; their ``value`` is a path.  A
relative path is looked up first next to the parameter file, then in the
package's data directory ``engine_model/data/`` (so ``maps/compressor.csv`` finds
the shipped map from anywhere).  The turbocharger maps are read and checked on
loading (:data:`engine_model.parameters.formats.FILE_READERS`).

Every key the model needs must be present (:data:`~engine_model.parameters.schema.REQUIRED_KEYS`);
a key the model does not know is an error with the closest known names.  A few keys
are computed from others (:data:`~engine_model.parameters.derived.FORMULAS`: swept
volume, rod ratio, total inertia ...): they may be left out; where present they are
replaced by the exact computed value, with a warning when the file's copy differs by
more than 1e-4 (an input was edited and the copy not).

Checks on loading (all problems of a file are reported together, see
:mod:`engine_model.parameters.errors`): leaf fields missing, unknown or of the wrong
type; values not numbers, NaN, inf or outside their bounds; unknown grade; unknown
unit or unit of the wrong dimension (:mod:`~engine_model.parameters.leaves`); and the
engine-level checks of :mod:`~engine_model.parameters.consistency`.  Unusual but
usable values give a :class:`ConfigWarning`.

The packaged file ``engine_model/data/engine/default_engine.toml`` is the one store
of default values; :func:`default_parameter_set` gives it, read once.
"""
from __future__ import annotations

import tomllib
from functools import lru_cache
from pathlib import Path

from engine_model.parameters.consistency import check_all
from engine_model.parameters.derived import apply_formulas
from engine_model.parameters.errors import (
    ConfigError,
    Problems,
    did_you_mean,
    key_lines,
    show,
)
from engine_model.parameters.formats import display_name
from engine_model.parameters.leaves import parse_leaf
from engine_model.parameters.parameter_set import ParameterSet
from engine_model.parameters.schema import (
    DEFAULT_ENGINE_FILE,
    LEAF_FIELDS,
    REQUIRED_KEYS,
    SCHEMA,
)


def _walk(table, prefix, leaves, P, seen):
    """Find the leaves of the parsed file; report keys that are neither leaves nor tables.

    ``seen`` collects the known keys found in any form (so that a key given in the
    wrong form is not also reported as missing).
    """
    for key, val in table.items():
        full = f"{prefix}{key}"
        if isinstance(val, dict):
            is_leaf = full in SCHEMA or any(f in val for f in LEAF_FIELDS)
            if is_leaf:
                if full not in SCHEMA:
                    shown = val.get("value")
                    unit = val.get("unit")
                    if shown is not None and isinstance(unit, str):
                        shown = f"{show(shown)} {unit}"
                        P.add(full, f"unknown key '{full}' = {shown}"
                              + (f" ({h})" if (h := did_you_mean(full, SCHEMA)) else ""))
                    else:
                        P.unknown(full, SCHEMA)
                else:
                    leaves[full] = val
            else:
                if not val and not any(n.startswith(full + ".") for n in SCHEMA):
                    P.unknown(full, SCHEMA, val)
                _walk(val, full + ".", leaves, P, seen)
        elif full in SCHEMA:
            seen.add(full)
            P.value(full, val, "", "must be an inline table { value = ..., unit = \"...\", "
                                   "bounds = [...], meaning = \"...\", grade = \"...\", "
                                   "source = \"...\" }")
        else:
            P.unknown(full, SCHEMA, val)


def load_parameter_set(path=None) -> ParameterSet:
    """Read and check an engine parameter file (``None``: the packaged default engine).

    Raises :class:`ConfigError` listing every problem of the file; warns with
    :class:`ConfigWarning` about unusual values.
    """
    path = DEFAULT_ENGINE_FILE if path is None else Path(path)
    origin = display_name(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError([f"{origin}: cannot read the parameter file ({exc})"]) from None
    return loads_parameter_set(text, origin=origin, base_dir=path.resolve().parent, path=path)


def loads_parameter_set(text: str, origin="<string>", base_dir=None, path=None) -> ParameterSet:
    """:func:`load_parameter_set` from a string (``base_dir`` resolves relative files)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError([f"{origin}: not valid TOML: {exc}"]) from None
    P = Problems(origin, key_lines(text))
    leaves: dict = {}
    seen: set = set()
    _walk(data, "", leaves, P, seen)
    params, display, contents = {}, {}, {}
    present = set(leaves)
    for name, raw in leaves.items():
        r = parse_leaf(name, raw, SCHEMA[name], P, base_dir)
        if r is None:
            continue
        params[name], display[name], content = r
        if content is not None:
            contents[name] = content
    missing = [n for n in REQUIRED_KEYS if n not in present and n not in seen]
    _report_missing(missing, P)
    apply_formulas(params, display, P, present=present)
    check_all(params, display, contents, P)
    P.raise_if_any()
    P.emit_warnings()
    return ParameterSet(params, display, origin=origin, path=path, base_dir=base_dir,
                        contents=contents, warnings=P.warnings)


def _report_missing(missing, P):
    by_table: dict = {}
    for n in missing:
        by_table.setdefault(n.split(".")[0], []).append(n)
    for top, names in by_table.items():
        required_here = [n for n in REQUIRED_KEYS if n.split(".")[0] == top]
        if len(names) == len(required_here) and len(names) > 1:
            P.add(None, f"missing table [{top}] (the model needs {', '.join(names)}; the "
                        "packaged default_engine.toml has entries to copy)")
        else:
            for n in names:
                P.missing(n, "the model needs it; the packaged default_engine.toml has an "
                             "entry to copy")



@lru_cache(maxsize=1)
def default_parameter_set() -> ParameterSet:
    """The packaged default engine, read once (a ParameterSet is read-only).

    Components and sub-model functions built without ``params`` take their values
    from here, so the packaged file is the one store of default values.
    """
    return load_parameter_set(None)
