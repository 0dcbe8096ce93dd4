"""Bearing loads after a run: per-cycle maxima, loading rate, polar diagrams, Fig. 6 data.

Works on the per-degree trace of a transient (:class:`~engine_model.simulation.
transient.TransientResult`), whose names come from
:mod:`engine_model.crank.bearing_components`: ``bearings<c>.<bearing>_{x,y,total}``
for the small end, big end and crank pin of cylinder c, and
``main_journal<j>.<bearing>_{x,y,total}`` for the crank journal and main bearing
of journal j.

Per cycle (paper Fig. 11 and the text around it), for each of the five
bearings, over all cylinders (or journals) of the engine:

* ``<bearing>_max_kN``: the largest load (Eq. 10a) in the cycle;
* ``<bearing>_max_deg_after_firing_tdc``: where it occurs, in deg crank angle
  after the firing TDC of the cylinder whose load it is (for a journal: of the
  neighbouring cylinder that fired last before it).  The paper's 181-184 deg
  (firing TDC at 180 deg, engine-data.md section 1) are 1-4 deg here;
* ``<bearing>_max_at``: the cylinder (``cyl3``) or journal (``journal4``);
* ``<bearing>_loading_rate_kN_per_s``: (max of this cycle - max of the previous
  cycle) / duration of this cycle; NaN for the first cycle (no cycle before it
  in the trace).

Cycle windows: the report's cycle k spans crank angles 4 pi (k - 1) to 4 pi k
from the load change, cylinder 1's firing TDC at its start, so a cylinder's
firing peak can straddle a window edge (cylinder 1's peak a few degrees after
4 pi k, its rise before it).  Each cylinder's maximum in cycle k is therefore
taken over that cylinder's own cycle in the paper's convention, -180 to 540 deg
from its k-th firing TDC after the load change (at crank angle 4 pi (k - 1) +
offset), clipped to the trace; a journal uses the window of the neighbour
that fires first in the cycle, which holds the other neighbour's k-th firing
too, at least 60 deg from its edges (the firing offsets of adjacent cylinders
of the 1-5-3-6-2-4 engine differ by 240, 360 or 480 deg).  The loading rate divides by
the duration of the report's cycle k.  The peak is located on the trace's grid
(about 1 deg) and refined by a parabola through the three points around it.
"""
from __future__ import annotations

import math

import numpy as np

from engine_model.crank import bearing_loads as bl
from engine_model.crank import connecting_rod as rod

PER_CYLINDER = ("small_end", "big_end", "crank_pin")
PER_JOURNAL = ("crank_journal", "main_bearing")
BEARINGS = PER_CYLINDER + PER_JOURNAL
#: the frame each bearing's (x, y) of Eq. 5-9 is written in
OWN_FRAME = {"small_end": "rod", "big_end": "rod", "crank_pin": "crank",
             "crank_journal": "crank", "main_bearing": "engine"}


def _names(trace, prefix, bearing):
    """{number: trace name of the total} for components ``<prefix><n>``."""
    out = {}
    for name in trace:
        head, _, tail = name.partition(".")
        if tail == f"{bearing}_total" and head.startswith(prefix) and head[len(prefix):].isdigit():
            out[int(head[len(prefix):])] = name
    return dict(sorted(out.items()))


def _offsets(result, cylinders):
    """Firing offsets [rad] by cylinder: the model's own parameters, else the 1-5-3-6-2-4 order."""
    dae = (result.extra or {}).get("dae") if hasattr(result, "extra") else None
    out = {}
    for c in cylinders:
        par = getattr(dae, "parameters", {}).get(f"bearings{c}.offset") if dae else None
        out[c] = float(par.value) if par is not None else bl.firing_offset(c)
    return out


def _peak(phi, y, sel):
    """(value, crank angle) of the maximum of y over the samples ``sel``, parabola-refined."""
    idx = np.flatnonzero(sel)
    k = idx[int(np.argmax(y[idx]))]
    val, at = float(y[k]), float(phi[k])
    if idx[0] < k < idx[-1]:
        y0, y1, y2 = y[k - 1], y[k], y[k + 1]
        den = y0 - 2.0 * y1 + y2
        if den < 0.0:
            d = 0.5 * (y0 - y2) / den  # vertex offset in samples, within (-1/2, 1/2)
            h = 0.5 * (phi[k + 1] - phi[k - 1])
            at = float(phi[k] + d * h)
            val = float(y1 - 0.25 * (y0 - y2) * d)
    return val, at


def _after_tdc(phi_crank, offsets):
    """Degrees after the most recent firing TDC among ``offsets`` (crank angle phi_crank)."""
    return min(math.degrees((phi_crank - o) % (4.0 * math.pi)) for o in offsets)


