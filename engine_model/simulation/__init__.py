"""Simulation drivers: the steady state, the transient, the full-load curve and derivatives,
all started from one :class:`~engine_model.simulation.simulation.Simulation`."""
from engine_model.simulation.settings import SolverSettings
from engine_model.simulation.simulation import Simulation

__all__ = ["Simulation", "SolverSettings"]
