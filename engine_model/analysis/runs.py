"""A transient run together with its per-cycle table (the common case for studies and tests)."""
from __future__ import annotations

from engine_model.analysis.cycles import cycle_table


def transient_with_table(sim, **kwargs):
    """``sim.transient(**kwargs)`` with ``result.cycles`` filled by :func:`.cycles.cycle_table`.

    The driver itself leaves ``cycles`` empty (a driver does not import the
    analysis layer); this is the one place that joins the two.
    """
    res = sim.transient(**kwargs)
    if res.trace:
        res.cycles = cycle_table(res, sim.parameters)[:kwargs["cycles"]]
    return res