def add_bearing_columns(result, rows):
    """Add the per-cycle bearing-load columns (module docstring) to the report's ``rows``."""
    tr = result.trace
    if not rows or not _names(tr, "bearings", "big_end"):
        return rows
    phi, t = tr["crank.phi"], tr["time"]
    cylinders = list(_names(tr, "bearings", "big_end"))
    offs = _offsets(result, cylinders)
    series = {}
    # (where, trace name, offsets of the cylinders loading it, offset of its cycle window)
    for b in PER_CYLINDER:
        series[b] = [(f"cyl{c}", nm, [offs[c]], offs[c])
                     for c, nm in _names(tr, "bearings", b).items()]
    for b in PER_JOURNAL:
        series[b] = []
        for j, nm in _names(tr, "main_journal", b).items():
            near = [offs[c] for c in bl.journal_cylinders(j, max(6, max(cylinders)))
                    if c in offs]
            series[b].append((f"journal{j}", nm, near, min(near)))
    previous = {}
    for row in rows:
        k = row["cycle"]
        lo, hi = 4 * math.pi * (k - 1), 4 * math.pi * k
        t0, t1 = np.interp([lo, hi], phi, t)
        for b, items in series.items():
            best = None
            for where, nm, o, start in items:
                tdc = lo + start  # this cylinder's k-th firing TDC after the load change
                sel = (phi >= tdc - math.pi) & (phi < tdc + 3.0 * math.pi)
                val, at = _peak(phi, np.asarray(tr[nm]), sel)
                if best is None or val > best[0]:
                    best = (val, at, where, o)
            val, at, where, o = best
            row[f"{b}_max_kN"] = val / 1e3
            row[f"{b}_max_deg_after_firing_tdc"] = _after_tdc(at, o)
            row[f"{b}_max_at"] = where
            row[f"{b}_loading_rate_kN_per_s"] = (
                (val - previous[b]) / 1e3 / (t1 - t0) if b in previous else math.nan)
            previous[b] = val
    return rows


def max_loading_rate(rows, bearing=None):
    """The largest per-cycle loading rate over the run: (kN/s, cycle, bearing).

    ``bearing=None`` takes the largest over all five bearings.  Returns
    (nan, None, None) when the rows carry no bearing columns or only one cycle.
    """
    best = (math.nan, None, None)
    for b in ([bearing] if bearing else BEARINGS):
        key = f"{b}_loading_rate_kN_per_s"
        for r in rows:
            val = r.get(key, math.nan)
            if not math.isnan(val) and (math.isnan(best[0]) or val > best[0]):
                best = (float(val), r["cycle"], b)
    return best


def bearing_summary(rows):
    """Headline numbers for a run's summary: the maximum loading rate and peak loads."""
    if not rows or "big_end_max_kN" not in rows[0]:
        return {}
    rate, cycle, b = max_loading_rate(rows)
    out = {"bearing_loading_rate_max_kN_per_s": None if math.isnan(rate) else round(rate, 6),
           "bearing_loading_rate_max_cycle": cycle, "bearing_loading_rate_max_bearing": b}
    for b in BEARINGS:
        out[f"{b}_load_max_kN"] = round(max(r[f"{b}_max_kN"] for r in rows), 6)
    return out


# ------------------------------------------------------------------ frames ---

def crank_to_engine_frame(x, y, phi):
    """Crank-frame components (Eq. 7, 8) in the engine frame of Eq. 9 (numpy).

    The same map as :func:`~engine_model.crank.bearing_loads.crank_to_engine_frame`
    (tangential unit (-cos phi, -sin phi), radial unit (-sin phi, cos phi));
    loads keep their meaning (B3 still the bearing's force on the crank).
    """
    c, s = np.cos(phi), np.sin(phi)
    x, y = np.asarray(x, float), np.asarray(y, float)
    return -x * c - y * s, -x * s + y * c


def rod_to_engine_frame(x, y, phi, r, L_rod):
    """Rod-frame components (Eq. 5, 6) in the engine frame of Eq. 9 (numpy).

    The rod frame has y along the rod towards the small end, (sin beta, cos
    beta) in engine components (pin at (-r sin phi, r cos phi), piston pin on
    the axis), and x across it in the sense of rotation, (-cos beta, sin beta).
    """
    sb = r / L_rod * np.sin(np.asarray(phi, float))
    cb = np.sqrt(1.0 - sb * sb)
    x, y = np.asarray(x, float), np.asarray(y, float)
    return -x * cb + y * sb, x * sb + y * cb


def engine_to_crank_frame(x, y, phi):
    """Inverse of :func:`crank_to_engine_frame` (a reflection: its own inverse)."""
    return crank_to_engine_frame(x, y, phi)


def load_in_frame(x, y, bearing, phi, frame, r=None, L_rod=None):
    """(x, y) of ``bearing``'s load in ``frame`` ("own", "engine" or "crank")."""
    if frame == "own" or frame == OWN_FRAME[bearing]:
        return np.asarray(x, float), np.asarray(y, float)
    if OWN_FRAME[bearing] == "engine":
        ex, ey = np.asarray(x, float), np.asarray(y, float)
    elif OWN_FRAME[bearing] == "rod":
        if r is None or L_rod is None:
            raise ValueError("rod-frame loads need r and L_rod")
        ex, ey = rod_to_engine_frame(x, y, phi, r, L_rod)
    else:
        ex, ey = crank_to_engine_frame(x, y, phi)
    if frame == "engine":
        return ex, ey
    if frame == "crank":
        return engine_to_crank_frame(ex, ey, phi)
    raise ValueError(f"frame must be 'own', 'engine' or 'crank', got {frame!r}")


