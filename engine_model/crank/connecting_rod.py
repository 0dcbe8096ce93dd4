"""Connecting-rod dynamics: tangential crank-pin force, thrust, engine torque.

Two rod models, as in the paper's "CONNECTING ROD MODEL" section:

(a) lumped two-mass rod (Eq. 5-9, 28): ``m_rod_l`` reciprocates with the
    piston, ``m_rod_r`` rotates with the crank pin, the link between them is
    massless and carries only an axial force;
(b) rigid-body rod (Appendix A, Eq. A4-A7): mass ``m_rod`` at its centre of
    gravity, ``x_rod`` from the crank-pin axis, moment of inertia ``G_rod``
    about the centre of gravity.

Sign conventions (common to both)
---------------------------------
Crank centre at the origin, y along the cylinder axis towards the head, x
across it, chosen so that the crank-pin centre is at (r sin phi, r cos phi) and
the piston pin at (0, r cos phi + L cos beta); e = (-sin beta, cos beta) is the
unit vector from crank pin to piston pin.  (The mirror image, crank turning the
other way, changes no formula.)  Forces along the cylinder axis (gas force,
``F_pist``, ``F1``, ``F``) are positive towards the crank, i.e. in the direction
of positive x(phi) of Eq. 3.  A tangential force ``F_T`` is positive when it
drives the crank in the direction of increasing phi, so that ``F_T r`` is a
driving torque, as Eq. 28 adds it to the gas torque.  ``F_thr`` is the force of
the cylinder wall on the piston along +x (for a positive piston force it has
the sign of sin(beta), the lumped ``F tan(beta)``).

Appendix A: what was verified and what was corrected
----------------------------------------------------
An independent Newton-Euler derivation (piston and rod as planar bodies, see
``tests/unit/crank/test_connecting_rod.py``, which also checks the result against
the Lagrangian  tau_in = -(J eps + 1/2 dJ/dphi omega^2)  of the mechanism)
gives, with the paper's quantities

    F_pist = -m_pist b                   (along the axis, towards the crank)
    F1     = -m_rod b                    (same direction, at the rod's c.g.)
    F2     = m_rod (L - x_rod) eps_rod
    F_rod  = m_rod (L - x_rod) omega_rod^2
    n = -e (along the rod, piston pin -> crank pin),  t = (cos beta, sin beta)
    F4, F3 = n and t components of the crank pin's force on the rod,

the three balances (d'Alembert, moments about the crank-pin axis)

    A4  F4 + F_pist cos(beta) + F_thr sin(beta) = -F_rod - F1 cos(beta)
    A5  F3 - F_pist sin(beta) + F_thr cos(beta) =  F2 + F1 sin(beta)
    A6  -F_thr L cos(beta) + F_pist r sin(phi)  =  G_rod eps_rod
                                                   - F1 x_rod sin(beta) - F2 x_rod

Corrections to the print:

1. A4: the paper prints ``+F_rod`` on the right.  The centripetal acceleration
   of the c.g. relative to the piston pin points from the c.g. *towards* the
   piston pin, so its inertia force points along n, on the same side as the
   n-components of F_pist and F1; with A5 and A6 fixing the directions of
   F_pist, F1 and F_thr, the only consistent sign is ``-F_rod``.  The printed
   sign changes F4 by 2 F_rod and breaks both the Lagrangian check and the
   two-mass equivalence limit (tests demonstrate this with
   ``a4_as_printed=True``).
2. A7: A4-A6 balance the forces *on the rod*, so F3 and F4 are the crank pin's
   force on the rod and ``F3 cos(phi+beta) + F4 sin(phi+beta)`` as printed is the
   tangential component of that force, positive against the rotation.  The
   crank receives the reaction, so the driving tangential force used in Eq. 28
   is ``F_T = -(F3 cos(phi+beta) + F4 sin(phi+beta))``.  (With a massless rod the
   printed A7 would give ``-F_pist dx/dphi / r``, opposite in sign to the gas
   term of Eq. 28 for the same axial force.)
3. Naming: the text says F3 lies along n and F4 along t "respectively", but A4,
   A5 and A7 use F4 along the rod and F3 across it; the equations are followed.

A5 and A6 are correct as printed.  The system is lower-triangular once
ordered A6, A5, A4, so it is solved in closed form (no matrix inverse): that
keeps the expressions short for CasADi and valid for SX and MX alike.

Gas force and gravity enter the same balances as extra axial forces: the gas
force adds to F_pist, and weight (cylinder vertical, head up) adds m g to F_pist
and F1.  Everything is linear in them, so ``F_T`` splits exactly into gas,
inertia and gravity parts.
"""
from __future__ import annotations

