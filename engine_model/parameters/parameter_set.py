"""Engine parameter files: format, reading, validation, overrides, writing.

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
loading, with the readers of :mod:`engine_model.turbo.maps`.

Every key the model needs must be present (:data:`REQUIRED_KEYS`); a key the
model does not know is an error with the closest known names.  A few keys are
computed from others (:data:`FORMULAS`: swept volume, rod ratio, total inertia
...): they may be left out; where present they are replaced by the exact computed
value, with a warning when the file's copy differs by more than 1e-4 (an input
was edited and the copy not).

Checks on loading (all problems of a file are reported together, see
:mod:`engine_model.parameters.errors`): leaf fields missing, unknown or of the wrong
type; values not numbers, NaN, inf or outside their bounds; unknown grade; unknown
unit or unit of the wrong dimension; and the engine-level consistency checks of
:func:`_consistency` (rod longer than the crank radius, compression ratio above 1,
stroke twice the crank radius, valve events in order and in their windows,
injection between inlet closing and exhaust opening, firing order a permutation,
positive masses and inertias, full-load curve through the rated points, map files
readable...).  Unusual but usable values give a :class:`ConfigWarning`.

Python interface
----------------
:func:`load_parameter_set` reads a file (``None``: the packaged default engine)
into a :class:`ParameterSet`, a read-only mapping dotted name -> :class:`Parameter`
whose values, units and bounds are SI.  :meth:`ParameterSet.override` and
:meth:`ParameterSet.with_overrides` return changed copies (re-checked as a whole),
:meth:`ParameterSet.to_toml` writes the file format back (loading it gives an
equal set), :meth:`ParameterSet.table` gives rows for a listing.
"""
from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from typing import Callable, NamedTuple

from engine_model.core.parameters import GRADES, Parameter, ParameterError
from engine_model.cylinder.combustion import sauter_mean_diameter
from engine_model.cylinder.defaults import CYLINDER_DEFAULTS
from engine_model.friction.defaults import FRICTION_DEFAULTS
from engine_model.parameters import units
from engine_model.parameters.errors import (
    ConfigError,
    Problems,
    did_you_mean,
    key_lines,
    show,
)
from engine_model.turbo.maps import MapError, read_compressor_map, read_turbine_map

DATA_DIR = Path(__file__).resolve().parent.parent / "data"
DEFAULT_ENGINE_FILE = DATA_DIR / "engine" / "default_engine.toml"
LEAF_FIELDS = ("value", "unit", "bounds", "meaning", "grade", "source")
FILE_UNIT = "file"
_DEG = math.pi / 180.0
_RPM = 2.0 * math.pi / 60.0


class Spec(NamedTuple):
    """What a key must hold: SI unit, ``scalar``/``array``/``file``, required, whole numbers."""

    si: str
    kind: str = "scalar"
    required: bool = True
    integer: bool = False


# ---------------------------------------------------------------- names of the sub-models

# The friction defaults use short top-level names (rings.*, valves.*, aux.*); in the
# engine file they live under [friction] so that the valve-train friction constants
# do not mix with the gas-exchange valves of the cylinder model.
_FRICTION_PREFIX = {
    "geometry": "geometry",
    "oil": "friction.oil",
    "rings": "friction.rings",
    "skirt": "friction.skirt",
    "bearings": "friction.bearings",
    "valves": "friction.valve_train",
    "aux": "friction.auxiliaries",
    "chen_flynn": "friction.chen_flynn",
}


def _friction_file_name(name: str) -> str:
    head, _, rest = name.partition(".")
    return f"{_FRICTION_PREFIX.get(head, 'friction.' + head)}.{rest}"


#: engine-file name -> name in engine_model.friction.defaults
FRICTION_NAMES = {_friction_file_name(n): n for n in FRICTION_DEFAULTS}
#: engine-file name -> name in engine_model.cylinder.defaults (the same names)
CYLINDER_NAMES = {n: n for n in CYLINDER_DEFAULTS}
if set(FRICTION_NAMES) & set(CYLINDER_NAMES):  # pragma: no cover - guards editing mistakes
    raise RuntimeError(f"name clash {set(FRICTION_NAMES) & set(CYLINDER_NAMES)}")


# ---------------------------------------------------------------- computed keys

class Formula(NamedTuple):
    inputs: tuple
    fn: Callable
    text: str


def _smd_ref(dp, rho, m, rho_f, dp_floor, v_floor):
    return float(sauter_mean_diameter(dp, rho, m / rho_f, dp_floor, v_floor))


#: key -> how it is computed (in this order: later formulas may use earlier results)
FORMULAS: dict[str, Formula] = {
    "geometry.swept_volume": Formula(("geometry.bore", "geometry.stroke"),
                                     lambda D, S: 0.25 * math.pi * D**2 * S,
                                     "pi/4 geometry.bore^2 geometry.stroke"),
    "geometry.rod_ratio": Formula(("geometry.crank_radius", "geometry.rod_length"),
                                  lambda r, L: r / L,
                                  "geometry.crank_radius / geometry.rod_length"),
    "engine.swept_volume_total": Formula(("engine.cylinders", "geometry.swept_volume"),
                                         lambda n, V: n * V,
                                         "engine.cylinders x geometry.swept_volume"),
    "engine.firing_interval": Formula(("engine.strokes", "engine.cylinders"),
                                      lambda s, n: s * math.pi / n,
                                      "engine.strokes x pi / engine.cylinders"),
    "friction.rings.active_length": Formula(("geometry.bore",), lambda D: math.pi * D,
                                            "pi geometry.bore"),
    "injection.smd_ref": Formula(
        ("injection.delta_p_ref", "injection.rho_air_ref", "injection.mass_full_load",
         "injection.fuel_density", "injection.delta_p_floor", "injection.volume_floor"),
        _smd_ref, "Hiroyasu-Kadota SMD at injection.delta_p_ref, injection.rho_air_ref and "
                  "injection.mass_full_load / injection.fuel_density"),
    "masses.rod_rotating": Formula(("masses.rod", "masses.rod_reciprocating"),
                                   lambda m, ml: m - ml, "masses.rod - masses.rod_reciprocating"),
    "crankshaft.total_inertia": Formula(("crankshaft.engine_inertia", "crankshaft.brake_inertia"),
                                        lambda a, b: a + b,
                                        "crankshaft.engine_inertia + crankshaft.brake_inertia"),
    "crankshaft.reduced_inertia": Formula(
        ("crankshaft.engine_inertia", "crankshaft.brake_inertia"), lambda a, b: a * b / (a + b),
        "engine_inertia brake_inertia / (engine_inertia + brake_inertia)"),
    "crankshaft.chain.flywheel_inertia": Formula(
        ("crankshaft.engine_inertia", "engine.cylinders", "crankshaft.chain.throw_inertia"),
        lambda J, n, j: J - n * j,
        "crankshaft.engine_inertia - engine.cylinders x crankshaft.chain.throw_inertia"),
}
FORMULA_TOLERANCE = 1e-4  # relative; printed values are rounded