# ------------------------------------------------------------- polar plots ---

def cycle_load_vector(result, bearing, number, cycle, frame="own", r=0.090, L_rod=0.340):
    """One cycle of a bearing's load vector from a trace: (deg after firing TDC, x, y) in N.

    ``number`` is the cylinder (small end, big end, crank pin) or journal
    (crank journal, main bearing).  The cycle is that cylinder's (for a journal:
    its first neighbour's) own: -180 to 540 deg after its ``cycle``-th firing
    TDC after the load change, clipped to the trace; add 180 deg for the
    paper's axis (firing TDC at 180 deg).  ``r`` and ``L_rod`` [m] are needed to
    turn rod-frame loads (small and big end) into another frame.
    """
    tr = result.trace
    prefix = "bearings" if bearing in PER_CYLINDER else "main_journal"
    base = f"{prefix}{number}.{bearing}"
    first = number if bearing in PER_CYLINDER else bl.journal_cylinders(number)[0]
    off = _offsets(result, [first])[first]
    tdc = 4 * math.pi * (cycle - 1) + off
    phi_c = tr["crank.phi"]
    sel = (phi_c >= tdc - math.pi) & (phi_c < tdc + 3 * math.pi)
    phi = phi_c[sel] - off  # this cylinder's crank angle (continuous)
    x, y = load_in_frame(tr[base + "_x"][sel], tr[base + "_y"][sel], bearing, phi, frame, r,
                         L_rod)
    return np.degrees(phi_c[sel] - tdc), x, y


def plot_polar(x, y, ax=None, label=None, unit="kN", title=None, mark_every_deg=None, deg=None):
    """Polar diagram of a load vector (paper Fig. 12, upper): the curve (x, y) traced over a cycle.

    Drawn in Cartesian axes with equal scaling, x to the right, y up, in the
    frame the components are given in; ``mark_every_deg`` with ``deg`` puts dots
    at that crank-angle spacing.  Returns the matplotlib axes.
    """
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6, 6))
    scale = {"kN": 1e-3, "N": 1.0}[unit]
    x, y = np.asarray(x) * scale, np.asarray(y) * scale
    ax.plot(x, y, lw=1.2, label=label)
    if mark_every_deg and deg is not None:
        deg = np.asarray(deg, float)
        marks = np.searchsorted(deg, np.arange(deg[0], deg[-1], mark_every_deg))
        marks = marks[marks < len(x)]
        ax.plot(x[marks], y[marks], ".", ms=4, color=ax.lines[-1].get_color())
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.axvline(0.0, color="0.6", lw=0.6)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"B_x [{unit}]")
    ax.set_ylabel(f"B_y [{unit}]")
    if title:
        ax.set_title(title)
    if label:
        ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax


def polar_diagram(result, bearing, number, cycle, frame="own", ax=None, r=0.090, L_rod=0.340,
                  **kw):
    """Polar diagram of one bearing over one cycle of a run (Fig. 12/13 style)."""
    deg, x, y = cycle_load_vector(result, bearing, number, cycle, frame, r, L_rod)
    fr = OWN_FRAME[bearing] if frame == "own" else frame
    kw.setdefault("title", f"{bearing.replace('_', ' ')} {number}, cycle {cycle} ({fr} frame)")
    return plot_polar(x, y, ax=ax, deg=deg, **kw)


# ------------------------------------------------------------------ Fig. 6 ---

def fig6_inertia_forces(params, speed_rpm, eps=0.0, n=721):
    """Inertia forces of both rod models over one cycle at ``speed_rpm`` (paper Fig. 6).

    ``params`` is a ParameterSet (or mapping with ``.value``).  Returns a dict
    of numpy arrays: ``deg`` (crank angle after firing TDC, 0-720; add 180 for
    the paper's axis), and every curve of
    :func:`~engine_model.crank.connecting_rod.inertia_force_comparison` in N
    (``lumped`` and ``rigid`` are the tangential inertia forces F_Tin of Eq. 28;
    the others are diagnostics).  ``eps`` is a constant crank acceleration.
    """
    v = params.value
    r, L = v("geometry.crank_radius"), v("geometry.rod_length")
    deg = np.linspace(0.0, 720.0, n)
    w = speed_rpm * 2.0 * math.pi / 60.0
    masses = (v("masses.piston"), v("masses.rod"), v("masses.rod_reciprocating"),
              v("masses.rod_cg_from_crankpin"), v("masses.rod_inertia"))
    # point by point in floats: the formulas are CasADi-generic and return floats for floats
    rows = [rod.inertia_force_comparison(math.radians(d), w, eps, r, L, *masses) for d in deg]
    out = {"deg": deg}
    for k in rows[0]:
        out[k] = np.array([float(row[k]) for row in rows])
    return out
