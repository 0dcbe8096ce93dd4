"""Fuel system: the fuel pump (components only)."""
