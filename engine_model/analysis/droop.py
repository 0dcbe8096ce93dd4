"""Speed droop of a load-change transient from the cycle-mean engine speed (one definition).

``summary.json`` (:func:`engine_model.analysis.cycles.summarise`), the sweep table and the
later sensitivity outputs all take their droop numbers from :func:`droop_outputs`, so the
names and meanings below are the only ones.

Inputs: the speed of the initial steady state ``n0`` [rpm] (the run's start, not a cycle
of the transient), and the cycle-mean speeds ``n_k`` [rpm] of the cycles k = 1 .. N after
the load change with their end times ``t_k`` [s] (``cycles.csv`` columns ``speed_rpm`` and
``time_s``; cycle k's mean speed is its crank angle 4 pi divided by its duration, so
``n_k`` is the mean over the interval (t_{k-1}, t_k], with t_0 the load change).

Outputs (keys of :func:`droop_outputs`, all in ``summary.json``):

* ``speed_min_rpm`` = min_k n_k, ``speed_min_cycle`` = the first k attaining it;
* ``speed_final_rpm`` = n_N (the last simulated cycle; on a run too short to settle this
  is simply the last cycle, not the settled speed);
* ``droop_max_rpm`` = n0 - min_k n_k  (maximum droop; negative for a speed rise);
* ``droop_final_rpm`` = n0 - n_N  (final droop);
* ``recovery_band`` = 0.01: the band, a fraction of the final speed;
* ``recovery_cycles`` = the last cycle k whose mean speed lies outside the band,
  |n_k - n_N| > band * n_N; 0 when no cycle lies outside (the speed never left the band).
  From cycle ``recovery_cycles + 1`` on every cycle-mean speed stays within the band.
* ``recovery_time_s`` = t_{recovery_cycles} - t_0: the time from the load change to the
  end of that last cycle outside the band, i.e. the time after which the cycle-mean speed
  stays within 1 % of the final speed; 0.0 when ``recovery_cycles`` is 0.  It is
  resolved to whole cycles (one cycle is 0.1 s at 1180 rpm) and, like the final speed,
  measured against the last simulated cycle: ``recovered`` is False when only the final
  cycle itself is inside the band (``recovery_cycles`` = N - 1), which means the run ended
  before the speed had settled and the recovery time is a lower bound.

Derivatives (for the sensitivity work).  ``droop_final_rpm`` is smooth in the parameters
(one cycle's speed).  ``recovery_*`` is piecewise constant in whole cycles (derivative zero
almost everywhere, undefined at the switches): not a quantity to differentiate.
``droop_max_rpm`` has a kink: min over cycles is smooth only while the minimising cycle
k* stays the same; then, by the envelope (Danskin) theorem, d(min)/dp = d n_{k*}/dp
exactly, and that is the derivative to use (:func:`envelope_weights` gives the one-hot
weights).  Where two cycles tie, the one-sided derivatives differ and a finite difference
straddling the switch agrees with neither; :func:`min_gap_rpm` (the second-smallest minus
the smallest cycle-mean speed) says how close a run is to such a switch.  The
alternative is a smooth minimum, :func:`soft_min` (log-sum-exp with temperature tau),
differentiable everywhere with the softmax weights, at the price of a bias:
-tau ln N <= soft_min - min <= 0, and about -tau ln(m) when m cycles lie within a
fraction of tau of the minimum (a settled run has many such cycles, so the bias is largest
there).  Measured on the 10 -> 75 % step (120 cycles, mean fmep; docs/sweeps.md): see
the table there.  This module reports the exact minimum; :func:`soft_min` is provided for
a differentiable alternative and is written for NumPy arrays and CasADi expressions alike.
"""
from __future__ import annotations

import math

import numpy as np

#: band around the final speed inside which the speed counts as recovered (fraction of it)
RECOVERY_BAND = 0.01

#: the droop outputs and their units (summary.json keys; sweep.csv headers add the unit)
UNITS = {
    "speed_initial_rpm": "rpm",
    "speed_min_rpm": "rpm",
    "speed_final_rpm": "rpm",
    "speed_min_cycle": "-",
    "droop_max_rpm": "rpm",
    "droop_final_rpm": "rpm",
    "recovery_time_s": "s",
    "recovery_cycles": "-",
    "recovery_band": "-",
    "recovered": "-",
}


def recovery_time(speeds_rpm, end_times_s, change_time_s=0.0, band=RECOVERY_BAND):
    """(``recovery_time_s``, ``recovery_cycles``) of cycle-mean speeds (module notes).

    The end of the last cycle whose mean speed lies more than ``band`` x the final speed
    from the final speed, counted from ``change_time_s``; (0.0, 0) when no cycle does.
    """
    n = np.asarray(speeds_rpm, dtype=float).ravel()
    t = np.asarray(end_times_s, dtype=float).ravel()
    if n.size == 0:
        return 0.0, 0
    final = float(n[-1])
    outside = np.flatnonzero(np.abs(n - final) > band * abs(final))
    last_out = int(outside[-1]) + 1 if outside.size else 0  # cycle number (1-based)
    return (float(t[last_out - 1] - change_time_s) if last_out else 0.0), last_out


