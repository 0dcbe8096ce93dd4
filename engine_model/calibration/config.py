"""Calibration configuration files (TOML): the data, the constants, the weights, the mode.

::

    [data]
    file = "data/synthetic_testbed.csv"    # test-bed data (docs/testbed-data.md), relative to this file
    truth = "data/synthetic_truth.json"    # optional: true values (synthetic data) for the report

    [fit]
    mode = "cylinder"                      # cylinder | engine (docs/calibration.md)
    parameters = ["combustion.K", "combustion.K_prime", "combustion.act0", "heat_transfer.a",
                  "friction.chen_flynn.alpha", "friction.chen_flynn.beta", "friction.chen_flynn.gamma"]
    quantities = ["p_max", "p_max_angle", "imep", "fmep", "brake_torque", "air_flow"]  # optional
    max_evaluations = 30                   # optional
    workers = 2                            # optional: points evaluated in parallel processes
    multistart = 1                         # optional: fits from this many starts, best kept

    [start]                                # optional: start values (SI); default: the parameter file's
    "combustion.K" = 0.7

    [bounds]                               # optional: [low, high] (SI); default: the parameter file's
    "combustion.K" = [0.1, 10.0]

    [sd]                                   # optional: default standard deviations (SI) where the
    p_max = 1.0e5                          # data have no <quantity>_sd column

Every problem is one line naming the file and the key (exit status 2 from the CLI).
"""
from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass
from pathlib import Path

from engine_model.calibration import names as cnames
from engine_model.calibration.cylinder_bed import OUTPUTS
from engine_model.calibration.engine_bed import ENGINE_OUTPUTS
from engine_model.calibration.fit import DEFAULT_PARAMETERS, DEFAULT_SD, MODES, FitSetup
from engine_model.parameters.errors import ConfigError, did_you_mean

#: what each mode can fit
MODE_OUTPUTS = {"cylinder": OUTPUTS, "engine": ENGINE_OUTPUTS}
_TABLES = {"data": {"file", "truth"},
           "fit": {"mode", "parameters", "quantities", "max_evaluations", "workers", "multistart"},
           "start": None, "bounds": None, "sd": None}


@dataclass
class CalibrationConfig:
    path: Path
    data_file: Path
    truth: dict | None
    mode: str
    setup: FitSetup


def _where(path, key):
    return f"{path.name}: {key}"


def load_calibration_config(path, params) -> CalibrationConfig:
    """Read and check a calibration config against the parameter set ``params``."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError([f"{path}: cannot read the calibration config ({exc})"]) from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError([f"{path.name}: not valid TOML ({exc})"]) from None
    problems = []
    for table, val in raw.items():
        if table not in _TABLES:
            hint = did_you_mean(table, list(_TABLES))
            problems.append(f"{path.name}: unknown table [{table}]" + (f" ({hint})" if hint else ""))
            continue
        keys = _TABLES[table]
        if keys is not None and isinstance(val, dict):
            for k in val:
                if k not in keys:
                    hint = did_you_mean(k, sorted(keys))
                    problems.append(f"{_where(path, f'{table}.{k}')}: unknown key"
                                    + (f" ({hint})" if hint else ""))
    data = raw.get("data", {})
    fit = raw.get("fit", {})
    data_file = None
    if "file" not in data:
        problems.append(f"{_where(path, 'data.file')}: missing (the test-bed data CSV)")
    else:
        data_file = (path.parent / str(data["file"])).resolve()
        if not data_file.exists():
            problems.append(f"{_where(path, 'data.file')} = {data['file']!r}: no such file "
                            f"({data_file})")
    truth = None
    if "truth" in data:
        tpath = (path.parent / str(data["truth"])).resolve()
        try:
            truth = json.loads(tpath.read_text())["true"]
        except (OSError, ValueError, KeyError) as exc:
            problems.append(f"{_where(path, 'data.truth')} = {data['truth']!r}: cannot read the "
                            f"true values ({exc})")
    mode = fit.get("mode", "cylinder")
    if mode not in MODES:
        hint = did_you_mean(str(mode), list(MODES))
        problems.append(f"{_where(path, 'fit.mode')} = {mode!r}: choose one of "
                        f"{', '.join(MODES)}" + (f" ({hint})" if hint else ""))
    names = fit.get("parameters", list(DEFAULT_PARAMETERS))
    known = params.names()
    for n in names:
        why = cnames.problem(params, n)
        if why:
            hint = did_you_mean(cnames.split(n)[0], known) if cnames.split(n)[0] not in known else ""
            problems.append(f"{_where(path, 'fit.parameters')}: {why}"
                            + (f" ({hint})" if hint else ""))
    quantities = fit.get("quantities")
    if quantities is not None:
        fittable = list(MODE_OUTPUTS.get(mode, OUTPUTS)) + ["pressure_trace"]
        for q in quantities:
            if q not in fittable:
                hint = did_you_mean(q, fittable)
                problems.append(f"{_where(path, 'fit.quantities')}: {q!r} cannot be fitted in "
                                f"{mode} mode" + (f" ({hint})" if hint else ""))
    start, bounds, sd = raw.get("start", {}), raw.get("bounds", {}), raw.get("sd", {})
    for n, v in start.items():
        if n not in names:
            problems.append(f"{_where(path, f'start.{n}')}: not among fit.parameters")
        elif not isinstance(v, (int, float)) or v <= 0:
            problems.append(f"{_where(path, f'start.{n}')} = {v!r}: a positive number (SI) is "
                            "needed")
    for n, v in bounds.items():
        if n not in names:
            problems.append(f"{_where(path, f'bounds.{n}')}: not among fit.parameters")
        elif (not isinstance(v, list) or len(v) != 2
              or not all(isinstance(b, (int, float)) for b in v) or not 0 < v[0] < v[1]):
            problems.append(f"{_where(path, f'bounds.{n}')} = {v!r}: [low, high] with "
                            "0 < low < high (SI) is needed")
    for q, v in sd.items():
        if q not in DEFAULT_SD:
            problems.append(f"{_where(path, f'sd.{q}')}: unknown quantity")
        elif not isinstance(v, (int, float)) or v <= 0:
            problems.append(f"{_where(path, f'sd.{q}')} = {v!r}: a positive number (SI) is needed")
    for key, lo in (("max_evaluations", 1), ("workers", 1), ("multistart", 1)):
        if key in fit and (not isinstance(fit[key], int) or isinstance(fit[key], bool)
                           or fit[key] < lo):
            problems.append(f"{_where(path, f'fit.{key}')} = {fit[key]!r}: a whole number "
                            f">= {lo} is needed")
    if problems:
        raise ConfigError(problems)
    setup = FitSetup(parameters=tuple(names), start=dict(start),
                     bounds={n: tuple(v) for n, v in bounds.items()},
                     quantities=tuple(quantities) if quantities is not None else None,
                     sd=dict(sd), max_iterations=fit.get("max_evaluations", 30),
                     workers=fit.get("workers", 1), multistart=fit.get("multistart", 1),
                     mode=mode)
    return CalibrationConfig(path, data_file, truth, mode, setup)
