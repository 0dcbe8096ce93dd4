"""Figures of a run from its cycle table: the response (speed, rack, boost, turbocharger
speed) and the fuelling of each cylinder, against cycle."""
from __future__ import annotations

from pathlib import Path


def plot_cycles(rows, out_dir, title=""):
    """``response.png`` and ``fuelling.png`` in ``out_dir`` from cycle-table rows; the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not rows:
        return []
    k = [r["cycle"] for r in rows]
    fig, ax = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    ax[0].plot(k, [r["speed_rpm"] for r in rows])
    ax[0].set_ylabel("engine speed [rpm]")
    ax[1].plot(k, [r["rack"] for r in rows])
    ax[1].set_ylabel("fuel pump rack [-]")
    ax[2].plot(k, [r["boost_bar"] for r in rows])
    ax[2].set_ylabel("boost pressure [bar]")
    ax[3].plot(k, [r["turbocharger_speed_rpm"] / 1e3 for r in rows])
    ax[3].set_ylabel("turbocharger speed [krpm]")
    ax[3].set_xlabel("engine cycle [-]")
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle(title or "Transient response")
    fig.tight_layout()
    files = [Path(out_dir) / "response.png"]
    fig.savefig(files[0], dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(8, 4))
    for key in [c for c in rows[0] if c.startswith("fuel_cyl")]:
        ax.plot(k, [r[key] for r in rows], label=key[5:-3])
    ax.set_xlabel("engine cycle [-]")
    ax.set_ylabel("fuel injected [mg/cycle]")
    ax.legend(ncol=3, fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title("Fuelling of each cylinder")
    fig.tight_layout()
    files.append(Path(out_dir) / "fuelling.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    return files