# ---------------------------------------------------------------- the schema

def _engine_specs():
    S = Spec
    opt = dict(required=False)
    return {
        # engine
        "engine.cylinders": S("1", integer=True),
        "engine.strokes": S("1", integer=True),
        "engine.firing_order": S("1", "array", integer=True),
        "engine.speed_min": S("rad/s"),
        "engine.speed_max": S("rad/s"),
        "engine.max_power": S("W"),
        "engine.max_power_speed": S("rad/s"),
        "engine.max_power_bmep": S("Pa", **opt),
        "engine.max_torque": S("N m"),
        "engine.max_torque_speed": S("rad/s"),
        "engine.max_torque_bmep": S("Pa", **opt),
        "engine.rated.fuel_flow": S("kg/s", **opt),
        "engine.rated.bsfc": S("kg/J", **opt),
        # geometry beyond the friction model's
        "geometry.rod_length": S("m"),
        "geometry.compression_ratio": S("1"),
        # masses of the crank train
        # (names as engine_model.cylinder components look them up)
        "masses.piston": S("kg"),
        "masses.rod": S("kg"),
        "masses.rod_reciprocating": S("kg"),
        "masses.rod_rotating": S("kg"),
        "masses.rod_cg_from_crankpin": S("m"),
        "masses.rod_inertia": S("kg m^2"),
        "masses.crank_unbalance": S("kg"),
        # valves and injection beyond the cylinder model's
        "valves.inlet.count": S("1", integer=True),
        "valves.exhaust.count": S("1", integer=True),
        "injection.timing.speed": S("rad/s", "array"),
        "injection.timing.start": S("rad", "array"),
        "combustion.targets.ignition_delay": S("rad", **opt),
        # friction: figures of the data sheet the friction model does not read
        "friction.auxiliaries.oil_pump.pressure": S("Pa", **opt),
        "friction.auxiliaries.oil_pump.displacement": S("m^3", **opt),
        "friction.auxiliaries.oil_pump.efficiency": S("1", **opt),
        "friction.targets.fmep_1180": S("Pa", **opt),
        "friction.targets.skirt_share": S("1", **opt),
        "friction.targets.accessory_share": S("1", **opt),
        # turbocharger, aftercooler, manifolds, ambient
        "turbocharger.maps.compressor": S(FILE_UNIT, "file"),
        "turbocharger.maps.turbine": S(FILE_UNIT, "file"),
        "turbocharger.inertia": S("kg m^2"),
        "turbocharger.mechanical_efficiency": S("1"),
        "turbocharger.turbine_peak_efficiency": S("1", **opt),
        "turbocharger.turbine_peak_blade_speed_ratio": S("1", **opt),
        "turbocharger.sizing.air_flow": S("kg/s", **opt),
        "turbocharger.sizing.pressure_ratio": S("1", **opt),
        "aftercooler.effectiveness": S("1"),
        "aftercooler.pressure_drop": S("Pa"),
        "aftercooler.coolant_temperature": S("K"),
        "manifolds.inlet.volume": S("m^3"),
        "manifolds.exhaust.volume": S("m^3"),
        "manifolds.inlet.initial_pressure": S("Pa"),
        "manifolds.exhaust.initial_pressure": S("Pa"),
        "manifolds.inlet.initial_temperature": S("K"),
        "manifolds.exhaust.initial_temperature": S("K"),
        "ambient.pressure": S("Pa"),
        "ambient.temperature": S("K"),
        "ambient.crankcase_pressure": S("Pa"),
        # crankshaft
        "crankshaft.engine_inertia": S("kg m^2"),
        "crankshaft.brake_inertia": S("kg m^2"),
        "crankshaft.stiffness": S("N m/rad"),
        "crankshaft.damping": S("N m s/rad"),
        "crankshaft.first_mode_frequency": S("1/s", **opt),
        "crankshaft.chain.throw_inertia": S("kg m^2"),
        "crankshaft.chain.throw_stiffness": S("N m/rad"),
        "crankshaft.chain.throw_damping": S("N m s/rad"),
        # governor, fuel pump, load
        "governor.droop": S("1"),
        "governor.natural_frequency": S("1/s"),
        "governor.damping_ratio": S("1"),
        "governor.full_load_stop": S("1"),
        "fuel_pump.map.rack": S("1", "array"),
        "fuel_pump.map.fuel": S("kg", "array"),
        "fuel_pump.reference_speed": S("rad/s"),
        "fuel_pump.detailed.wave_speed": S("m/s"),
        "fuel_pump.detailed.pipe_length": S("m"),
        "fuel_pump.detailed.pipe_diameter": S("m"),
        "fuel_pump.detailed.plunger_diameter": S("m"),
        "load.C1": S("N m"),
        "load.C3": S("1"),
        "load.full_load.speed": S("rad/s", "array"),
        "load.full_load.torque": S("N m", "array"),
    }


def _module_spec(p: Parameter) -> Spec:
    kind = "array" if isinstance(p.value, tuple) else "scalar"
    values = p.value if isinstance(p.value, tuple) else (p.value,)
    integer = all(isinstance(v, int) and not isinstance(v, bool) for v in values)
    return Spec(p.unit, kind, True, integer)


def _build_schema():
    schema = {}
    for name, p in CYLINDER_DEFAULTS.items():
        schema[name] = _module_spec(p)
    for name, module_name in FRICTION_NAMES.items():
        schema[name] = _module_spec(FRICTION_DEFAULTS[module_name])
    for name, spec in _engine_specs().items():
        if name in schema:  # pragma: no cover - guards editing mistakes
            raise RuntimeError(f"'{name}' is defined twice in the schema")
        schema[name] = spec
    for name in FORMULAS:
        spec = schema.get(name, Spec("1"))
        schema[name] = spec._replace(required=False)
    for name, f in FORMULAS.items():
        for i in f.inputs:  # pragma: no cover - guards editing mistakes
            if i not in schema:
                raise RuntimeError(f"formula of '{name}' uses unknown '{i}'")
    return schema


#: every key the engine file may hold -> what it must hold
SCHEMA: dict[str, Spec] = _build_schema()
# formula outputs that are not in a sub-model's defaults need their SI unit here
for _name, _si in (("geometry.rod_ratio", "1"), ("engine.swept_volume_total", "m^3"),
                   ("engine.firing_interval", "rad"), ("crankshaft.total_inertia", "kg m^2"),
                   ("crankshaft.reduced_inertia", "kg m^2"),
                   ("crankshaft.chain.flywheel_inertia", "kg m^2")):
    SCHEMA[_name] = SCHEMA[_name]._replace(si=_si)
