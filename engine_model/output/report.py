"""Results of an engine run, in forms people open in their own tools.

* ``summary.json``: headline numbers with units in the key names;
* ``cycles.csv``: one row per cycle (cycle-mean values, per-cylinder fuel, balances);
* ``trace.h5``: the per-degree trace, one HDF5 dataset per quantity with its unit
  and meaning as attributes, on the crank-angle axis of the run;
* PNG figures of speed, rack, boost, turbocharger speed and fuelling against cycle.

Cycles are cut by the crank angle: cycle k spans crank angles 4 pi (k - 1) to
4 pi k after the load change (cycle 1 is the first cycle of cylinder 1 after
it; engine-data.md section 1).  Cycle means are time averages over that span.
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from engine_model.analysis.bearing_analysis import add_bearing_columns, bearing_summary
from engine_model.crank.crankshaft import twist_columns

RPM = 2.0 * math.pi / 60.0
LHV = 42.5e6


def _interp_cycle(t, phi, y, k):
    """Values of y over cycle k on whole degrees (0..720) and the time span."""
    lo, hi = 4 * math.pi * (k - 1), 4 * math.pi * k
    deg = np.linspace(lo, hi, 721)
    return np.interp(deg, phi, y), np.interp([lo, hi], phi, t)


def cycle_table(result):
    """Per-cycle rows from a :class:`~.transient.TransientResult` trace."""
    tr = result.trace
    t = tr["time"] if "time" in tr else None
    phi = tr["crank.phi"]
    if t is None:
        raise KeyError("trace has no time")
    n_full = int(math.floor(phi[-1] / (4 * math.pi) + 1e-9))
    cyl = result.extra["cylinders"]
    swept = result.extra["swept_volume"]
    rows = []
    for k in range(1, n_full + 1):
        lo, hi = 4 * math.pi * (k - 1), 4 * math.pi * k
        t0, t1 = np.interp([lo, hi], phi, t)
        sel = (t >= t0) & (t <= t1)
        ts = t[sel]

        def mean(name):
            return float(np.trapezoid(tr[name][sel], ts) / (ts[-1] - ts[0]))

        def delta(name):
            a, b = np.interp([t0, t1], t, tr[name])
            return float(b - a)

        speed = (hi - lo) / (t1 - t0) / RPM
        row = {"cycle": k, "time_s": float(t1), "speed_rpm": speed,
               "rack": mean("governor.rack"),
               "boost_bar": mean("inlet_manifold.p") / 1e5,
               "exhaust_pressure_bar": mean("exhaust_manifold.p") / 1e5,
               "exhaust_temperature_K": mean("exhaust_manifold.T"),
               "turbocharger_speed_rpm": mean("turbo.w") / RPM,
               "load_fraction": mean("load_fraction.value"),
               "load_torque_Nm": mean("brake.tau_load"),
               "friction_torque_Nm": mean("friction.torque"),
               "fmep_bar": mean("friction.fmep") / 1e5,
               "p_max_bar": max(float(np.max(tr[f"{c}.p"][sel])) for c in cyl) / 1e5,
               "compressor_out_of_map": float(np.max(tr["compressor.out_of_map"][sel])),
               "turbine_out_of_map": float(np.max(tr["turbine.out_of_map"][sel]))}
        row.update(twist_columns(tr, sel, ts))  # shaft twist, when the shaft is elastic
        fuel_total = air = exhaust = burnt = work = 0.0
        for c in cyl:
            f = delta(f"{c}.fuel_injected_total")
            row[f"fuel_{c}_mg"] = f * 1e6
            fuel_total += f
            air += delta(f"{c}.mass_intake")
            exhaust += delta(f"{c}.mass_exhaust")
            burnt += delta(f"{c}.fuel_burnt_total")
            work += delta(f"{c}.work")
        row["fuel_total_mg"] = fuel_total * 1e6
        row["imep_bar"] = work / swept / 1e5
        row["air_fuel_ratio"] = air / fuel_total if fuel_total > 0 else math.inf
        # the balances (filled in below from the traced flows, see balances.py): the worst
        # gas-path mass residual and the worst energy residual (cylinders, engine) of the cycle
        row["mass_balance_error"] = math.nan
        row["energy_balance_error"] = math.nan
        flags = []
        if row["compressor_out_of_map"] > 1e-3:
            flags.append("compressor outside its map")
        if row["turbine_out_of_map"] > 1e-3:
            flags.append("turbine outside its map")
        row["flags"] = "; ".join(flags)
        rows.append(row)
    # per-cycle maximum load, its crank angle and the loading rate of each bearing (Fig. 11)
    add_bearing_columns(result, rows)
    add_friction_columns(result, rows)
    add_balance_columns(result, rows)
    return rows


def add_friction_columns(result, rows):
    """With the detailed friction: the acting friction torque, reduced fmep per component.

    ``friction_torque_Nm`` and ``fmep_bar`` then describe the detailed model (the
    friction on the crank, sum of the cylinders' Eq. 26 torques, and its reduced
    fmep, corrected Eq. 32); the Chen-Flynn figures computed alongside (not acting)
    move to ``chen_flynn_*``.  Per component: ``fmep_<component>_bar`` and
    ``friction_share_<component>`` of the engine, and the cycle-mean top-ring film
    of cylinder 1 ``top_ring_film_mean_um``.
    """
    tr = result.trace
    if not rows or "fric1.torque" not in tr:
        return
    from engine_model.studies.friction_study import friction_per_cycle

    cyl = result.extra["cylinders"]
    per = friction_per_cycle(result, n_cylinders=len(cyl), n_cycles=len(rows))
    result.extra["friction_per_cycle"] = per  # the friction study's full per-cycle figures
    for row, f in zip(rows, per):
        row["chen_flynn_friction_torque_Nm"] = row["friction_torque_Nm"]
        row["chen_flynn_fmep_bar"] = row["fmep_bar"]
        total = f["engine_fmep_total"]
        row["fmep_bar"] = total / 1e5
        row["friction_torque_Nm"] = total * result.extra["swept_volume"] / (4 * math.pi)
        for key, val in f.items():
            if key.startswith("engine_fmep_") and key != "engine_fmep_total":
                comp = key[len("engine_fmep_"):]
                row[f"fmep_{comp}_bar"] = val / 1e5
                row[f"friction_share_{comp}"] = val / total if total else math.nan
        row["top_ring_film_mean_um"] = f["cyl1_film_mean_m"] * 1e6


def add_balance_columns(result, rows):
    """Mass and energy balance residuals of each cycle (columns; see :mod:`.balances`)."""
    from engine_model.analysis import balances

    spec = result.extra.get("balance_spec")
    if spec is None or not rows:
        return
    tr = result.trace
    t, phi = tr["time"], tr["crank.phi"]
    spans = [tuple(np.interp([4 * math.pi * (r["cycle"] - 1), 4 * math.pi * r["cycle"]], phi, t))
             for r in rows]
    for row, bal in zip(rows, balances.cycle_balances(tr.__getitem__, t, spec, spans)):
        row["mass_balance_error"] = bal["mass_balance_gas_path"]
        row["energy_balance_error"] = balances.worst([bal])[1]
        row.update(bal)
        row["balance_warnings"] = "; ".join(balances.warnings_for(bal))


def outcome_of(complete, reason):
    """Short outcome of a run: completed, integrator failure, stalled, over-speed."""
    if complete:
        return "completed"
    for key in ("integrator failure", "stalled", "over-speed"):
        if reason.startswith(key):
            return key
    return reason.split(":")[0]


def _cycle_list(ks):
    """[1, 2, 3, 7] -> '1-3, 7'."""
    out, start, prev = [], None, None
    for k in ks + [None]:
        if start is not None and (k is None or k != prev + 1):
            out.append(f"{start}" if start == prev else f"{start}-{prev}")
            start = None
        if k is not None and start is None:
            start = k
        prev = k
    return ", ".join(out)


def run_warnings(rows):
    """Warnings of a run, one line per kind: operation outside the maps, balances."""
    from engine_model.analysis import balances

    out = []
    for key, what in (("compressor_out_of_map", "compressor outside its map"),
                      ("turbine_out_of_map", "turbine outside its map")):
        ks = [r["cycle"] for r in rows if r.get(key, 0.0) > 1e-3]
        if ks:
            worst = max(r[key] for r in rows)
            out.append(f"{what} in cycle(s) {_cycle_list(ks)} (largest distance outside "
                       f"{worst:.3g}); results there are extrapolated")
    for key, limit, what, see in (
            ("mass_balance_error", balances.MASS_THRESHOLD, "gas-path mass balance", ""),
            ("energy_balance_error", balances.ENERGY_THRESHOLD, "energy balance",
             "; see the energy_balance_* columns")):
        # a residual beyond the limit, or not finite (NaN fails the comparison too)
        ks = [r["cycle"] for r in rows if not abs(r.get(key, 0.0)) <= limit]
        if ks:
            worst = max(abs(r[key]) for r in rows)
            out.append(f"{what} beyond {limit:.1%} in cycle(s) {_cycle_list(ks)} "
                       f"(worst {worst:.2e}{see})")
    return out


def summarise(rows, speed_initial_rpm, engine_time_s, complete, reason, failure=None):
    """Headline numbers of a run.  Deterministic: no wall time, dates or host names
    (those go to run_info.json), so two runs of one scenario give identical files."""
    speeds = np.array([r["speed_rpm"] for r in rows]) if rows else np.array([speed_initial_rpm])
    return {
        "speed_initial_rpm": round(float(speed_initial_rpm), 6),
        "speed_min_rpm": round(float(speeds.min()), 6),
        "speed_final_rpm": round(float(speeds[-1]), 6),
        "droop_max_rpm": round(float(speed_initial_rpm - speeds.min()), 6),
        "droop_final_rpm": round(float(speed_initial_rpm - speeds[-1]), 6),
        "cycles": len(rows),
        "engine_time_s": round(float(engine_time_s), 6),
        "complete": bool(complete),
        "outcome": outcome_of(complete, reason),
        "reason": reason,
        "failure": _rounded(failure) if failure else None,
        "warnings": run_warnings(rows),
        "speed_min_cycle": int(np.argmin(speeds)) + 1 if rows else 0,
        "boost_initial_bar": round(rows[0]["boost_bar"], 6) if rows else None,
        "boost_final_bar": round(rows[-1]["boost_bar"], 6) if rows else None,
        "rack_final": round(rows[-1]["rack"], 6) if rows else None,
        "max_mass_balance_error": max((abs(r["mass_balance_error"]) for r in rows), default=0.0),
        "max_energy_balance_error": max((r["energy_balance_error"] for r in rows), default=0.0),
        "max_energy_balance_error_engine": max((abs(r.get("energy_balance_engine", 0.0))
                                                for r in rows), default=0.0),
        "cycles_outside_maps": sum(1 for r in rows if r["flags"]),
        # maximum bearing loading rate over the run and peak bearing loads (when traced)
        **bearing_summary(rows),
    }


def _rounded(obj):
    """Floats rounded to 6 significant digits, recursively (stable JSON)."""
    if isinstance(obj, float):
        return float(f"{obj:.6g}") if math.isfinite(obj) else str(obj)
    if isinstance(obj, dict):
        return {k: _rounded(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_rounded(v) for v in obj]
    return obj


def write_cycles_csv(rows, path):
    if not rows:
        Path(path).write_text("")
        return
    keys = list(rows[0])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(keys)
        for r in rows:
            w.writerow([f"{r[k]:.9g}" if isinstance(r[k], float) else r[k] for k in keys])


def write_trace_h5(result, path):
    """The per-degree trace as HDF5: /crank_angle_deg plus one dataset per quantity."""
    import h5py

    tr = result.trace
    with h5py.File(path, "w") as f:
        f.attrs["description"] = ("per-degree trace of an engine-model run; crank_angle_deg is "
                                  "the crankshaft angle from the start of the run, 0 at cylinder "
                                  "1's firing TDC; SI units")
        phi = tr["crank.phi"]
        f.create_dataset("crank_angle_deg", data=np.degrees(phi), compression="gzip")
        f["crank_angle_deg"].attrs["unit"] = "deg"
        for name, values in tr.items():
            if name == "crank.phi":
                continue
            d = f.create_dataset(name.replace(".", "/"), data=np.asarray(values),
                                 compression="gzip")
            d.attrs["unit"] = result.units.get(name, "s" if name == "time" else "")
            d.attrs["name"] = name


def plot_cycles(rows, out_dir, title=""):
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


def write_json(obj, path):
    Path(path).write_text(json.dumps(obj, indent=2, sort_keys=True) + "\n")