from typing import NamedTuple

import casadi as ca

from engine_model.crank import kinematics as kin

G_STANDARD = 9.80665  # m/s^2


# ---------------------------------------------------------------- masses ---

def lumped_rod_split(m_rod, x_rod, L_rod):
    """Statically equivalent two-mass split of a rod: (m_rod_l, m_rod_r).

    m_rod_l x (L - x_rod) = m_rod_r x x_rod keeps the centre of gravity:
    m_rod_l = m_rod x_rod / L (at the piston pin), m_rod_r = m_rod (L - x_rod) / L.
    """
    return m_rod * x_rod / L_rod, m_rod * (L_rod - x_rod) / L_rod


def two_mass_equivalent_inertia(m_rod, x_rod, L_rod):
    """G_rod for which the two-mass rod is dynamically equivalent: m x_rod (L - x_rod)."""
    return m_rod * x_rod * (L_rod - x_rod)


def reciprocating_mass(m_pist, m_rod_l):
    """m_l = m_pist + m_rod_l (paper, below Eq. 28 and Eq. 10b)."""
    return m_pist + m_rod_l


def rotating_mass(m_crank, m_rod_r):
    """m_r = m_crank + m_rod_r (paper, below Eq. 28)."""
    return m_crank + m_rod_r


# ---------------------------------------------------------- axial forces ---

def gas_force(p_cyl, p_back, bore):
    """F_g = (p - p_back) A_pist (paper, below Eq. 10b, with p_back = p_atm).

    ``p_back`` is the pressure under the piston (crankcase, about p_atm).  Eq. 28
    prints p_g alone; pass p_back = 0 to reproduce it literally.
    """
    return (p_cyl - p_back) * kin.piston_area(bore)


def reciprocating_inertia_force(phi, omega, eps, r, L_rod, m_l):
    """F_I = -m_l b (paper, below Eq. 10b)."""
    return -m_l * kin.piston_acceleration(phi, omega, eps, r, L_rod)


def piston_force(phi, omega, eps, F_g, r, L_rod, m_l, g=0.0):
    """F(phi) = F_g + F_I (+ m_l g if weight is included), towards the crank."""
    return F_g - m_l * (kin.piston_acceleration(phi, omega, eps, r, L_rod) - g)


# ------------------------------------------------------------ lumped rod ---

def tangential_force_lumped(phi, omega, eps, F_g, r, L_rod, m_l, g=0.0):
    """Crank-pin tangential force of the lumped rod, gas + inertia (+ weight).

    F_T = F sin(phi + beta) / cos(beta) (the tangential projection of the rod
    force F / cos(beta), cf. B_2x of Eq. 7), which equals F (dx/dphi) / r = F
    u_pist / (r omega), the form of Eq. 28.  The rotating mass m_r gives no
    tangential force here: its inertia belongs to the constant part of G in
    Eq. 27a, and its weight to the m_r g sin(phi) term of Eq. 28 (``g`` here
    adds the weight of the reciprocating mass m_l only).
    """
    return piston_force(phi, omega, eps, F_g, r, L_rod, m_l, g) * kin.dx_dphi(phi, r, L_rod) / r