#: keys a parameter file must contain
REQUIRED_KEYS: tuple = tuple(n for n, s in SCHEMA.items() if s.required)

#: file keys -> reader (raises MapError on a bad file)
FILE_READERS = {
    "turbocharger.maps.compressor": read_compressor_map,
    "turbocharger.maps.turbine": read_turbine_map,
}


@lru_cache(maxsize=32)
def _read_cached(reader_key, path_str, mtime_ns, size):
    # keyed by modification time and size, so an edited map is read again
    return FILE_READERS[reader_key](path_str)


def _read_file(name, path: Path):
    st = path.stat()
    return _read_cached(name, str(path), st.st_mtime_ns, st.st_size)


# ---------------------------------------------------------------- file parameters

@dataclass(frozen=True)
class FileParameter:
    """A leaf naming a file: ``value`` as written, ``path`` resolved; ``unit`` is 'file'."""

    value: str
    path: Path
    meaning: str = ""
    grade: str = "D"
    source: str = ""
    name: str = field(default="", compare=False)
    unit: str = FILE_UNIT
    bounds: None = None


class Row(NamedTuple):
    """One line of :meth:`ParameterSet.table` (value and bounds in the file's unit)."""

    name: str
    value: object
    unit: str
    bounds: object
    grade: str
    meaning: str


# ---------------------------------------------------------------- reading values

_BAD = object()


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _describe_type(v):
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, str):
        return "a string"
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, (list, tuple)):
        return "an array"
    if isinstance(v, (int, float)):
        return "a number"
    return type(v).__name__


def _number_list(key, raw, spec, unit, P, shown_unit):
    """Check the shape and types of a raw value; return it as a number or tuple, or _BAD."""
    if spec.kind == "array":
        if not isinstance(raw, (list, tuple)):
            P.value(key, raw, shown_unit, f"is {_describe_type(raw)}; an array of numbers "
                                          "is needed (a table)")
            return _BAD
        items = list(raw)
        if not items:
            P.value(key, raw, shown_unit, "is empty; an array of numbers is needed")
            return _BAD
    else:
        if isinstance(raw, (list, tuple)):
            P.value(key, raw, shown_unit, "is an array; a single number is needed")
            return _BAD
        items = [raw]
    out = []
    for i, v in enumerate(items):
        where = f" (element {i + 1})" if spec.kind == "array" else ""
        if not _is_number(v):
            if spec.kind == "array":
                P.value(key, raw, shown_unit, f"holds {_describe_type(v)}{where}; "
                                              "numbers are needed")
            else:
                P.value(key, raw, shown_unit, f"is {_describe_type(v)}; a number is needed")
            return _BAD
        if not math.isfinite(v):
            P.value(key, raw, shown_unit, f"is not finite{where}; a finite number is needed")
            return _BAD
        if spec.integer:
            if v != int(v):
                P.value(key, raw, shown_unit, f"is not a whole number{where}; "
                                              "a count must be a whole number")
                return _BAD
            v = int(v)
        else:
            v = float(v)
        out.append(v)
    return tuple(out) if spec.kind == "array" else out[0]


def _in_bounds(key, raw, si_value, si_bounds, shown_bounds, unit, P):
    lo, hi = si_bounds
    values = si_value if isinstance(si_value, tuple) else (si_value,)
    raws = raw if isinstance(raw, (list, tuple)) else (raw,)
    for i, v in enumerate(values):
        if not lo <= v <= hi:
            where = f": element {i + 1} ({show(raws[i])})" if isinstance(si_value, tuple) else ""
            P.value(key, raw, unit, f"is outside its bounds [{show(shown_bounds[0])}, "
                                    f"{show(shown_bounds[1])}]{(' ' + unit) if unit != '1' else ''}"
                                    f"{where}")
            return False
    return True


def _is_file(p: Path) -> bool:
    try:
        return p.is_file()
    except (OSError, ValueError):  # name too long, embedded NUL, ...
        return False


def _resolve_file(value: str, base_dir: Path | None):
    try:
        p = Path(value).expanduser()
    except (RuntimeError, ValueError):  # '~unknownuser/...'
        p = Path(value)
    if p.is_absolute():
        return (p if _is_file(p) else None), [p]
    tried = []
    for base in ([base_dir] if base_dir else []) + [DATA_DIR]:
        try:
            cand = (base / p).resolve()
        except (OSError, ValueError, RuntimeError):
            continue
        tried.append(cand)
        if _is_file(cand):
            return cand, tried
    return None, tried


def _file_leaf(key, raw_value, P, base_dir):
    """Resolve and read a file value; (path, content) or (None, None) after a problem."""
    if not isinstance(raw_value, str) or not raw_value.strip():
        P.value(key, raw_value, "", f"is {_describe_type(raw_value)}; a file name is needed "
                                    "(unit = \"file\")")
        return None, None
    path, tried = _resolve_file(raw_value, base_dir)
    if path is None:
        P.value(key, raw_value, "", "names no existing file (looked for "
                + ", ".join(str(t) for t in tried) + ")")
        return None, None
    content = None
    if key in FILE_READERS:
        try:
            content = _read_file(key, path)
        except MapError as exc:
            P.value(key, raw_value, "", f"is not a readable map: {exc}")
            return None, None
        except Exception as exc:  # any failure of a reader must still name the key
            P.value(key, raw_value, "", f"is not a readable map "
                                        f"({type(exc).__name__}: {exc})")
            return None, None
    return path, content


