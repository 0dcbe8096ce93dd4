"""Bearing-load components, rod models in Eq. 27a, Fig. 6 data.

* energy: with no gas force, no gravity and no friction, a crank carrying
  slider-crank mechanisms (either rod model, through
  ``connecting_rod.slider_crank_torque``, the function the Cylinder uses) keeps
  1/2 (J + sum J_recip(phi)) w^2 constant while w itself fluctuates; a
  mismatched J_recip breaks it (the check can fail);
* the Cylinder with ``connecting_rod="rigid_body"`` puts out that torque and
  J_recip (closed cylinder at constant speed, compared with the rigid-rod
  formulas of Appendix A);
* frame maps of the polar diagrams against the paper's pairings (B1 = -B2,
  B3 = -B4 as vectors);
* Fig. 6 data: the two rods agree in the two-mass equivalence limit, and which
  one has the larger extremes follows the sign of G_rod - m x_rod (L - x_rod).
"""
import math

import numpy as np
import pytest

from engine_model.analysis import bearing_analysis as ba
from engine_model.core.component import Component, Model
from engine_model.core.connectors import Flange, RealOutput
from engine_model.core.flatten import flatten
from engine_model.core.simulate import simulate
from engine_model.crank import bearing_loads as bl
from engine_model.crank import connecting_rod as cr
from engine_model.crank.crank_inertia import CrankInertia

# data sheet, section 2
BORE, R, L = 0.140, 0.090, 0.340
M_PIST, M_ROD, M_ROD_L, X_ROD, G_ROD, M_CRANK = 5.0, 5.0, 1.5, 0.102, 0.09, 6.0
W0 = 1180.0 * 2.0 * math.pi / 60.0


class MechanismOnly(Component):
    """A slider-crank without gas force (p = p_back) and without weight (g = 0)."""

    def __init__(self, name, offset, rod_model, recip_model=None):
        super().__init__(name)
        self.rod_model, self.recip_model = rod_model, recip_model or rod_model
        self.parameter("offset", offset, "rad")
        self.crank = self.port(Flange("crank"))
        self.J_recip = self.port(RealOutput("J_recip", "kg m^2"))

    def equations(self, s, eq):
        phi = s.crank.phi - s.offset

        def parts(model):
            return cr.slider_crank_torque(model, phi, s.crank.w, 1e5, 1e5, BORE, R, L, M_PIST,
                                          M_ROD, M_ROD_L, X_ROD, G_ROD, g=0.0)

        torque, _ = parts(self.rod_model)
        _, J = parts(self.recip_model)
        eq.define(s.crank.tau, -torque.total)
        eq.define(s.J_recip.value, J)


def _energy_run(rod_model, recip_model=None, n_cyl=1, J=0.4, revolutions=3):
    model = Model("m")
    crank = model.add(CrankInertia("crank", J, n_recip=n_cyl, w0=W0))
    for k in range(n_cyl):
        mech = model.add(MechanismOnly(f"mech{k}", bl.firing_offset(k + 1) if n_cyl == 6 else 0.0,
                                       rod_model, recip_model))
        model.connect(crank.flange, mech.crank)
        model.connect(mech.J_recip, crank.recip[k])
    dae = flatten(model)
    t = np.linspace(0.0, revolutions * 2 * math.pi / W0, 600)
    res = simulate(dae, t, outputs=["crank.w", "crank.J_total"], rtol=1e-11, atol=1e-11)
    w, Jt = res["crank.w"], res["crank.J_total"]
    E = 0.5 * Jt * w * w
    return w, E


@pytest.mark.parametrize("rod_model", ["lumped", "rigid_body"])
def test_crank_kinetic_energy_is_conserved_without_gas_and_friction(rod_model):
    w, E = _energy_run(rod_model)
    assert (w.max() - w.min()) / w.mean() > 0.05  # the speed really fluctuates
    assert np.abs(E / E[0] - 1.0).max() < 1e-7


