"""A sweep's merged table as files: ``sweep.csv`` (units in the headers) and ``sweep.png``.

The table is a list of rows (dicts, one per case, in the sweep's case order) and a list of
columns ``(key, unit)``; a header is ``key [unit]`` for numbers and ``key`` for text (case
name, status, outcome, reason, model choices).  Written deterministically (floats with 10
significant digits), so the same sweep gives the same file whichever way it was run.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

#: the outputs plotted against the swept variables
PLOTTED = ("droop_max_rpm", "droop_final_rpm", "recovery_time_s", "speed_final_rpm")


def header(key, unit):
    """``key [unit]`` (``key`` alone for a text column, unit None or empty)."""
    return f"{key} [{unit}]" if unit else key


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.10g}" if math.isfinite(v) else str(v)
    return str(v)


def write_sweep_csv(rows, columns, path):
    """``rows`` (dicts) under the headers of ``columns`` ((key, unit) pairs) to ``path``."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([header(k, u) for k, u in columns])
        for r in rows:
            w.writerow([_cell(r.get(k)) for k, _ in columns])
    return path


def _number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def plot_sweep(rows, variables, units, path, title="", outputs=PLOTTED):
    """The ``outputs`` of the completed rows against the first numeric swept variable.

    ``variables``: the swept paths (row keys), ``units``: key -> unit.  One panel per
    output; one line per combination of the other variables' values (the legend).  Without
    a numeric variable: one bar per case.  Rows without a value (failed cases) are left out.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = [r for r in rows if r.get("status") in ("completed", "incomplete")]
    numeric = [v for v in variables if done and all(_number(r.get(v)) for r in done)]
    fig, axes = plt.subplots(len(outputs), 1, figsize=(7.5, 2.4 * len(outputs) + 0.6),
                             squeeze=False)
    for ax, out in zip(axes[:, 0], outputs):
        ax.set_ylabel(header(out, units.get(out)), fontsize=8)
        ax.grid(True, alpha=0.3)
        if not done:
            ax.text(0.5, 0.5, "no completed case", ha="center", va="center",
                    transform=ax.transAxes)
            continue
        if numeric:
            x = numeric[0]
            others = [v for v in variables if v != x]
            groups = {}
            for r in done:
                groups.setdefault(tuple(r.get(v) for v in others), []).append(r)
            for key, rs in groups.items():
                rs = sorted(rs, key=lambda r: r[x])
                label = ", ".join(f"{v} = {_cell(k)}" for v, k in zip(others, key)
                                  if k is not None) or None
                ax.plot([r[x] for r in rs], [r.get(out, math.nan) for r in rs], "o-",
                        label=label, ms=4)
            ax.set_xlabel(header(x, units.get(x)), fontsize=8)
            if len(groups) > 1 and len(groups) <= 12:
                ax.legend(fontsize=6)
        else:
            names = [r["case"] for r in done]
            ax.bar(range(len(done)), [r.get(out, math.nan) for r in done])
            ax.set_xticks(range(len(done)), names, rotation=45, ha="right", fontsize=6)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
