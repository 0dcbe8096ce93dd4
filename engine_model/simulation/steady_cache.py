"""Solved steady states kept on disk, so a second run from the same point starts at once.

The key is a SHA-256 of everything the solution depends on: every parameter value of
the set (a map file by its content), the model options, the solver settings that
change the result, the operating point and the package's version.  An entry is a
pickle of the :class:`~engine_model.simulation.steady.SteadyState` without its flat
DAE (symbolic expressions, rebuilt when an analysis needs them); written under a
temporary name and renamed, so parallel runs share the directory safely.  An entry
that cannot be read is reported in one line, removed and solved again.

Location: ``$ENGINE_MODEL_STEADY_CACHE_DIR``, else ``~/.cache/engine_model/steady``.
Off unless ``SolverSettings.steady_cache`` is true (the CLI turns it on);
``ENGINE_MODEL_STEADY_CACHE=0`` turns it off everywhere (the test suite does).
"""
from __future__ import annotations

import dataclasses
import hashlib
import os
import pickle
import sys
import tempfile
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np

from engine_model.parameters.leaves import FileParameter

ENV_DIR = "ENGINE_MODEL_STEADY_CACHE_DIR"
ENV_SWITCH = "ENGINE_MODEL_STEADY_CACHE"
#: what an entry holds; part of the key
SCHEME = "steady-state/1"
#: solver settings that change a steady state's result
_SOLVER_FIELDS = ("rtol", "atol", "output_step_deg", "steady_max_cycles", "steady_tol",
                  "steady_max_steps_per_cycle", "compiled")


def enabled(solver) -> bool:
    """Whether ``solver`` asks for the cache and the environment does not forbid it."""
    return bool(solver.steady_cache) and os.environ.get(ENV_SWITCH, "1") != "0"


def cache_dir() -> Path:
    env = os.environ.get(ENV_DIR)
    return Path(env) if env else Path.home() / ".cache" / "engine_model" / "steady"


def _package_version():
    try:
        return version("engine-model")
    except PackageNotFoundError:
        return "source"


def key(sim, point) -> str:
    """Key of the steady state of ``sim`` at ``point`` (a dict of the solver's arguments)."""
    h = hashlib.sha256()
    h.update(f"{SCHEME}|{_package_version()}|".encode())
    params = sim.parameters
    for name in sorted(params.names()):
        par = params[name]
        if isinstance(par, FileParameter):
            h.update(f"{name}=file:".encode() + hashlib.sha256(par.path.read_bytes()).digest())
        else:
            h.update(f"{name}={np.asarray(par.value, dtype=float).tolist()!r};".encode())
    # the steady state is solved on the dyno model, which takes its fuel as an input whatever
    # the fuel system (engine.assembly): a detailed run shares the map run's entries
    h.update(repr(sorted(sim.options.replace(fuel_system="map").as_dict().items())).encode())
    h.update(repr([(f, getattr(sim.solver, f)) for f in _SOLVER_FIELDS]).encode())
    h.update(repr(sorted(point.items())).encode())
    return h.hexdigest()


def load(k):
    """The cached SteadyState of key ``k``, or None (a damaged entry is removed)."""
    path = cache_dir() / f"{k}.pickle"
    if not path.exists():
        return None
    try:
        with open(path, "rb") as f:
            return pickle.load(f)
    except Exception as err:  # noqa: BLE001 - any damage means: solve again
        print(f"engine-model: notice: steady-state cache entry {path.name} could not be read "
              f"({type(err).__name__}); it is removed and the state solved again",
              file=sys.stderr)
        path.unlink(missing_ok=True)
        return None


def store(k, state):
    """Keep ``state`` under key ``k`` (without its flat DAE)."""
    folder = cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    kept = dataclasses.replace(state, dae=None)
    fd, tmp = tempfile.mkstemp(prefix=f".{k}.", dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            pickle.dump(kept, f, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, folder / f"{k}.pickle")
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
