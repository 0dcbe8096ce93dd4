"""Shared test configuration.

Long physics runs carry the ``slow`` marker.  They are not skipped silently:
the default run deselects them and says so at the end of the session
(``pytest -m slow`` or ``pytest --run-slow`` runs them).

The README's test command runs the suite on two processes (pytest-xdist, ``-n 2 --dist
loadgroup``).  The tests that share the session's whole-engine runs (tests/runs/conftest.py)
carry ``xdist_group("headline_runs")`` so that one worker makes those runs once; the workers
report the deselected slow tests back to the controller, which lists them as a serial run
does.
"""
import os
from pathlib import Path

import pytest

# the suite runs the model functions uncompiled (a compile costs tens of seconds per model);
# tests/unit/core/test_compiled.py lifts this for the tests of compiling
os.environ.setdefault("ENGINE_MODEL_COMPILE", "0")
# and solves every steady state afresh (the CLI keeps solved ones in ~/.cache/engine_model/steady;
# tests/unit/simulation/test_steady_cache.py tests that cache in a temporary folder)
os.environ.setdefault("ENGINE_MODEL_STEADY_CACHE", "0")
# compiled model functions (engine_model.core.compiled) are cached here across test runs
os.environ.setdefault("ENGINE_MODEL_CACHE_DIR",
                      str(Path(__file__).resolve().parent.parent / ".pytest_cache"
                          / "engine_model_compiled"))


def pytest_addoption(parser):
    parser.addoption("--run-slow", action="store_true", help="also run tests marked slow")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--run-slow") or "slow" in (config.getoption("-m") or ""):
        return
    kept, slow = [], []
    for item in items:
        (slow if "slow" in item.keywords else kept).append(item)
    if slow:
        config.hook.pytest_deselected(items=slow)
        items[:] = kept
        config._slow_deselected = [i.nodeid for i in slow]
        if hasattr(config, "workeroutput"):  # an xdist worker: tell the controller
            config.workeroutput["slow_deselected"] = config._slow_deselected


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error):
    """xdist controller: keep the slow tests a worker deselected (each worker collects all)."""
    got = getattr(node, "workeroutput", {}).get("slow_deselected")
    if got and not getattr(node.config, "_slow_deselected", None):
        node.config._slow_deselected = list(got)


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    slow = getattr(config, "_slow_deselected", [])
    if slow:
        terminalreporter.write_line(
            f"{len(slow)} long physics test(s) marked 'slow' were deselected "
            "(run them with: python -m pytest --run-slow): " + ", ".join(slow))