def inertia_tangential_force_lumped(phi, omega, eps, r, L_rod, m_l):
    """F_Tin of the lumped rod: -m_l b (dx/dphi) / r (Eq. 28, inertia part)."""
    return tangential_force_lumped(phi, omega, eps, 0.0, r, L_rod, m_l)


def thrust_force_lumped(phi, omega, eps, F_g, r, L_rod, m_l, g=0.0):
    """F_thr = F tan(beta) (paper, below Eq. 10b)."""
    lam = kin.rod_ratio(r, L_rod)
    s = lam * ca.sin(phi)  # sin(beta)
    return piston_force(phi, omega, eps, F_g, r, L_rod, m_l, g) * s / ca.sqrt(1.0 - s * s)


# ------------------------------------------------------------- rigid rod ---

class RigidRodTerms(NamedTuple):
    """The known terms of A4-A6 (N, N m)."""

    F_pist: object
    F1: object
    F2: object
    F_rod: object
    tau_rod: object  # G_rod eps_rod


class RigidRodForces(NamedTuple):
    """Solution of A4-A6 and the tangential force on the crank (N)."""

    F_thr: object  # wall on piston, along +x
    F3: object  # crank pin on rod, across the rod (t)
    F4: object  # crank pin on rod, along the rod (n)
    F_T: object  # on the crank pin, driving (corrected A7)


def rigid_rod_terms(phi, omega, eps, F_g, r, L_rod, m_pist, m_rod, x_rod, G_rod, g=0.0):
    """Known terms of A4-A6; F_g and weight m g are added to F_pist and F1."""
    b = kin.piston_acceleration(phi, omega, eps, r, L_rod)
    w = kin.rod_angular_velocity(phi, omega, r, L_rod)
    a = kin.rod_angular_acceleration(phi, omega, eps, r, L_rod)
    lever = L_rod - x_rod  # c.g. to piston pin
    return RigidRodTerms(
        F_pist=F_g - m_pist * (b - g),
        F1=-m_rod * (b - g),
        F2=m_rod * lever * a,
        F_rod=m_rod * lever * w * w,
        tau_rod=G_rod * a,
    )


def solve_rigid_rod(phi, terms, r, L_rod, x_rod, a4_as_printed=False):
    """Closed-form solution of A4-A6 (corrected A4) and F_T by corrected A7.

    ``a4_as_printed=True`` uses the paper's ``+F_rod`` in A4 and exists only so
    tests can show that the printed sign fails the independent checks.
    """
    lam = kin.rod_ratio(r, L_rod)
    sb = lam * ca.sin(phi)  # sin(beta)
    cb = ca.sqrt(1.0 - sb * sb)  # cos(beta)
    Fp, F1, F2, Frod, tau = terms
    # A6: the only equation without F3, F4 (moments about the crank-pin axis)
    F_thr = (Fp * r * ca.sin(phi) + F1 * x_rod * sb + F2 * x_rod - tau) / (L_rod * cb)
    # A5
    F3 = F2 + F1 * sb + Fp * sb - F_thr * cb
    # A4 (corrected: -F_rod)
    F_rod_rhs = Frod if a4_as_printed else -Frod
    F4 = F_rod_rhs - F1 * cb - Fp * cb - F_thr * sb
    # A7, reversed: the crank receives the reaction of the force on the rod
    cpb = ca.cos(phi) * cb - ca.sin(phi) * sb  # cos(phi + beta)
    spb = ca.sin(phi) * cb + ca.cos(phi) * sb  # sin(phi + beta)
    F_T = -(F3 * cpb + F4 * spb)
    return RigidRodForces(F_thr=F_thr, F3=F3, F4=F4, F_T=F_T)


def rigid_rod_forces(phi, omega, eps, F_g, r, L_rod, m_pist, m_rod, x_rod, G_rod, g=0.0,
                     a4_as_printed=False):
    """F_thr, F3, F4 and F_T (gas + inertia + optional weight) of the rigid rod, App. A."""
    terms = rigid_rod_terms(phi, omega, eps, F_g, r, L_rod, m_pist, m_rod, x_rod, G_rod, g)
    return solve_rigid_rod(phi, terms, r, L_rod, x_rod, a4_as_printed)