def _parse_leaf(name, raw, spec, P, base_dir):
    """(Parameter | FileParameter, display unit, file content) or None after problems."""
    n_before = len(P.items)
    for f in raw:
        if f not in LEAF_FIELDS:
            hint = did_you_mean(f, LEAF_FIELDS)
            P.add(f"{name}.{f}", f"{name}: unknown field '{f}' (a leaf has "
                                 f"{', '.join(LEAF_FIELDS)}{'; ' + hint if hint else ''})")
    needed = [f for f in LEAF_FIELDS if not (spec.kind == "file" and f == "bounds")]
    for f in needed:
        if f not in raw:
            P.add(name, f"{name}: missing field '{f}' (a leaf needs "
                        f"{', '.join(needed)})")
    if spec.kind == "file" and "bounds" in raw:
        P.add(name, f"{name}: a file has no bounds; remove 'bounds'")
    texts = {}
    for f in ("meaning", "source", "grade"):
        if f in raw:
            v = raw[f]
            if not isinstance(v, str) or not v.strip():
                P.value(f"{name}.{f}", v, "", "must be a non-empty string")
            else:
                texts[f] = v
    if "grade" in texts and texts["grade"] not in GRADES:
        P.choice(f"{name}.grade", texts["grade"], GRADES)
        texts.pop("grade")
    unit = raw.get("unit")
    entry = None
    if "unit" in raw:
        if not isinstance(unit, str):
            P.value(f"{name}.unit", unit, "", "must be a string naming a unit")
            unit = None
        elif spec.kind == "file":
            if unit != FILE_UNIT:
                P.value(f"{name}.unit", unit, "", f"must be \"{FILE_UNIT}\" (this key names "
                                                  "a file)")
        elif units.normalise(unit) == FILE_UNIT:
            P.add(f"{name}.unit", f"wrong unit: 'file' names a file, parameter '{name}' "
                                  f"wants {spec.si} ({units.quantity(spec.si)})")
            unit = None
        else:
            try:
                entry = units.check_dimension(unit, spec.si, name)
            except units.UnitError as exc:
                P.add(f"{name}.unit", f"{name}.unit = {show(unit)}: {exc}")
                unit = None
    if "value" not in raw or len(P.items) > n_before:
        # value checks need the unit; report what is known and stop here
        if "value" in raw and spec.kind != "file" and entry is not None:
            _number_list(name, raw["value"], spec, entry, P, unit)
        return None
    if spec.kind == "file":
        path, content = _file_leaf(name, raw["value"], P, base_dir)
        if path is None:
            return None
        return (FileParameter(value=raw["value"], path=path, meaning=texts["meaning"],
                              grade=texts["grade"], source=texts["source"], name=name),
                FILE_UNIT, content)
    value = _number_list(name, raw["value"], spec, entry, P, unit)
    bounds = raw["bounds"]
    ok_bounds = (isinstance(bounds, (list, tuple)) and len(bounds) == 2
                 and all(_is_number(b) and not math.isnan(b) for b in bounds))
    if not ok_bounds:
        P.value(f"{name}.bounds", bounds, "", "must be [lower, upper]: two numbers in the "
                                              "value's unit (inf allowed)")
        return None
    if not bounds[0] <= bounds[1]:
        P.value(f"{name}.bounds", bounds, "", "are reversed; lower must not exceed upper")
        return None
    if value is _BAD:
        return None
    si_value, si = units.to_si(value, unit, spec.si, name)
    si_bounds, _ = units.to_si(tuple(float(b) for b in bounds), unit, spec.si, name)
    if not _in_bounds(name, raw["value"], si_value, si_bounds, bounds, unit, P):
        return None
    try:
        p = Parameter(value=si_value, unit=si, bounds=tuple(si_bounds), meaning=texts["meaning"],
                      grade=texts["grade"], source=texts["source"], name=name)
    except ParameterError as exc:  # pragma: no cover - the checks above come first
        P.add(name, str(exc))
        return None
    return p, units.normalise(unit), None


# ---------------------------------------------------------------- the set

