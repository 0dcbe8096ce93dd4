"""Writes calibration/data/traces/example_point1.csv: an ILLUSTRATIVE pressure trace.

    python calibration/data/make_example_trace.py

Not measured and not the model's output: a single-zone sketch of point p1 of
example_testbed.csv (1180 rpm, 75 % load, boost 1.83 bar, exhaust 2.05 bar) - polytropic
compression from inlet BDC, a Wiebe heat release of 5.0 kJ from 4 deg before TDC over 45 deg,
constant gamma 1.35, a blowdown from EVO (130 deg) to exhaust BDC, and constant manifold
pressures in the exhaust and intake strokes - with 0.03 bar of seeded noise, to show the trace
format and its preparation in docs/testbed-data.md.  The geometry is the default engine's.
"""
from pathlib import Path

import numpy as np

from engine_model.crank.kinematics import cylinder_volume, dV_dphi

BORE, R, ROD, CR = 0.140, 0.090, 0.340, 17.7
GAMMA, Q_TOTAL, SOC, DURATION, A, M = 1.35, 5000.0, -4.0, 45.0, 5.0, 0.5
P_BOOST, P_EXH, EVO = 1.83e5, 2.05e5, 130.0


def volume(deg):
    return float(cylinder_volume(np.radians(deg), BORE, R, ROD, CR))


def closed_part(deg):
    """p over -180 .. EVO deg: explicit RK4 of dp/dphi for a single zone."""
    def rhs(phi, p):
        v, dv = volume(phi), float(dV_dphi(np.radians(phi), BORE, R, ROD)) * np.pi / 180.0
        x = (phi - SOC) / DURATION
        dq = 0.0 if not 0.0 < x < 1.0 else (
            Q_TOTAL * A * (M + 1) / DURATION * x ** M * np.exp(-A * x ** (M + 1)))
        return (GAMMA - 1.0) / v * dq - GAMMA * p / v * dv
    out, p, h = [P_BOOST], P_BOOST, 0.05
    fine = np.arange(-180.0, EVO + 1e-9, h)
    for phi in fine[:-1]:
        k1 = rhs(phi, p)
        k2 = rhs(phi + h / 2, p + h / 2 * k1)
        k3 = rhs(phi + h / 2, p + h / 2 * k2)
        k4 = rhs(phi + h, p + h * k3)
        p += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(p)
    return np.interp(deg, fine, out)


def main():
    deg = np.arange(-360.0, 361.0, 1.0)
    p = np.empty_like(deg)
    closed = (deg >= -180.0) & (deg <= EVO)
    p[closed] = closed_part(deg[closed])
    p_evo = closed_part(np.array([EVO]))[0]
    blow = (deg > EVO) & (deg <= 180.0)
    s = (deg[blow] - EVO) / (180.0 - EVO)
    p[blow] = P_EXH + (p_evo - P_EXH) * np.exp(-6.0 * s) * (1.0 - s)
    p[deg > 180.0] = P_EXH
    p[deg < -180.0] = P_BOOST
    # valve overlap around gas-exchange TDC: exhaust to boost pressure over 40 deg
    overlap = np.abs(np.abs(deg) - 360.0) <= 20.0
    t = np.clip((deg - 340.0) / 40.0, 0.0, 1.0)
    p[overlap & (deg > 0)] = P_EXH + (P_BOOST - P_EXH) * t[overlap & (deg > 0)]
    p[overlap & (deg < 0)] = P_EXH + (P_BOOST - P_EXH) * np.clip((deg[overlap & (deg < 0)] + 380.0)
                                                                 / 40.0, 0.0, 1.0)
    p += np.random.default_rng(1180).normal(0.0, 0.03e5, p.size)
    out = Path(__file__).resolve().parent / "traces" / "example_point1.csv"
    lines = ["# ILLUSTRATIVE, not measured: single-zone sketch of point p1 of example_testbed.csv",
             "# (1180 rpm, 75 % load), written by calibration/data/make_example_trace.py.",
             "# Crank angle from firing TDC of the measured cylinder; absolute pressure.",
             "crank_angle [deg],pressure [bar]"]
    lines += [f"{a:.0f},{v / 1e5:.3f}" for a, v in zip(deg, p)]
    out.write_text("\n".join(lines) + "\n")
    print(out, f"p_max {p.max() / 1e5:.1f} bar at {deg[np.argmax(p)]:.0f} deg")


if __name__ == "__main__":
    main()
