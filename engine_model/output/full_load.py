"""The full-load curve written as JSON, CSV and a figure beside the paper's Table 1 figures."""
from __future__ import annotations

import json
from pathlib import Path

from engine_model.simulation.full_load import FULL_LOAD_COLUMNS


def write_full_load(rows, out):
    """``full_load.json``, ``full_load.csv`` and ``full_load.png`` in directory ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "full_load.json").write_text(json.dumps(rows, indent=2) + "\n")
    keys = FULL_LOAD_COLUMNS
    lines = [",".join(keys)] + [",".join(f"{r[k]:.6g}" for k in keys) for r in rows]
    (out / "full_load.csv").write_text("\n".join(lines) + "\n")
    _plot(rows, out / "full_load.png")


def _plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = [r["speed_rpm"] for r in rows]
    fig, ax = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    ax[0, 0].plot(n, [r["brake_torque_Nm"] for r in rows], "o-")
    ax[0, 0].plot([1250], [1520], "k*", ms=12, label="paper: 1520 N m @ 1250 rpm")
    ax[0, 0].set_ylabel("brake torque [N m]")
    ax[0, 0].legend(fontsize=8)
    ax[0, 1].plot(n, [r["brake_power_kW"] for r in rows], "o-")
    ax[0, 1].plot([1500], [236], "k*", ms=12, label="paper: 236 kW @ 1500 rpm")
    ax[0, 1].set_ylabel("brake power [kW]")
    ax[0, 1].legend(fontsize=8)
    ax[1, 0].plot(n, [r["bsfc_g_per_kWh"] for r in rows], "o-")
    ax[1, 0].set_ylabel("bsfc [g/kWh]")
    ax[1, 1].plot(n, [r["boost_pressure_ratio"] for r in rows], "o-", label="boost ratio")
    ax[1, 1].plot(n, [r["air_fuel_ratio"] / 10 for r in rows], "s-", label="air-fuel ratio / 10")
    ax[1, 1].legend(fontsize=8)
    for a in ax[1]:
        a.set_xlabel("engine speed [rpm]")
    for a in ax.flat:
        a.grid(alpha=0.3)
    fig.suptitle("Full-load curve (steady states at full rack)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)

