"""Seats and stops of the valve and the needle as smooth penalty contacts.

A rigid stop would make the lift a non-smooth (event-driven) variable; one DAE
integrated by IDAS needs a differentiable right-hand side instead.  A contact is a
stiff spring-damper acting only on the penetration d (m) into the stop:

    F = k_c d + c_c v_in s(d),   d = positive_part(penetration, eps),  s = smooth_step

with ``c_c = 2 zeta sqrt(k_c m)`` (critical damping for zeta = 1, so the body does not
bounce off its stop, as a seated valve in fuel does not).  The penetration at rest is
F / k_c: 1.5 um for the needle's 150 N preload at k_c = 1e8 N/m, a thousandth of its lift.
"""
from __future__ import annotations

from engine_model.core.smooth import positive_part, smooth_step


def contact_force(penetration, velocity_in, k_c, c_c, eps):
    """Force pushing a body out of a stop [N] (zero when the body is clear of it).

    ``penetration`` [m]: how far the body is inside the stop (negative when clear);
    ``velocity_in`` [m/s]: its rate (positive moving further in).
    """
    d = positive_part(penetration, eps)
    return k_c * d + c_c * velocity_in * smooth_step(penetration, eps)
