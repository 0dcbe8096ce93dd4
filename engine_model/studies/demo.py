"""Demonstration of the modelling core: a torsional chain and a gas blow-down.

Both models are built only by connecting library components, flattened into
one DAE each and integrated with IDAS.  The figures a person would check are
written to ``out``: natural frequencies against an independent eigenvalue
solution, energy and mass drift, and plots.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from engine_model.core.component import Model
from engine_model.core.flatten import flatten
from engine_model.core.simulate import simulate
from engine_model.gas.medium import PerfectGas
from engine_model.gas.orifice import Orifice
from engine_model.gas.volume import GasVolume
from engine_model.rotational import Fixed, Inertia, SpringDamper

# A crank-train-like chain: six throws, a flywheel and a brake rotor (kg m^2, N m/rad);
# round numbers of the order of engine-data.md section 6, for demonstration only.
CHAIN_J = [0.35, 0.35, 0.35, 0.35, 0.35, 0.35, 8.1, 5.375]
CHAIN_K = [5e6, 5e6, 5e6, 5e6, 5e6, 5e6, 5e6, 5e5]


def torsional_chain(J=CHAIN_J, k=CHAIN_K, d=0.0, twist=1e-3):
    model = Model("chain")
    prev = model.add(Fixed("support")).flange
    for i, (Ji, ki) in enumerate(zip(J, k)):
        seg = model.add(SpringDamper(f"shaft{i + 1}", ki, d))
        mass = model.add(Inertia(f"mass{i + 1}", Ji, phi0=twist * (i + 1)))
        model.connect(prev, seg.flange_a)
        model.connect(seg.flange_b, mass.flange_a)
        prev = mass.flange_b
    return model


def blowdown(p_high=5e5, p_low=1e5):
    air = PerfectGas()
    model = Model("blowdown")
    high = model.add(GasVolume("high", air, 0.01, n_ports=1, p0=p_high, T0=400.0))
    low = model.add(GasVolume("low", air, 0.02, n_ports=1, p0=p_low, T0=300.0))
    orifice = model.add(Orifice("orifice", air, 1e-4))
    model.connect(high.gas[0], orifice.port_a)
    model.connect(orifice.port_b, low.gas[0])
    return model


def run(out: Path, show=print):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import scipy.linalg as sl

    out.mkdir(parents=True, exist_ok=True)
    summary = {}

    dae = flatten(torsional_chain())
    show(f"torsional chain: {dae}")
    lam = np.linalg.eigvals(dae.linearize())
    f_dae = np.sort(np.abs(lam.imag))[::2] / (2 * np.pi)
    n = len(CHAIN_J)
    K = np.diag(CHAIN_K) + np.diag(CHAIN_K[1:] + [0]) - np.diag(CHAIN_K[1:], 1) - np.diag(
        CHAIN_K[1:], -1)
    f_ref = np.sqrt(sl.eigh(K, np.diag(CHAIN_J), eigvals_only=True)) / (2 * np.pi)
    t = np.linspace(0, 1.0, 2001)
    res = simulate(dae, t, rtol=1e-12, atol=1e-14, outputs=["mass*.w", "shaft*.energy",
                                                             "shaft*.phi_rel"])
    E = sum(0.5 * CHAIN_J[i] * res[f"mass{i + 1}.w"] ** 2 + res[f"shaft{i + 1}.energy"]
            for i in range(n))
    summary["chain"] = {
        "natural_frequencies_Hz": [round(float(f), 6) for f in f_dae],
        "reference_frequencies_Hz": [round(float(f), 6) for f in f_ref],
        "max_relative_frequency_error": float(np.max(np.abs(f_dae - f_ref) / f_ref)),
        "energy_drift_relative": float(np.max(np.abs(E - E[0])) / E[0]),
        "wall_time_s": round(res.wall_time, 3),
    }
    res.to_csv(out / "chain.csv")
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i in range(n):
        ax[0].plot(t, np.degrees(res[f"shaft{i + 1}.phi_rel"]), lw=0.8, label=f"segment {i + 1}")
    ax[0].set_ylabel("twist [deg]")
    ax[0].legend(ncol=4, fontsize=7)
    ax[1].plot(t, (E - E[0]) / E[0])
    ax[1].set_ylabel("relative energy change [-]")
    ax[1].set_xlabel("time [s]")
    fig.suptitle("Free vibration of an 8-mass torsional chain (undamped)")
    fig.tight_layout()
    fig.savefig(out / "chain.png", dpi=120)
    plt.close(fig)

    dae = flatten(blowdown())
    show(f"blow-down: {dae}")
    t = np.linspace(0, 1.0, 501)
    res = simulate(dae, t, rtol=1e-10, atol=1e-12)
    m = res["high.m"] + res["low.m"]
    U = res["high.U"] + res["low.U"]
    summary["blowdown"] = {
        "mass_drift_relative": float(np.max(np.abs(m - m[0])) / m[0]),
        "energy_drift_relative": float(np.max(np.abs(U - U[0])) / U[0]),
        "final_pressure_bar": [round(res.final("high.p") / 1e5, 6),
                               round(res.final("low.p") / 1e5, 6)],
        "wall_time_s": round(res.wall_time, 3),
    }
    res.to_csv(out / "blowdown.csv", ["high.p", "low.p", "high.T", "low.T", "orifice.mdot"])
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax[0].plot(t, res["high.p"] / 1e5, label="high")
    ax[0].plot(t, res["low.p"] / 1e5, label="low")
    ax[0].set_ylabel("pressure [bar]")
    ax[0].legend()
    ax[1].plot(t, res["orifice.mdot"])
    ax[1].set_ylabel("mass flow [kg/s]")
    ax[1].set_xlabel("time [s]")
    fig.suptitle("Blow-down of one tank into another through an orifice")
    fig.tight_layout()
    fig.savefig(out / "blowdown.png", dpi=120)
    plt.close(fig)

    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    show(json.dumps(summary, indent=2))
    return summary