class ParameterSet(Mapping):
    """Dotted name -> :class:`Parameter` (SI) of one engine; file leaves are :class:`FileParameter`.

    Read-only.  ``origin`` is the file it came from (for messages), ``warnings`` the
    warnings raised while reading it.
    """

    def __init__(self, params, display, *, origin="<set>", path=None, base_dir=None,
                 contents=None, warnings=()):
        self._params = dict(params)
        self._display = dict(display)
        self.origin = origin
        self.path = path
        self.base_dir = base_dir
        self._contents = dict(contents or {})
        self.warnings = tuple(warnings)

    # -- mapping
    def __getitem__(self, name):
        try:
            return self._params[name]
        except KeyError:
            hint = did_you_mean(name, self._params)
            raise KeyError(f"unknown parameter '{name}'" + (f" ({hint})" if hint else "")) \
                from None

    def __iter__(self):
        return iter(self._params)

    def __len__(self):
        return len(self._params)

    def __repr__(self):
        return f"<ParameterSet from {self.origin}: {len(self)} parameters>"

    _MISSING = object()

    def get(self, name, default=_MISSING):
        """The parameter ``name``; unknown names raise KeyError naming close matches
        (unless ``default`` is given)."""
        if default is not ParameterSet._MISSING and name not in self._params:
            return default
        return self[name]

    def value(self, name):
        """The SI value of ``name`` (a path for file keys)."""
        p = self[name]
        return p.path if isinstance(p, FileParameter) else p.value

    def file(self, name) -> Path:
        """The resolved path of the file key ``name``."""
        p = self[name]
        if not isinstance(p, FileParameter):
            raise KeyError(f"parameter '{name}' is not a file")
        return p.path

    def content(self, name):
        """What the file key ``name`` was read into (the turbocharger map objects)."""
        self.file(name)
        return self._contents.get(name)

    def names(self) -> list:
        """All dotted names, in file order (computed keys the file left out at the end)."""
        return list(self._params)

    def display_unit(self, name) -> str:
        """The unit the value was written in (used by :meth:`to_toml` and :meth:`table`)."""
        self[name]
        return self._display.get(name, self._params[name].unit)

    def si_values(self) -> dict:
        """name -> SI value (paths for file keys)."""
        return {n: self.value(n) for n in self._params}

    def cylinder_values(self) -> dict:
        """Values keyed as :mod:`engine_model.cylinder.defaults` names them."""
        return {mod: self._params[f].value for f, mod in CYLINDER_NAMES.items()}

    def friction_values(self) -> dict:
        """Values keyed as :mod:`engine_model.friction.defaults` names them."""
        return {mod: self._params[f].value for f, mod in FRICTION_NAMES.items()}

    # -- changes
    def override(self, path, value, unit=None, origin="override"):
        """A copy with parameter ``path`` set to ``value``.

        ``value`` is SI unless ``unit`` is given (then it is converted, after checking
        that the unit measures the right quantity).  A table takes a sequence, a file
        key a path (relative paths from the current directory).  The value is checked
        against the parameter's bounds and the whole set against the engine-level
        checks; computed keys (:data:`FORMULAS`) follow their inputs and cannot be
        set themselves.  Problems raise :class:`ConfigError`.
        """
        return self.with_overrides({path: value if unit is None else {"value": value,
                                                                     "unit": unit}},
                                   origin=origin)

    def with_overrides(self, overrides: Mapping, origin="override", prefix="", lines=None,
                       base_dir=None):
        """A copy with several parameters changed at once (then checked as a whole).

        ``overrides`` maps dotted names to an SI value, a ``{"value": v, "unit": u}``
        table, or a ``(value, unit)`` pair.  All problems are collected; messages name
        ``origin`` and the key as ``prefix + name`` (``overrides.geometry.bore`` in a
        scenario file).  ``base_dir`` resolves relative file names (default: cwd).
        """
        P = Problems(origin, lines)
        params, display, contents = dict(self._params), dict(self._display), dict(self._contents)
        for name, item in overrides.items():
            key = prefix + str(name)
            value, unit = _split_override(item)
            if name in FORMULAS:
                P.add(key, f"{key} cannot be set: it is computed as {FORMULAS[name].text}; "
                           "set those instead")
                continue
            spec = SCHEMA.get(name)
            if spec is None and name in params:
                spec = Spec(params[name].unit if not isinstance(params[name], FileParameter)
                            else FILE_UNIT, "file" if isinstance(params[name], FileParameter)
                            else ("array" if isinstance(params[name].value, tuple) else "scalar"))
            if spec is None:
                P.unknown(key, [prefix + n for n in params], value)
                continue
            old = params.get(name)
            if spec.kind == "file":
                if unit not in (None, FILE_UNIT):
                    P.value(key, value, "", f"has unit {unit!r}; a file takes no unit")
                    continue
                path, content = _file_leaf(key, value, P, base_dir or Path.cwd())
                if path is None:
                    continue
                base = old if old is not None else FileParameter(
                    value=str(value), path=path, meaning="set by override", grade="D",
                    source=str(origin))
                params[name] = replace(base, value=str(path), path=path)
                display[name] = FILE_UNIT
                if content is not None:
                    contents[name] = content
                continue
            shown_unit = unit if unit is not None else spec.si
            if unit is not None:
                if not isinstance(unit, str):
                    P.value(key, unit, "", "is not a unit name")
                    continue
                try:
                    entry = units.check_dimension(unit, spec.si, name)
                except units.UnitError as exc:
                    P.add(key, f"{key} = {show(value)} {unit}: {exc}")
                    continue
            else:
                entry = units.lookup(spec.si) if spec.si in units.UNITS else units.Unit(
                    spec.si, 1.0)
            if isinstance(value, list):
                value = tuple(value)
            number = _number_list(key, value, spec, entry, P, shown_unit)
            if number is _BAD:
                continue
            if unit is not None:
                si_value, _ = units.to_si(number, unit, spec.si, name)
            else:
                si_value = number
            if old is None:
                old = Parameter(value=si_value, unit=spec.si, meaning="set by override",
                                grade="D", source=str(origin), name=name)
            lo, hi = old.bounds
            shown_bounds = (units.from_si(lo, unit), units.from_si(hi, unit)) if unit else (lo, hi)
            if not _in_bounds(key, value, si_value, (lo, hi), shown_bounds, shown_unit, P):
                continue
            params[name] = replace(old, value=si_value)
            if unit is not None:
                display[name] = units.normalise(unit)
        if P:
            P.raise_if_any()
        # computed keys follow their inputs (no comparison with the old values)
        _apply_formulas(params, display, P, present=frozenset())
        _consistency(params, display, contents, P)
        P.raise_if_any()
        P.emit_warnings()
        return ParameterSet(params, display, origin=self.origin, path=self.path,
                            base_dir=self.base_dir, contents=contents,
                            warnings=self.warnings + tuple(P.warnings))

    # -- output
    def to_toml(self, header: str | None = None) -> str:
        """The set in the file format (values in the units they were written in, where
        that converts back exactly, else SI); :func:`loads_parameter_set` of the result
        gives an equal set."""
        lines = []
        head = header if header is not None else (
            f"engine parameters written by engine_model.config from {self.origin}")
        for h in head.splitlines():
            lines.append(f"# {h}".rstrip())
        groups: dict = {}
        for name in self._params:
            top, _, rest = name.partition(".")
            groups.setdefault(top, []).append((rest, name))
        for top, items in groups.items():
            lines.append("")
            lines.append(f"[{top}]")
            for rest, name in items:
                lines.append(f"{rest} = {self._leaf_toml(name)}")
        return "\n".join(lines) + "\n"

    def _leaf_toml(self, name):
        p = self._params[name]
        if isinstance(p, FileParameter):
            value = _file_value_for_writing(p.path)
            fields = [("value", _toml_value(value)), ("unit", _toml_value(FILE_UNIT))]
        else:
            unit, value, bounds = self._in_display_unit(name)
            fields = [("value", _toml_value(value)), ("unit", _toml_value(unit)),
                      ("bounds", _toml_value(list(bounds)))]
        fields += [("meaning", _toml_value(p.meaning)), ("grade", _toml_value(p.grade)),
                   ("source", _toml_value(p.source))]
        return "{ " + ", ".join(f"{k} = {v}" for k, v in fields) + " }"

    def _in_display_unit(self, name, exact=True):
        """(unit, value, bounds) in the unit the value was written in.

        With ``exact`` (for writing files) a value that would not convert back to the
        same double is given in SI instead; computed keys are exempt, since loading
        recomputes them (they are written to 7 digits).
        """
        p = self._params[name]
        unit = self._display.get(name, p.unit)
        if unit in units.UNITS and unit != p.unit:
            if not exact:
                return unit, units.from_si(p.value, unit), tuple(
                    units.from_si(b, unit) for b in p.bounds)
            if name in FORMULAS:
                value = float(f"{units.from_si(p.value, unit):.7g}")
            else:
                value = _round_trip(p.value, unit)
            bounds = tuple(_round_trip(b, unit) for b in p.bounds)
            if value is not None and None not in bounds:
                return unit, value, bounds
        return p.unit, p.value, p.bounds

    def table(self) -> list:
        """Rows (name, value, unit, bounds, grade, meaning), values in the file's units."""
        rows = []
        for name, p in self._params.items():
            if isinstance(p, FileParameter):
                rows.append(Row(name, str(p.path), FILE_UNIT, None, p.grade, p.meaning))
                continue
            unit, value, bounds = self._in_display_unit(name, exact=False)
            rows.append(Row(name, value, unit, bounds, p.grade, p.meaning))
        return rows

    def format_table(self) -> str:
        """:meth:`table` as aligned text."""
        rows = [("name", "value", "unit", "bounds", "grade", "meaning")]
        for r in self.table():
            b = "" if r.bounds is None else f"[{show(r.bounds[0])}, {show(r.bounds[1])}]"
            rows.append((r.name, show(r.value), r.unit, b, r.grade, r.meaning))
        widths = [max(len(row[i]) for row in rows) for i in range(5)]
        return "\n".join("  ".join(c.ljust(w) for c, w in zip(row[:5], widths)) + "  " + row[5]
                         for row in rows)


def _split_override(item):
    if isinstance(item, dict):
        if set(item) - {"value", "unit"} or "value" not in item:
            return item, None  # reported as a wrong type by the value check
        return item["value"], item.get("unit")
    if (isinstance(item, tuple) and len(item) == 2 and isinstance(item[1], str)
            and not isinstance(item[0], str)):
        return item[0], item[1]
    return item, None


def _round_trip(v, unit):
    """``v`` (SI) in ``unit`` if it converts back to exactly ``v``, else None."""
    if isinstance(v, tuple):
        out = tuple(_round_trip(x, unit) for x in v)
        return None if None in out else out
    if isinstance(v, int) and not isinstance(v, bool):
        return v if units.from_si(v, unit) == v else None
    if math.isinf(v):
        return v
    x = units.from_si(v, unit)
    for digits in (12, 15, 17):
        cand = float(f"{x:.{digits}g}")
        if units.to_si(cand, unit)[0] == v:
            return cand
    return None


