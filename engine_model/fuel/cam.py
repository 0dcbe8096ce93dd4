"""The pump cam: plunger lift and speed against crank angle.

The cam turns at half crank speed; its profile is given in crank degrees.  Lift
rises over ``beta`` from the base circle to the full lift H and falls back over the
next ``beta`` (a harmonic profile, velocity zero at base circle and at full lift):

    h(u) = H (1 - cos(pi u)) / 2,   u = (phi - phi_0) / beta  in [0, 2],  h = 0 elsewhere

periodic over 720 deg CA.  The lift is continuously differentiable (the velocity
H pi / (2 beta) sin(pi u) omega is continuous); only the acceleration jumps, at the
base circle, as it does on a real cam with a ramp.  Real jerk-pump cams are tangential
or of constant velocity; the harmonic profile is grade D (the cam is not published).
"""
from __future__ import annotations

import math

import casadi as ca

CYCLE = 4.0 * math.pi


def cam_phase(phi, phi_0):
    """Crank angle since the start of the rise, reduced to [0, 4 pi)."""
    x = phi - phi_0
    return x - CYCLE * ca.floor(x / CYCLE)


def lift(phi, phi_0, beta, H):
    """Plunger lift h [m] at crank angle ``phi`` [rad]."""
    u = cam_phase(phi, phi_0) / beta
    return ca.if_else(u < 2.0, 0.5 * H * (1.0 - ca.cos(math.pi * u)), 0.0)


def lift_rate(phi, phi_0, beta, H):
    """dh/dphi [m/rad]; times the crank speed it is the plunger speed."""
    u = cam_phase(phi, phi_0) / beta
    return ca.if_else(u < 2.0, 0.5 * H * math.pi / beta * ca.sin(math.pi * u), 0.0)
