"""Unit factors used throughout the package, defined once.

SI inside: these convert the user-facing units of crank angle and speed at the
edges (``speed_rpm * RPM`` is rad/s, ``angle_deg * DEG`` is rad).
"""
from __future__ import annotations

import math

#: rad/s per rpm
RPM = 2.0 * math.pi / 60.0
#: rad per degree
DEG = math.pi / 180.0
#: crank angle of one four-stroke cycle [rad]
CYCLE_ANGLE = 4.0 * math.pi
