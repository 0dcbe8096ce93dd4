"""Simulation drivers: the steady state, the transient, the full-load curve and derivatives, all started from one Simulation object."""
