"""Bearing loads after a run: load frames, polar diagrams, Fig. 6 data.

Works on the per-degree trace of a transient result, whose names come from
:mod:`engine_model.crank.bearing_components`: ``bearings<c>.<bearing>_{x,y,total}``
for the small end, big end and crank pin of cylinder c, and
``main_journal<j>.<bearing>_{x,y,total}`` for the crank journal and main bearing
of journal j.  The per-cycle maxima and loading rates (paper Fig. 11) are columns of
the cycle table (:func:`engine_model.analysis.cycles.add_bearing_columns`); a
cylinder's own cycle is :func:`engine_model.analysis.cycles.cylinder_cycle_mask`.
"""
from __future__ import annotations

import math

import numpy as np

from engine_model.analysis.cycles import (
    PER_CYLINDER,
    cylinder_cycle_mask,
    firing_offsets,
)
from engine_model.crank import bearing_loads as bl
from engine_model.crank import connecting_rod as rod

#: the frame each bearing's (x, y) of Eq. 5-9 is written in
OWN_FRAME = {"small_end": "rod", "big_end": "rod", "crank_pin": "crank",
             "crank_journal": "crank", "main_bearing": "engine"}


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

def rod_geometry(result, cylinder=1, params=None):
    """(crank radius, rod length) [m]: from ``params`` when given, else the run's own model
    (the bearing component's parameters in ``result.dae``)."""
    if params is not None:
        return params.value("geometry.crank_radius"), params.value("geometry.rod_length")
    pars = getattr(getattr(result, "dae", None), "parameters", None) or {}
    try:
        return (float(pars[f"bearings{cylinder}.geometry_crank_radius"].value),
                float(pars[f"bearings{cylinder}.geometry_rod_length"].value))
    except KeyError:
        raise KeyError("the crank radius and rod length are neither given (params) nor "
                       f"parameters of the run's model (bearings{cylinder}.geometry_*)") from None


def cycle_load_vector(result, bearing, number, cycle, frame="own", params=None):
    """One cycle of a bearing's load vector from a trace: (deg after firing TDC, x, y) in N.

    ``number`` is the cylinder (small end, big end, crank pin) or journal
    (crank journal, main bearing).  The cycle is that cylinder's (for a journal:
    its first neighbour's) own: -180 to 540 deg after its ``cycle``-th firing
    TDC after the load change, clipped to the trace; add 180 deg for the
    paper's axis (firing TDC at 180 deg).  Turning rod-frame loads (small and big
    end) into another frame needs the crank radius and rod length: those of the
    run's model, or of ``params`` (a ParameterSet) when given (:func:`rod_geometry`).
    """
    tr = result.trace
    prefix = "bearings" if bearing in PER_CYLINDER else "main_journal"
    base = f"{prefix}{number}.{bearing}"
    first = number if bearing in PER_CYLINDER else bl.journal_cylinders(number)[0]
    off = firing_offsets(result, [first])[first]
    sel, tdc = cylinder_cycle_mask(tr, cycle, off)
    phi_c = tr["crank.phi"]
    phi = phi_c[sel] - off  # this cylinder's crank angle (continuous)
    r = L_rod = None
    if frame not in ("own", OWN_FRAME[bearing]) and OWN_FRAME[bearing] == "rod":
        r, L_rod = rod_geometry(result, first, params)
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


def polar_diagram(result, bearing, number, cycle, frame="own", ax=None, params=None, **kw):
    """Polar diagram of one bearing over one cycle of a run (Fig. 12/13 style)."""
    deg, x, y = cycle_load_vector(result, bearing, number, cycle, frame, params)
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