def test_kinetic_energy_check_fails_with_a_mismatched_j_recip():
    """Rigid-rod torque with the lumped G_recip: Eq. 27a no longer exact, energy drifts."""
    _, E = _energy_run("rigid_body", recip_model="lumped")
    assert np.abs(E / E[0] - 1.0).max() > 1e-4


def test_six_rigid_rods_on_one_crank_conserve_energy():
    w, E = _energy_run("rigid_body", n_cyl=6, J=0.5, revolutions=2)
    assert (w.max() - w.min()) / w.mean() > 0.01  # third-order inertia torque of the six
    assert np.abs(E / E[0] - 1.0).max() < 1e-7


def test_rigid_j_recip_equals_lumped_in_the_two_mass_limit():
    G_eq = cr.two_mass_equivalent_inertia(M_ROD, X_ROD, L)
    for phi in np.linspace(0.0, 2 * math.pi, 13):
        _, J_r = cr.slider_crank_torque("rigid_body", phi, W0, 1e5, 1e5, BORE, R, L, M_PIST,
                                        M_ROD, M_ROD_L, X_ROD, G_eq)
        _, J_l = cr.slider_crank_torque("lumped", phi, W0, 1e5, 1e5, BORE, R, L, M_PIST, M_ROD,
                                        M_ROD_L)
        assert J_r == pytest.approx(J_l, rel=1e-10, abs=1e-12)


def test_cylinder_uses_the_rigid_rod():
    """A closed cylinder at constant speed: torque and J_recip are the rigid-rod ones."""
    from engine_model.core.signals import Constant
    from engine_model.cylinder.cylinder import Cylinder
    from engine_model.cylinder.injector import Injector
    from engine_model.gas.medium import DieselGas
    from engine_model.rotational import ConstantSpeed

    # the test bed's closed cylinder (valves=False, adiabatic), with the rigid rod
    model = Model("bed")
    dyno = model.add(ConstantSpeed("dyno", W0, phi0=-math.pi / 2))
    cyl = model.add(Cylinder("cyl", DieselGas(), heat_transfer=False,
                             connecting_rod="rigid_body"))
    inj = model.add(Injector("inj", mass=0.0))
    model.connect(dyno.flange, cyl.crank)
    model.connect(dyno.flange, inj.crank)
    model.connect(inj.fuel, cyl.fuel)
    for jet in (cyl.jet_intake, cyl.jet_exhaust):
        model.connect(model.add(Constant(f"no_{jet.name}", 0.0, "W")).out, jet)
    dae = flatten(model)
    t = np.linspace(0.0, 0.5 * math.pi / W0, 31)
    res = simulate(dae, t, outputs=["cyl.phi", "cyl.p", "cyl.torque", "cyl.J_recip.value"],
                   rtol=1e-8, atol=1e-10)
    p0 = 1.013e5
    for k in range(0, 31, 6):
        phi, p = float(res["cyl.phi"][k]), float(res["cyl.p"][k])
        ref = cr.engine_torque_rigid(phi, W0, 0.0, p, p0, BORE, R, L, M_PIST, M_ROD, X_ROD,
                                     G_ROD, 0.0)
        J = cr.mechanism_inertia_rigid(phi, R, L, M_PIST, M_ROD, X_ROD, G_ROD) - (
            M_ROD - M_ROD_L) * R * R
        assert float(res["cyl.torque"][k]) == pytest.approx(ref.total, rel=1e-9, abs=1e-6)
        assert float(res["cyl.J_recip.value"][k]) == pytest.approx(J, rel=1e-9, abs=1e-12)


# -------------------------------------------------------------- frames ---