def _file_value_for_writing(path: Path) -> str:
    try:
        return path.resolve().relative_to(DATA_DIR).as_posix()
    except ValueError:
        return str(path.resolve())


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {v!r} as TOML")


# ---------------------------------------------------------------- loading

def _display_name(path: Path) -> str:
    try:
        path.resolve().relative_to(DATA_DIR)
        return path.name
    except ValueError:
        return str(path)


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
    origin = _display_name(path)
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
        r = _parse_leaf(name, raw, SCHEMA[name], P, base_dir)
        if r is None:
            continue
        params[name], display[name], content = r
        if content is not None:
            contents[name] = content
    missing = [n for n in REQUIRED_KEYS if n not in present and n not in seen]
    _report_missing(missing, P)
    _apply_formulas(params, display, P, present=present)
    _consistency(params, display, contents, P)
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


def _apply_formulas(params, display, P, present):
    """Compute the FORMULAS keys; check them against the file where it gives them."""
    for name, f in FORMULAS.items():
        if not all(i in params and not isinstance(params[i], FileParameter) for i in f.inputs):
            if name not in present:
                params.pop(name, None)
            continue
        try:
            v = float(f.fn(*(params[i].value for i in f.inputs)))
        except Exception:  # any failure of a formula is a problem of the inputs
            P.add(name, f"{name} cannot be computed as {f.text} from the values given")
            continue
        if not math.isfinite(v):
            P.add(name, f"{name} computed as {f.text} is not finite")
            continue
        old = params.get(name)
        if old is not None and name in present and old.value != v:
            if abs(old.value - v) > FORMULA_TOLERANCE * max(abs(v), 1e-300):
                # the file's copy is stale (an input was edited): say so, use the formula
                unit = display.get(name, old.unit)
                shown = units.from_si(old.value, unit) if unit in units.UNITS else old.value
                should = units.from_si(v, unit) if unit in units.UNITS else v
                P.warn(name, f"{name} = {show(shown)}{'' if unit == '1' else ' ' + unit} "
                             f"disagrees with {f.text} = {show(should)}"
                             f"{'' if unit == '1' else ' ' + unit}; the computed value is used "
                             "(update or delete the line)")
        if old is None:
            old = Parameter(value=v, unit=SCHEMA[name].si, meaning=f"computed: {f.text}",
                            grade="derived", source=f.text, name=name)
            display.setdefault(name, old.unit)
        lo, hi = old.bounds
        if not lo <= v <= hi:
            unit = display.get(name, old.unit)
            P.value(name, units.from_si(v, unit), unit,
                    f"(computed as {f.text}) is outside its bounds "
                    f"[{show(units.from_si(lo, unit))}, {show(units.from_si(hi, unit))}]")
            continue
        params[name] = replace(old, value=v)


# ---------------------------------------------------------------- engine-level checks

