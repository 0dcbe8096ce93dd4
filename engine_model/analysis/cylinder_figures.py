"""Per-cycle figures of a single cylinder from a per-degree trace."""
from __future__ import annotations

import math

import numpy as np


def cycle_figures(res, prefix="cyl", evo_deg=130.0, soi_deg=None):
    """Figures of the cycle held in ``res`` (one 720 deg cycle, any start angle).

    Crank angles are degrees from firing TDC.  Definitions:

    * start of injection: the injected fuel reaches 1 % of the cycle's injection;
    * start of combustion: the burnt fuel reaches 1 % of the cycle's injection;
    * ignition delay: their difference (deg CA);
    * burnt by EVO: fuel burnt between the start of the trace and exhaust valve
      opening, over the fuel injected in the cycle;
    * indicated efficiency: integral p dV over the fuel energy injected;
    * wall heat: heat to the walls over the fuel energy injected.
    """
    g = lambda n: np.asarray(res[f"{prefix}.{n}"])  # noqa: E731
    phi = np.degrees(g("phi"))
    # the angle where the trace starts, wrapped to (-360, 360] around firing TDC
    phi_rel = phi - 720.0 * np.floor((phi[0] + 360.0) / 720.0)
    inj = g("fuel_injected_total") - g("fuel_injected_total")[0]
    burnt = g("fuel_burnt_total") - g("fuel_burnt_total")[0]
    m_inj = inj[-1]
    i_soi = int(np.argmax(inj > 0.01 * m_inj))
    i_soc = int(np.argmax(burnt > 0.01 * m_inj))
    p = g("p")
    i_pmax = int(np.argmax(p))
    lhv = 42.5e6
    W = float(np.trapezoid(p, g("V")))
    t = np.asarray(res.t)
    Q_wall = float(np.trapezoid(g("heat_loss_rate"), t))
    Q_fuel = m_inj * lhv
    i_evo = int(np.argmin(np.abs(phi_rel - evo_deg)))
    mass_in = g("mass_intake")[-1] - g("mass_intake")[0]
    mass_out = g("mass_exhaust")[-1] - g("mass_exhaust")[0]
    return {
        "fuel_injected_mg": m_inj * 1e6,
        "start_of_injection_deg": float(phi_rel[i_soi]),
        "start_of_combustion_deg": float(phi_rel[i_soc]),
        "ignition_delay_deg": float(phi_rel[i_soc] - phi_rel[i_soi]),
        "p_max_bar": float(p[i_pmax] / 1e5),
        "p_max_angle_deg": float(phi_rel[i_pmax]),
        "burnt_by_evo": float(burnt[i_evo] / m_inj) if m_inj > 0 else math.nan,
        "indicated_work_J": W,
        "imep_bar": W / (np.max(g("V")) - np.min(g("V"))) / 1e5,
        "indicated_efficiency": W / Q_fuel if Q_fuel > 0 else math.nan,
        "wall_heat_fraction": Q_wall / Q_fuel if Q_fuel > 0 else math.nan,
        "air_in_kg": float(mass_in),
        "exhaust_out_kg": float(mass_out),
        "mass_balance_error": float((mass_in + burnt[-1] - mass_out) / mass_out)
        if mass_out else math.nan,
        "air_fuel_ratio": float(mass_in / m_inj) if m_inj > 0 else math.inf,
        "T_max_K": float(np.max(g("T"))),
    }