def tangential_force_rigid(phi, omega, eps, F_g, r, L_rod, m_pist, m_rod, x_rod, G_rod, g=0.0):
    """Crank-pin tangential force F_T of the rigid rod (gas + inertia + optional weight)."""
    return rigid_rod_forces(phi, omega, eps, F_g, r, L_rod, m_pist, m_rod, x_rod, G_rod, g).F_T


def inertia_tangential_force_rigid(phi, omega, eps, r, L_rod, m_pist, m_rod, x_rod, G_rod):
    """F_Tin of App. A (piston + whole rod), as used in Eq. 28.

    It contains the whole rod, including the part a lumped model would call
    rotating; at eps != 0 that part contributes -m_rod_r r eps, which a lumped
    model books in the constant G of Eq. 27a instead.
    """
    return tangential_force_rigid(phi, omega, eps, 0.0, r, L_rod, m_pist, m_rod, x_rod, G_rod)


def thrust_force_rigid(phi, omega, eps, F_g, r, L_rod, m_pist, m_rod, x_rod, G_rod, g=0.0):
    """Thrust F_thr of the rigid rod (gas + inertia + optional weight), from A6."""
    return rigid_rod_forces(phi, omega, eps, F_g, r, L_rod, m_pist, m_rod, x_rod, G_rod, g).F_thr


def mechanism_inertia_rigid(phi, r, L_rod, m_pist, m_rod, x_rod, G_rod):
    """Reduced inertia J(phi) of piston + rigid rod: kinetic energy = 1/2 J omega^2.

    J = m_pist x'^2 + m_rod (xG'^2 + yG'^2) + G_rod beta'^2 (' = d/dphi), the
    rigid-rod counterpart of G_recip in Eq. 27a; then the inertia torque is
    -(J eps + 1/2 dJ/dphi omega^2).  The crank's own inertia is not included.
    """
    k = x_rod / L_rod
    xp = kin.dx_dphi(phi, r, L_rod)
    # c.g. = (r sin phi (1 - k), r cos phi + x_rod cos beta); derivatives use
    # x_rod sin(beta) beta' = k (x' - r sin phi)
    xg = r * ca.cos(phi) * (1.0 - k)
    yg = -(1.0 - k) * r * ca.sin(phi) - k * xp
    bp = kin.dbeta_dphi(phi, r, L_rod)
    return m_pist * xp * xp + m_rod * (xg * xg + yg * yg) + G_rod * bp * bp


def dmechanism_inertia_rigid_dphi(phi, r, L_rod, m_pist, m_rod, x_rod, G_rod):
    """dJ/dphi of :func:`mechanism_inertia_rigid`."""
    k = x_rod / L_rod
    xp = kin.dx_dphi(phi, r, L_rod)
    xpp = kin.d2x_dphi2(phi, r, L_rod)
    xg = r * ca.cos(phi) * (1.0 - k)
    xgp = -r * ca.sin(phi) * (1.0 - k)
    yg = -(1.0 - k) * r * ca.sin(phi) - k * xp
    ygp = -(1.0 - k) * r * ca.cos(phi) - k * xpp
    bp = kin.dbeta_dphi(phi, r, L_rod)
    bpp = kin.d2beta_dphi2(phi, r, L_rod)
    return 2.0 * (m_pist * xp * xpp + m_rod * (xg * xgp + yg * ygp) + G_rod * bp * bpp)


# ------------------------------------------------------- torque (Eq. 28) ---

class TorqueParts(NamedTuple):
    """One cylinder's indicated torque of Eq. 28 and its parts (N m)."""

    gas: object
    inertia: object
    gravity: object
    total: object


