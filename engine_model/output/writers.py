"""Run results as files people open in their own tools: JSON (rounded) and the cycles CSV.

* ``summary.json`` / ``run_info.json`` / ``steady.json``: :func:`write_json`, floats
  rounded to 6 significant digits and non-finite ones written as strings, keys sorted,
  so two runs of one scenario give identical files;
* ``cycles.csv``: :func:`write_cycles_csv`, one row per cycle of
  :func:`engine_model.analysis.cycles.cycle_table`.

The per-degree trace is :mod:`.trace`, the figures :mod:`.plots`.
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

#: significant digits of the floats in the JSON files
DIGITS = 10  # significant digits: enough for rpm to 1e-6 and for balances of 1e-7, stable in text


def rounded(obj, digits=DIGITS):
    """Floats rounded to ``digits`` significant digits, recursively; non-finite as strings.

    ``digits=None`` leaves finite floats as they are.
    """
    if isinstance(obj, float):
        if not math.isfinite(obj):
            return str(obj)
        return obj if digits is None else float(f"{obj:.{digits}g}")
    if isinstance(obj, dict):
        return {k: rounded(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [rounded(v, digits) for v in obj]
    if hasattr(obj, "dtype") and getattr(obj, "shape", None) == ():  # numpy scalars
        return rounded(obj.item(), digits)
    return obj


def write_json(obj, path, digits=DIGITS):
    """``obj`` as JSON (sorted keys, floats :func:`rounded` to ``digits``) to ``path``."""
    Path(path).write_text(json.dumps(rounded(obj, digits), indent=2, sort_keys=True) + "\n")
    return path


def write_cycles_csv(rows, path):
    """One line per cycle; floats with 9 significant digits; empty file without rows."""
    if not rows:
        Path(path).write_text("")
        return path
    keys = list(rows[0])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(keys)
        for r in rows:
            w.writerow([f"{r[k]:.9g}" if isinstance(r[k], float) else r[k] for k in keys])
    return path
