"""The high-pressure pipe: pressure waves by a conservative finite-volume method of lines.

Why finite volumes and not the method of characteristics (the paper's): the whole
fuel system is one semi-explicit index-1 DAE integrated by IDAS with its own
adaptive steps, like the rest of the engine.  The method of characteristics marches
on its own space-time grid (dt = dx / a), so it would need its own stepping, coupled
to IDAS at each step; the method of lines instead turns the pipe into ordinary
differential equations in time -- N cell masses and N + 1 face mass flows -- that join
the DAE like any other component, keep the fuel balance exact (each face flow leaves
one cell and enters the next), and let IDAS choose the steps.  The price is numerical
dispersion of steep fronts (cells of L / N), checked against the analytic delay L / a.
"""
from __future__ import annotations

import math

from engine_model.core.component import Component
from engine_model.fuel import properties as fuel
from engine_model.fuel.hydraulics import HydraulicPort
from engine_model.fuel.parameters import PREFIX, declare_as, declare_fuel, detailed


def friction_gradient(u, rho, mu, d, u_smooth=1e-3):
    """Wall-friction pressure gradient [Pa/m] for mean speed u, positive along u.

    Laminar (Poiseuille, 32 mu u / d^2) and turbulent (Blasius, f = 0.316 Re^-1/4:
    0.158 rho^3/4 mu^1/4 d^-5/4 |u|^3/4 u) resistances combined as the root of the sum
    of their squares, which is smooth and follows the larger of the two; |u| is
    smoothed below ``u_smooth`` (a quasi-steady friction: the unsteady-friction
    corrections of water-hammer theory are not modelled).
    """
    lam = 32.0 * mu / d ** 2
    turb = 0.158 * rho ** 0.75 * mu ** 0.25 * d ** -1.25 * (u * u + u_smooth ** 2) ** 0.375
    return (lam * lam + turb * turb) ** 0.5 * u


class HighPressurePipe(Component):
    """Pipe of length L and bore d in N cells of length dx = L / N.

    Cell i (volume A dx, excess mass m_i = (rho_i - rho0) A dx, as in
    :class:`~.fuel_volume.FuelVolume`):

        dm_i/dt = q_i - q_(i+1),     p_i = p(rho0 + m_i / (A dx)), floored at p_vapour

    Face j between the pressures on either side (the end faces lie half a cell from
    the ports, so the pipe's inertance adds up to L / A):

        dq_j/dt = A (p_left - p_right) / l_j - A G(u_j),   u_j = q_j / (rho_j A)

    with G the friction gradient (:func:`friction_gradient`), rho_j the mean of the
    neighbouring cells and the convective term neglected (u / a is about 2 %).  The
    interior faces add an artificial viscosity nu (q_(j-1) - 2 q_j + q_(j+1)) / dx^2,
    nu = c_nu a0 dx: it acts on the momentum only (the fuel balance stays exact) and
    damps the grid-scale modes a central staggered scheme leaves undamped (the
    quasi-steady wall friction hardly touches them, unsteady friction would).  Small
    disturbances then travel at a = sqrt(K / rho) of the fuel (:mod:`.properties`).
    ``inlet`` (pump end) and ``outlet`` (nozzle end) take their pressures from the
    volumes connected there; the pipe sets their mass flows, q_0 and -q_N.
    """

    def __init__(self, name, params=None, p_start=1e5, cells=None, viscosity_coefficient=0.05):
        super().__init__(name)
        declare_fuel(self, params, cavitation=True)
        declare_as(self, params, {"L": PREFIX + "pipe_length", "d": PREFIX + "pipe_diameter",
                                  "mu": PREFIX + "fuel.viscosity"})
        n = int(detailed(params, "pipe.cells") if cells is None else cells)
        self.n = n
        self.parameter("c_nu", viscosity_coefficient, "1", (0.0, 1.0),
                       "artificial viscosity of the face flows, in units of a0 dx", "D",
                       "numerical: damps the grid-scale modes (0.5 a / dx for c = 0.05) that the "
                       "undamped staggered scheme leaves ringing; the pipe's fundamental loses "
                       "about 4 % per round trip to it")
        L, d = detailed(params, "pipe_length"), detailed(params, "pipe_diameter")
        rho0, K0, K1 = (self.parameters[k].value for k in ("rho0", "K0", "K1"))
        v_cell = math.pi / 4.0 * d ** 2 * L / n
        m0 = (fuel.density(p_start, rho0, K0, K1) - rho0) * v_cell
        self.state("m_ex", [m0] * n, "kg", nominal=rho0 * v_cell * 0.03, size=n,
                   meaning="fuel mass of each cell less rho0 times its volume")
        self.state("q", [0.0] * (n + 1), "kg/s", nominal=0.05, size=n + 1,
                   meaning="mass flow through each face, from the pump end on")
        self.variable("p", "Pa", "pressure of each cell", start=p_start, nominal=3e7, size=n)
        self.variable("rho", "kg/m^3", "fuel density of each cell (mass over volume)",
                      start=rho0, nominal=rho0, size=n)
        self.inlet = self.port(HydraulicPort("inlet"))
        self.outlet = self.port(HydraulicPort("outlet"))

    def equations(self, s, eq):
        n = self.n
        area = math.pi / 4.0 * s.d ** 2
        dx = s.L / n
        rho = [s.rho0 + s.m_ex[i] / (area * dx) for i in range(n)]
        p = [fuel.cavitating_pressure(fuel.pressure(r, s.rho0, s.K0, s.K1), s.p_vapour,
                                      s.cavitation_width) for r in rho]
        eq.define(s.rho, rho)
        eq.define(s.p, p)
        eq.der(s.m_ex, [s.q[i] - s.q[i + 1] for i in range(n)])
        left = [s.inlet.p] + p
        right = p + [s.outlet.p]
        rho_face = [rho[0]] + [0.5 * (rho[j - 1] + rho[j]) for j in range(1, n)] + [rho[-1]]
        nu = s.c_nu * fuel.wave_speed(0.0, s.rho0, s.K0, s.K1) * dx
        dq = []
        for j in range(n + 1):
            length = 0.5 * dx if j in (0, n) else dx
            u = s.q[j] / (rho_face[j] * area)
            rhs = area * ((left[j] - right[j]) / length
                          - friction_gradient(u, rho_face[j], s.mu, s.d))
            if 0 < j < n:
                rhs = rhs + nu * (s.q[j - 1] - 2.0 * s.q[j] + s.q[j + 1]) / dx ** 2
            dq.append(rhs)
        eq.der(s.q, dq)
        eq.define(s.inlet.mdot, s.q[0])
        eq.define(s.outlet.mdot, -s.q[n])
        eq.define(s.inlet.dV, 0.0)
        eq.define(s.outlet.dV, 0.0)