def engine_torque_lumped(phi, omega, eps, p_cyl, p_back, bore, r, L_rod, m_l, m_r,
                         g=G_STANDARD):
    """Eq. 28 with the lumped rod: T_g + T_in + T_gr for one cylinder.

    T_g = (p - p_back) A_pist u/(r omega) r, T_in = F_Tin r = -m_l b dx/dphi,
    T_gr = (m_l g u/(r omega) + m_r g sin phi) r (vertical cylinder above the
    crank).  Note that T_in = -(G_recip eps + 1/2 dG_recip/dphi omega^2): if the
    caller's G in Eq. 27a already contains G_recip(phi), the inertia part must
    not be added again.
    """
    xp = kin.dx_dphi(phi, r, L_rod)
    T_g = gas_force(p_cyl, p_back, bore) * xp
    T_in = inertia_tangential_force_lumped(phi, omega, eps, r, L_rod, m_l) * r
    T_gr = m_l * g * xp + m_r * g * r * ca.sin(phi)
    return TorqueParts(gas=T_g, inertia=T_in, gravity=T_gr, total=T_g + T_in + T_gr)


def engine_torque_rigid(phi, omega, eps, p_cyl, p_back, bore, r, L_rod, m_pist, m_rod, x_rod,
                        G_rod, m_crank, g=G_STANDARD):
    """Eq. 28 with the rigid rod (F_Tin from App. A): T_g + T_in + T_gr.

    The gas part is the same as for the lumped rod (gas acts on the massless
    kinematics).  The gravity part comes from the same balances with the
    weights as axial forces, plus m_crank g r sin phi for the crank's
    unbalanced mass; it equals -dV/dphi of the potential energy.
    """
    T_g = gas_force(p_cyl, p_back, bore) * kin.dx_dphi(phi, r, L_rod)
    T_in = inertia_tangential_force_rigid(phi, omega, eps, r, L_rod, m_pist, m_rod, x_rod,
                                          G_rod) * r
    weight = RigidRodTerms(F_pist=m_pist * g, F1=m_rod * g, F2=0.0, F_rod=0.0, tau_rod=0.0)
    T_gr = solve_rigid_rod(phi, weight, r, L_rod, x_rod).F_T * r + m_crank * g * r * ca.sin(phi)
    return TorqueParts(gas=T_g, inertia=T_in, gravity=T_gr, total=T_g + T_in + T_gr)


# ------------------------------------- the cylinder's share of Eq. 27a/28 ---

#: rod models a cylinder can use (models.connecting_rod of a scenario)
ROD_MODELS = ("lumped", "rigid_body")


def slider_crank_torque(rod_model, phi, omega, p_cyl, p_back, bore, r, L_rod, m_pist, m_rod,
                        m_rod_l, x_rod=None, G_rod=None, g=G_STANDARD):
    """One cylinder's Eq. 28 torque at zero crank acceleration and its J_recip for Eq. 27a.

    The crank carries the constant inertia G (rotating parts, including the
    lumped rod's rotating mass m_rod_r = m_rod - m_rod_l at the pin) and adds
    each cylinder's position-dependent J_recip(phi); the cylinder's torque is
    Eq. 28 at eps = 0, whose inertia part is -1/2 dJ_recip/dphi omega^2.  With
    (G + sum J_recip) eps = sum torque + ..., that is Eq. 27a exactly, for:

    * ``"lumped"``: J_recip = m_l (dx/dphi)^2 (G_recip of Eq. 27a), torque of
      Eq. 28 with F_Tin = -m_l b (dx/dphi)/r;
    * ``"rigid_body"``: F_Tin from Appendix A (corrected A4, A7) and
      J_recip = J_rigid(phi) - m_rod_r r^2, J_rigid the reduced inertia of
      piston + rigid rod (:func:`mechanism_inertia_rigid`).  The constant
      m_rod_r r^2 is subtracted because the crank's G already books it (as for
      the lumped rod), so that both rod models see the same G and in the
      two-mass equivalence limit G_rod = m_rod x_rod (L - x_rod) give the same
      J_recip.  J_recip may then dip slightly below zero near TDC/BDC; only the
      sum G + sum J_recip is an inertia, and it stays positive.

    Gravity: weight of the reciprocating parts and of the rod (cylinder
    vertical above the crank); the crank's unbalanced mass is left out in both
    models (it is counterweighted; data sheet: "bearing loads only").
    Returns (TorqueParts, J_recip).
    """
    m_rod_r = m_rod - m_rod_l
    if rod_model == "lumped":
        m_l = reciprocating_mass(m_pist, m_rod_l)
        parts = engine_torque_lumped(phi, omega, 0.0, p_cyl, p_back, bore, r, L_rod, m_l,
                                     m_rod_r, g)
        return parts, kin.reciprocating_inertia(phi, m_l, r, L_rod)
    if rod_model == "rigid_body":
        parts = engine_torque_rigid(phi, omega, 0.0, p_cyl, p_back, bore, r, L_rod, m_pist,
                                    m_rod, x_rod, G_rod, 0.0, g)
        J = mechanism_inertia_rigid(phi, r, L_rod, m_pist, m_rod, x_rod, G_rod)
        return parts, J - m_rod_r * r * r
    raise ValueError(f"rod_model must be one of {ROD_MODELS}, got {rod_model!r}")