@pytest.mark.parametrize("phi", np.linspace(-3.0, 9.0, 11))
def test_frame_maps_pair_the_bearings(phi):
    w, e, F = W0, 120.0, 1.7e5 * math.cos(phi) + 2e4
    loads = bl.bearing_loads(phi, w, e, F, R, L, M_ROD_L, M_ROD - M_ROD_L, M_CRANK)
    b1 = ba.rod_to_engine_frame(loads.big_end.x, loads.big_end.y, phi, R, L)
    b2 = ba.crank_to_engine_frame(loads.crank_pin.x, loads.crank_pin.y, phi)
    b3 = ba.crank_to_engine_frame(loads.journal.x, loads.journal.y, phi)
    assert np.allclose(np.add(b1, b2), 0.0, atol=1e-6)  # pin on rod = -(rod on pin)
    assert np.allclose(np.add(b3, (loads.main.x, loads.main.y)), 0.0, atol=1e-6)
    # round trip through load_in_frame
    bx, by = ba.load_in_frame(loads.journal.x, loads.journal.y, "crank_journal", phi, "engine")
    cx, cy = ba.load_in_frame(bx, by, "main_bearing", phi, "crank")
    assert (float(cx), float(cy)) == pytest.approx((loads.journal.x, loads.journal.y), abs=1e-6)


def test_polar_diagram_draws(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    deg = np.arange(0.0, 720.0)
    ax = ba.plot_polar(np.cos(np.radians(deg)) * 1e4, np.sin(np.radians(deg)) * 2e4,
                       mark_every_deg=30, deg=deg, label="test", title="t")
    ax.figure.savefig(tmp_path / "polar.png")
    assert (tmp_path / "polar.png").stat().st_size > 1000


# ------------------------------------------------------------- Fig. 6 ---

class _Params:
    def __init__(self, **values):
        self.values = {"geometry.crank_radius": R, "geometry.rod_length": L,
                       "masses.piston": M_PIST, "masses.rod": M_ROD,
                       "masses.rod_reciprocating": M_ROD_L,
                       "masses.rod_cg_from_crankpin": X_ROD, "masses.rod_inertia": G_ROD}
        self.values.update(values)

    def value(self, name):
        return self.values[name]


def test_fig6_curves_agree_in_the_two_mass_limit():
    G_eq = cr.two_mass_equivalent_inertia(M_ROD, X_ROD, L)
    d = ba.fig6_inertia_forces(_Params(**{"masses.rod_inertia": G_eq}), 1180.0)
    assert np.abs(d["lumped"]).max() > 5e3
    assert np.allclose(d["rigid"], d["lumped"], atol=1e-6 * np.abs(d["lumped"]).max())
    # the axial inertia forces agree for any G_rod once the rod's rotating part is counted:
    # -(m_l b + m_rod,r r w^2 cos phi) is the rigid rod's -(m_pist b + m_rod a_G)
    d = ba.fig6_inertia_forces(_Params(), 1180.0)
    w = 1180.0 * 2 * math.pi / 60
    extra = -(M_ROD - M_ROD_L) * R * w * w * np.cos(np.radians(d["deg"]))
    assert np.allclose(d["rigid_axial"], d["lumped_axial"] + extra, atol=1e-6)


def test_fig6_lumped_versus_rigid_extremes():
    """Data sheet (G_rod 0.09 < m x (L - x) = 0.121): the rigid rod's extremes are LARGER.

    That is the opposite of the paper's Fig. 6 statement; the paper's ordering needs
    G_rod above the two-mass value, or a lumped split heavier at the piston than the rod's
    c.g. implies (x_rod below about 0.09 m with the 1.5 kg split).  Measured, not tuned.
    """
    d = ba.fig6_inertia_forces(_Params(), 1180.0, n=1441)
    rl, rr = np.abs(d["lumped"]).max(), np.abs(d["rigid"]).max()
    assert 1.02 < rr / rl < 1.04
    for values in ({"masses.rod_inertia": 0.15}, {"masses.rod_cg_from_crankpin": 0.085}):
        d = ba.fig6_inertia_forces(_Params(**values), 1180.0, n=1441)
        assert np.abs(d["rigid"]).max() < np.abs(d["lumped"]).max()
