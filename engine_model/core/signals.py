"""Signal sources."""
from __future__ import annotations

from engine_model.core.component import Component
from engine_model.core.connectors import RealOutput


class Constant(Component):
    """A constant signal (e.g. zero jet power for a cylinder with its valves removed)."""

    def __init__(self, name, value=0.0, unit="1", meaning="constant signal"):
        super().__init__(name)
        self.parameter("value", value, unit, meaning=meaning, grade="D")
        self.out = self.port(RealOutput("out", unit))

    def equations(self, s, eq):
        eq.define(s.out.value, s.value)


class ExternalInput(Component):
    """An input of the whole model (piecewise constant in time), offered as a signal.

    Appears in the flat DAE as the input ``<name>.value``.
    """

    def __init__(self, name, start=0.0, unit="1", meaning="external input", nominal=1.0):
        super().__init__(name)
        self.input("value", unit, meaning, start=start, nominal=nominal)
        self.out = self.port(RealOutput("out", unit, nominal=nominal))

    def equations(self, s, eq):
        eq.define(s.out.value, s.value)