def inertia_force_comparison(phi, omega, eps, r, L_rod, m_pist, m_rod, m_rod_l, x_rod, G_rod):
    """The inertia forces the paper's Fig. 6 compares, for both rod models (N).

    Returns a dict of arrays/expressions:

    * ``lumped``: F_Tin = -m_l b (dx/dphi) / r (Eq. 28 with the lumped rod);
    * ``rigid``: F_Tin of Appendix A (corrected A4 and A7), piston + whole rod;
    * ``rigid_printed_a4``: the same with the paper's printed +F_rod in A4 (to
      see whether the paper's Fig. 6 ordering could come from the print);
    * ``rigid_reciprocating``: the rigid F_Tin minus the tangential inertia of
      the rod's rotating part, -m_rod_r r eps (which the lumped model books in
      the constant G); equal to ``rigid`` at eps = 0;
    * ``lumped_axial`` / ``rigid_axial``: the inertia force along the cylinder
      axis, -m_l b for the lumped rod and -(m_pist b + m_rod a_G,y) for the
      rigid rod (a_G,y the axial acceleration of its centre of gravity), the
      other quantity a plot called "inertia force" could show.
    """
    m_l = reciprocating_mass(m_pist, m_rod_l)
    m_rod_r = m_rod - m_rod_l
    lump = inertia_tangential_force_lumped(phi, omega, eps, r, L_rod, m_l)
    rig = inertia_tangential_force_rigid(phi, omega, eps, r, L_rod, m_pist, m_rod, x_rod, G_rod)
    terms = rigid_rod_terms(phi, omega, eps, 0.0, r, L_rod, m_pist, m_rod, x_rod, G_rod)
    printed = solve_rigid_rod(phi, terms, r, L_rod, x_rod, a4_as_printed=True).F_T
    b = kin.piston_acceleration(phi, omega, eps, r, L_rod)
    # c.g. height r cos(phi) + x_rod cos(beta) measured towards the head = (1 - k) r cos phi
    # + k (piston pin height), k = x_rod / L: its acceleration towards the crank is
    # (1 - k) r (omega^2 cos phi + eps sin phi) + k b
    k = x_rod / L_rod
    a_g = (1.0 - k) * r * (omega * omega * ca.cos(phi) + eps * ca.sin(phi)) + k * b
    return {"lumped": lump, "rigid": rig, "rigid_printed_a4": printed,
            "rigid_reciprocating": rig + m_rod_r * r * eps,
            "lumped_axial": -m_l * b, "rigid_axial": -(m_pist * b + m_rod * a_g)}
