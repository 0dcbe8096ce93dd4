"""Scenario files: what to run on which engine (run, load change, model options, engine file,
overrides), :func:`load_scenario` and :func:`apply_sets` for ``--set path=value``.

The engine parameter files themselves are :mod:`engine_model.parameters`.
"""
from engine_model.config.scenario import Scenario, apply_sets, load_scenario

__all__ = ["Scenario", "apply_sets", "load_scenario"]