def _consistency(params, display, contents, P):
    """The checks that involve more than one parameter, or engine sense beyond bounds.

    Each check runs only when all its inputs were read without problems.
    """
    v = {n: p.value for n, p in params.items() if not isinstance(p, FileParameter)}

    def has(*names):
        return all(n in v for n in names)

    def q(name, value=None):
        """'name = value unit' in the unit the file used."""
        x = v[name] if value is None else value
        unit = display.get(name, params[name].unit)
        shown = units.from_si(x, unit) if unit in units.UNITS else x
        return f"{name} = {show(shown)}{'' if unit == '1' else ' ' + unit}"

    def deg(x):
        return f"{show(round(x / _DEG, 6))} deg"

    # -- geometry
    if has("geometry.rod_length", "geometry.crank_radius"):
        L, r = v["geometry.rod_length"], v["geometry.crank_radius"]
        if not L > r:
            P.add("geometry.rod_length", f"{q('geometry.rod_length')} must be longer than "
                                         f"{q('geometry.crank_radius')} (rod ratio r/L below 1)")
        elif L > 0 and r / L > 0.4:
            P.warn("geometry.rod_length", f"rod ratio r/L = {r / L:.3f} is unusually high "
                                          "(short rod; heavy-duty engines have 0.22-0.32)")
    if has("geometry.stroke", "geometry.crank_radius"):
        S, r = v["geometry.stroke"], v["geometry.crank_radius"]
        if abs(S - 2.0 * r) > 1e-6 * S:
            P.add("geometry.stroke", f"{q('geometry.stroke')} must be twice "
                                     f"{q('geometry.crank_radius')}")
    if has("geometry.compression_ratio"):
        if not v["geometry.compression_ratio"] > 1.0:
            P.add("geometry.compression_ratio", f"{q('geometry.compression_ratio')} must be "
                                                "above 1 (cylinder volume at BDC over TDC)")
    x_rod = "masses.rod_cg_from_crankpin"
    if has(x_rod, "geometry.rod_length"):
        x, L = v[x_rod], v["geometry.rod_length"]
        if not 0.0 < x < L:
            P.add(x_rod, f"{q(x_rod)} must lie between the pins, above 0 and "
                         f"below {q('geometry.rod_length')}")
    # -- masses
    if has("masses.rod", "masses.rod_reciprocating"):
        m, ml = v["masses.rod"], v["masses.rod_reciprocating"]
        if not ml < m:
            P.add("masses.rod_reciprocating", f"{q('masses.rod_reciprocating')} must be below "
                                              f"{q('masses.rod')}")
        elif has(x_rod, "geometry.rod_length") and v["geometry.rod_length"] > 0:
            expect = m * v[x_rod] / v["geometry.rod_length"]
            if abs(ml - expect) > 0.05 * m:
                P.warn("masses.rod_reciprocating",
                       f"{q('masses.rod_reciprocating')} differs from the statically "
                       f"equivalent split m_rod x_rod / L = {show(expect)} kg")
    for name, p in params.items():
        if isinstance(p, FileParameter) or name not in v:
            continue
        values = p.value if isinstance(p.value, tuple) else (p.value,)
        if p.unit in ("kg", "kg m^2", "m^2", "m^3") and not isinstance(p.value, tuple):
            if not p.value > 0:
                P.add(name, f"{q(name)} must be positive ({units.quantity(p.unit)})")
        elif p.unit in ("kg", "m", "K", "Pa", "1/s", "kg m^2", "m^3"):
            if any(x < 0 for x in values):
                P.add(name, f"{q(name)} must not be negative ({units.quantity(p.unit)})")
    # -- valves
    ev = {}
    for side in ("inlet", "exhaust"):
        o, c = f"valves.{side}.opens", f"valves.{side}.closes"
        if has(o, c):
            ev[side] = (v[o], v[c])
            dur = v[c] - v[o]
            if not dur > 0:
                P.add(c, f"{q(c)} must come after {q(o)} (events on the 720 deg cycle from "
                         "firing TDC; add 720 deg to an event after the cycle's end)")
            elif not 90 * _DEG <= dur <= 360 * _DEG:
                P.add(c, f"the {side} valve is open for {deg(dur)} ({q(o)} to {q(c)}); "
                         "between 90 and 360 deg is sensible")
    windows = {  # deg after firing TDC: each event near its dead centre
        "valves.exhaust.opens": (90, 270), "valves.exhaust.closes": (300, 450),
        "valves.inlet.opens": (270, 420), "valves.inlet.closes": (450, 720),
    }
    for name, (lo, hi) in windows.items():
        if has(name) and not lo * _DEG <= v[name] <= hi * _DEG:
            P.add(name, f"{q(name)} is outside its window [{lo}, {hi}] deg after firing TDC "
                        "(exhaust opens near expansion BDC at 180, overlap at gas-exchange TDC "
                        "at 360, inlet closes after intake BDC at 540)")
    if "inlet" in ev and "exhaust" in ev:
        if not ev["exhaust"][0] < ev["inlet"][0]:
            P.add("valves.inlet.opens", f"{q('valves.inlet.opens')} must come after "
                                        f"{q('valves.exhaust.opens')}")
        if not ev["exhaust"][1] < ev["inlet"][1]:
            P.add("valves.inlet.closes", f"{q('valves.inlet.closes')} must come after "
                                         f"{q('valves.exhaust.closes')}")
    if has("friction.valve_train.per_cylinder", "valves.inlet.count", "valves.exhaust.count"):
        n = v["valves.inlet.count"] + v["valves.exhaust.count"]
        if v["friction.valve_train.per_cylinder"] != n:
            P.add("friction.valve_train.per_cylinder",
                  f"{q('friction.valve_train.per_cylinder')} must equal valves.inlet.count + "
                  f"valves.exhaust.count = {n}")
    if has("friction.valve_train.max_lift", "valves.inlet.max_lift", "valves.exhaust.max_lift"):
        lift = max(v["valves.inlet.max_lift"], v["valves.exhaust.max_lift"])
        if abs(v["friction.valve_train.max_lift"] - lift) > 1e-9:
            P.warn("friction.valve_train.max_lift",
                   f"{q('friction.valve_train.max_lift')} differs from the gas-exchange valves' "
                   f"maximum lift {show(lift * 1e3)} mm")
    if has("valves.inlet.diameter", "valves.exhaust.diameter", "geometry.bore"):
        if not v["valves.inlet.diameter"] + v["valves.exhaust.diameter"] < v["geometry.bore"]:
            P.add("valves.inlet.diameter", f"{q('valves.inlet.diameter')} and "
                                           f"{q('valves.exhaust.diameter')} do not fit in "
                                           f"{q('geometry.bore')}")
    for side in ("inlet", "exhaust"):
        d, dp = f"valves.{side}.diameter", f"valves.{side}.port_diameter"
        if has(d, dp) and not v[dp] < v[d]:
            P.add(dp, f"{q(dp)} must be smaller than {q(d)}")
        if has(dp, "valves.stem_diameter") and not v["valves.stem_diameter"] < v[dp]:
            P.add("valves.stem_diameter", f"{q('valves.stem_diameter')} must be smaller than "
                                          f"{q(dp)}")
    # -- injection
    if has("injection.start", "valves.inlet.closes"):
        if not v["valves.inlet.closes"] - 4 * math.pi < v["injection.start"]:
            P.add("injection.start", f"{q('injection.start')} must come after inlet closing "
                                     f"({q('valves.inlet.closes')} is "
                                     f"{deg(v['valves.inlet.closes'] - 4 * math.pi)} from the "
                                     "next firing TDC)")
    if has("injection.start", "injection.duration", "valves.exhaust.opens"):
        end = v["injection.start"] + v["injection.duration"]
        if not end < v["valves.exhaust.opens"]:
            P.add("injection.duration", f"injection ends at {deg(end)} after firing TDC "
                                        f"({q('injection.start')}, "
                                        f"{q('injection.duration')}), not before "
                                        f"{q('valves.exhaust.opens')}")
    _table_pair(v, params, q, P, "injection.timing.speed", "injection.timing.start")
    if has("injection.timing.start") and "injection.start" in params:
        lo, hi = params["injection.start"].bounds
        for i, s in enumerate(v["injection.timing.start"]):
            if not lo <= s <= hi:
                P.add("injection.timing.start",
                      f"{q('injection.timing.start')}: element {i + 1} is outside the bounds of "
                      f"injection.start [{deg(lo)}, {deg(hi)}]")
    # -- engine
    if has("engine.strokes") and v["engine.strokes"] != 4:
        P.choice("engine.strokes", v["engine.strokes"], (4,))
    if has("engine.firing_order", "engine.cylinders"):
        order, n = v["engine.firing_order"], v["engine.cylinders"]
        # (the length test first: no range is built for an absurd cylinder count)
        if len(order) != n or sorted(order) != list(range(1, n + 1)):
            P.add("engine.firing_order", f"{q('engine.firing_order')} must name each of the "
                                         f"cylinders 1-{n} once (engine.cylinders = {n})")
        elif order[0] != 1:
            P.add("engine.firing_order", f"{q('engine.firing_order')} must start with cylinder 1 "
                                         "(cycles are counted from cylinder 1)")
    if has("engine.speed_min", "engine.speed_max"):
        lo, hi = v["engine.speed_min"], v["engine.speed_max"]
        if not lo < hi:
            P.add("engine.speed_max", f"{q('engine.speed_max')} must exceed "
                                      f"{q('engine.speed_min')}")
        else:
            for name in ("engine.max_power_speed", "engine.max_torque_speed"):
                if has(name) and not lo <= v[name] <= hi:
                    P.add(name, f"{q(name)} is outside the speed range "
                                f"[{q('engine.speed_min')}, {q('engine.speed_max')}]")
    if has("engine.swept_volume_total") and v["engine.swept_volume_total"] > 0:
        Vt = v["engine.swept_volume_total"]
        for bmep, what in (("engine.max_torque_bmep", "engine.max_torque"),
                           ("engine.max_power_bmep", "engine.max_power")):
            if not has(bmep, what):
                continue
            torque = v[what]
            if what == "engine.max_power":
                if not has("engine.max_power_speed") or v["engine.max_power_speed"] <= 0:
                    continue
                torque = v[what] / v["engine.max_power_speed"]
            expect = 4.0 * math.pi * torque / Vt
            if abs(v[bmep] - expect) > 0.02 * expect:
                P.warn(bmep, f"{q(bmep)} differs by more than 2 % from 4 pi torque / swept "
                             f"volume = {show(expect / 1e5)} bar")
    if _table_pair(v, params, q, P, "load.full_load.speed", "load.full_load.torque"):
        sp, tq = v["load.full_load.speed"], v["load.full_load.torque"]
        if any(t <= 0 for t in tq):
            P.add("load.full_load.torque", f"{q('load.full_load.torque')} must be positive")
        if has("engine.speed_min", "engine.speed_max") and not (
                sp[0] <= v["engine.speed_min"] + 1e-9 and sp[-1] >= v["engine.speed_max"] - 1e-9):
            P.add("load.full_load.speed", f"{q('load.full_load.speed')} must cover the speed "
                                          f"range [{q('engine.speed_min')}, "
                                          f"{q('engine.speed_max')}]")
        if has("engine.max_torque", "engine.max_torque_speed"):
            peak = max(tq)
            at = sp[tq.index(peak)]
            if (abs(peak - v["engine.max_torque"]) > 0.01 * v["engine.max_torque"]
                    or abs(at - v["engine.max_torque_speed"]) > 1.0 * _RPM):
                P.add("load.full_load.torque",
                      f"{q('load.full_load.torque')} peaks at {show(peak)} N m at "
                      f"{show(at / _RPM)} rpm, not at {q('engine.max_torque')} at "
                      f"{q('engine.max_torque_speed')} (within 1 %)")
        if has("engine.max_power", "engine.max_power_speed"):
            n = v["engine.max_power_speed"]
            power = _interp(n, sp, tq) * n
            if abs(power - v["engine.max_power"]) > 0.01 * v["engine.max_power"]:
                P.add("load.full_load.torque",
                      f"{q('load.full_load.torque')} gives {show(power / 1e3)} kW at "
                      f"{q('engine.max_power_speed')}, not {q('engine.max_power')} (within 1 %)")
    # -- crankshaft
    if (has("crankshaft.stiffness", "crankshaft.reduced_inertia", "crankshaft.first_mode_frequency")
            and v["crankshaft.reduced_inertia"] > 0 and v["crankshaft.stiffness"] >= 0):
        f2 = math.sqrt(v["crankshaft.stiffness"] / v["crankshaft.reduced_inertia"]) / (2 * math.pi)
        f1 = v["crankshaft.first_mode_frequency"]
        if f1 > 0 and not 0.5 * f1 <= f2 <= 2.0 * f1:
            P.warn("crankshaft.stiffness", f"two-mass natural frequency {f2:.1f} Hz is far from "
                                           f"{q('crankshaft.first_mode_frequency')}")
    # -- turbocharger
    tmap = contents.get("turbocharger.maps.turbine")
    if tmap is not None and has("turbocharger.turbine_peak_efficiency"):
        if abs(tmap.eta_max - v["turbocharger.turbine_peak_efficiency"]) > 0.03:
            P.warn("turbocharger.turbine_peak_efficiency",
                   f"{q('turbocharger.turbine_peak_efficiency')} differs from the turbine map's "
                   f"peak {tmap.eta_max:.3f}")
    if has("aftercooler.pressure_drop", "ambient.pressure"):
        if not v["aftercooler.pressure_drop"] < 0.5 * v["ambient.pressure"]:
            P.add("aftercooler.pressure_drop", f"{q('aftercooler.pressure_drop')} must be well "
                                               f"below {q('ambient.pressure')}")
    # -- fuel pump and governor
    if _table_pair(v, params, q, P, "fuel_pump.map.rack", "fuel_pump.map.fuel", strict_y=False):
        rack, fuel = v["fuel_pump.map.rack"], v["fuel_pump.map.fuel"]
        if has("governor.full_load_stop"):
            stop = v["governor.full_load_stop"]
            if not rack[0] <= stop <= rack[-1]:
                P.add("governor.full_load_stop", f"{q('governor.full_load_stop')} is outside "
                                                 f"the fuel-pump map {q('fuel_pump.map.rack')}")
            elif has("injection.mass_full_load"):
                full = _interp(stop, rack, fuel)
                m = v["injection.mass_full_load"]
                if abs(full - m) > 0.02 * max(m, 1e-12):
                    P.warn("fuel_pump.map.fuel", f"the fuel-pump map gives {show(full * 1e6)} mg "
                                                 f"at the full-load stop, "
                                                 f"{q('injection.mass_full_load')}")
    # -- friction
    if has("friction.rings.compression.gas_factors", "friction.rings.compression.count"):
        n = v["friction.rings.compression.count"]
        if len(v["friction.rings.compression.gas_factors"]) != n:
            P.add("friction.rings.compression.gas_factors",
                  f"{q('friction.rings.compression.gas_factors')} needs one factor per "
                  f"compression ring ({q('friction.rings.compression.count')})")
    if has("friction.oil.temperature", "friction.oil.vogel.theta2"):
        t_sing = 273.15 - v["friction.oil.vogel.theta2"]
        if not v["friction.oil.temperature"] > t_sing + 1.0:
            P.add("friction.oil.temperature", f"{q('friction.oil.temperature')} must be above "
                                              f"the Vogel singular temperature 273.15 K - Theta2 "
                                              f"= {show(t_sing)} K")
    names = ("friction.auxiliaries.oil_pump.torque", "friction.auxiliaries.oil_pump.pressure",
             "friction.auxiliaries.oil_pump.displacement",
             "friction.auxiliaries.oil_pump.efficiency")
    if has(*names) and v[names[3]] > 0:
        expect = v[names[1]] * v[names[2]] / (2 * math.pi * v[names[3]])
        if abs(v[names[0]] - expect) > 0.1 * max(expect, 1e-12):
            P.warn(names[0], f"{q(names[0])} differs from pressure x displacement / "
                             f"(2 pi efficiency) = {show(expect)} N m")


