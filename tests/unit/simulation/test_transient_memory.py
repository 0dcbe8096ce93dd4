"""The transient driver keeps only the traced rows of each chunk (issue 13, item 5: peak memory).

A chunk's result holds its rows as views into one matrix of everything the integrator
evaluated (traced names, every state, every algebraic variable).  Kept as views, 500 cycles
held all those matrices to the end of the run (2.07 GB peak); the rows must be copies.
"""
import numpy as np

from engine_model.core.results import SimulationResult
from engine_model.simulation.transient import _append_chunk


def _chunk(t0, n_points=721, n_rows=400):
    t = t0 + np.linspace(0.0, 1.0, n_points)
    Y = np.arange(n_rows * n_points, dtype=float).reshape(n_rows, n_points) + t0
    data = {f"q{i}": Y[i] for i in range(n_rows)}  # views into Y, as Simulator.run returns
    return SimulationResult(t, data, {k: "1" for k in data}), Y


def test_kept_rows_do_not_hold_the_chunk_matrix():
    names = ["q0", "q7"]
    chunks = {n: [] for n in names + ["time"]}
    first, Y1 = _chunk(0.0)
    second, Y2 = _chunk(1.0)
    _append_chunk(chunks, names, first)
    _append_chunk(chunks, names, second)
    for n in names:
        for part, Y in zip(chunks[n], (Y1, Y2)):
            assert part.base is None or not np.shares_memory(part, Y)
    # and the rows are the right ones: the first chunk whole, the next without its first point
    np.testing.assert_array_equal(chunks["q7"][0], Y1[7])
    np.testing.assert_array_equal(chunks["q7"][1], Y2[7][1:])
    assert chunks["time"][1].size == 720