def droop_outputs(speed_initial_rpm, speeds_rpm, end_times_s, change_time_s=0.0,
                  band=RECOVERY_BAND):
    """The droop outputs (module notes) of cycle-mean speeds after a load change, as a dict.

    ``speeds_rpm`` / ``end_times_s``: one value per cycle after the change, in order
    (k = 1 .. N); ``change_time_s``: the load change (t_0, the start of cycle 1).  With no
    cycle at all the speeds are those of the initial state and the droops zero.
    """
    n0 = float(speed_initial_rpm)
    n = np.asarray(speeds_rpm, dtype=float).ravel()
    t = np.asarray(end_times_s, dtype=float).ravel()
    if n.size != t.size:
        raise ValueError(f"droop_outputs: {n.size} speeds but {t.size} end times (one each "
                         "per cycle)")
    if not 0.0 < band < 1.0:
        raise ValueError(f"droop_outputs: band {band!r} must be a fraction in (0, 1)")
    if n.size == 0:
        return {"speed_initial_rpm": n0, "speed_min_rpm": n0, "speed_final_rpm": n0,
                "speed_min_cycle": 0, "droop_max_rpm": 0.0, "droop_final_rpm": 0.0,
                "recovery_time_s": 0.0, "recovery_cycles": 0, "recovery_band": band,
                "recovered": False}
    if not np.all(np.isfinite(n)):
        raise ValueError("droop_outputs: a cycle-mean speed is not finite")
    k_min = int(np.argmin(n))
    final = float(n[-1])
    recovery_s, last_out = recovery_time(n, t, change_time_s, band)
    return {
        "speed_initial_rpm": n0,
        "speed_min_rpm": float(n[k_min]),
        "speed_final_rpm": final,
        "speed_min_cycle": k_min + 1,
        "droop_max_rpm": n0 - float(n[k_min]),
        "droop_final_rpm": n0 - final,
        "recovery_time_s": recovery_s,
        "recovery_cycles": last_out,
        "recovery_band": band,
        # settled before the end: at least one cycle besides the last is inside the band
        "recovered": bool(n.size >= 2 and last_out < n.size - 1),
    }


def min_gap_rpm(speeds_rpm):
    """Second-smallest minus smallest cycle-mean speed [rpm] (inf with fewer than 2 cycles).

    How far the minimum is from a switch of the minimising cycle: a parameter change that
    moves two cycles' speeds apart by less than this keeps the envelope derivative valid.
    """
    n = np.sort(np.asarray(speeds_rpm, dtype=float).ravel())
    return float(n[1] - n[0]) if n.size >= 2 else math.inf


def envelope_weights(speeds_rpm):
    """One-hot weights of the minimising cycle: d(min)/dp = sum_k w_k d n_k/dp (Danskin)."""
    n = np.asarray(speeds_rpm, dtype=float).ravel()
    w = np.zeros(n.size)
    if n.size:
        w[int(np.argmin(n))] = 1.0
    return w


def _is_casadi(x):
    return type(x).__module__.startswith("casadi")


def soft_min(values, tau):
    """Smooth minimum -tau ln(sum_k exp(-x_k / tau)) of ``values`` (temperature ``tau`` > 0).

    Bounds: min - tau ln N <= soft_min <= min (equality on the right only for N = 1);
    its gradient is the softmax weights :func:`soft_min_weights`, which sum to 1.  Shifted
    by the exact minimum before exponentiating (no overflow); the shift cancels exactly, so
    the value and every derivative are those of the unshifted formula.  ``values``: a
    sequence or NumPy array, or a CasADi column (SX/MX/DM), for which a CasADi expression
    is returned.
    """
    if not tau > 0:
        raise ValueError(f"soft_min: tau {tau!r} must be positive (same unit as the values)")
    if _is_casadi(values):
        import casadi as ca

        x = ca.vec(values)
        m = ca.mmin(x)
        return m - tau * ca.log(ca.sum1(ca.exp(-(x - m) / tau)))
    x = np.asarray(values, dtype=float).ravel()
    if x.size == 0:
        raise ValueError("soft_min: no values")
    m = float(x.min())
    return m - tau * math.log(float(np.sum(np.exp(-(x - m) / tau))))


def soft_min_weights(values, tau):
    """d soft_min / d x_k: the softmax weights exp(-x_k / tau) / sum_j exp(-x_j / tau)."""
    x = np.asarray(values, dtype=float).ravel()
    e = np.exp(-(x - x.min()) / tau)
    return e / e.sum()


def soft_min_bias(values, tau):
    """soft_min - min [same unit as ``values``]: the smooth minimum's (negative) bias."""
    x = np.asarray(values, dtype=float).ravel()
    return soft_min(x, tau) - float(x.min())