def _table_pair(v, params, q, P, xname, yname, strict_y=None):
    """Two arrays of one table: equal lengths, at least 2 points, x strictly rising."""
    if not (xname in v and yname in v):
        return False
    x, y = v[xname], v[yname]
    ok = True
    if len(x) != len(y):
        P.add(yname, f"{q(yname)} has {len(y)} values but {q(xname)} has {len(x)}")
        ok = False
    if len(x) < 2:
        P.add(xname, f"{q(xname)} needs at least 2 points")
        ok = False
    if any(b <= a for a, b in zip(x, x[1:])):
        P.add(xname, f"{q(xname)} must rise strictly")
        ok = False
    if ok and strict_y is False and any(b < a for a, b in zip(y, y[1:])):
        P.add(yname, f"{q(yname)} must not fall")
        ok = False
    return ok


def _interp(x, xs, ys):
    if x <= xs[0]:
        return ys[0]
    for (x0, y0), (x1, y1) in zip(zip(xs, ys), zip(xs[1:], ys[1:])):
        if x <= x1:
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    return ys[-1]


def interpolate(ps: ParameterSet, xname: str, yname: str, x: float) -> float:
    """Linear interpolation in the table (``xname``, ``yname``) of ``ps``, held beyond its ends."""
    return _interp(x, ps.value(xname), ps.value(yname))
