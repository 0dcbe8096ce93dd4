"""IDAS must survive Jacobian entries whose squares are subnormal (about 1e-154 to 1e-162).

The smooth injection pulse decays like exp(-2 |theta| / w) between injections and is
evaluated in logarithms, so it never rounds to zero: about 230 deg CA away from the
injection it is near 1e-160, and so are its derivatives with respect to the held fuel
command.  CasADi's default IDAS linear solver (sparse Householder QR) turns such a
column into NaN (the reflector's beta overflows), which made the single-cylinder engine
fail in its intake stroke.  The system below has the structure of the failing block
of the engine's Newton matrix (governor s, s_dot; held fuel command; unburnt fuel and
washed-out fuel; the cylinder temperature as algebraic variable), with the same
tiny coupling.
"""
import numpy as np
import pytest

from engine_model.core.component import Component, Model
from engine_model.core.flatten import flatten
from engine_model.core.simulate import IntegrationError, simulate

TAIL = 6.8e-160  # d(unburnt fuel rate)/d(held command) at 487 deg after firing TDC


class _TailBlock(Component):
    def __init__(self, name, tail):
        super().__init__(name)
        self.tail = tail
        for n in ("s", "s_dot", "m_u", "washed", "held"):
            self.state(n, 0.1, "1")
        self.variable("T", "1", "algebraic variable", start=1.0)

    def equations(self, s, eq):
        eq.der(s.s, 10.0 * s.s_dot)
        eq.der(s.s_dot, -252.7 * s.s - 60.3 * s.s_dot)
        eq.der(s.held, -989.6 * s.s - 500.0 * s.held)
        eq.der(s.m_u, self.tail * s.held + 1e-3 * s.T)
        eq.der(s.washed, 0.0208 * s.m_u + 1e-3 * s.T)
        # nonlinear, so that flattening keeps T as an algebraic variable
        eq.residual(581.9 * (1.0 - s.T) - (s.T - 1.0) ** 3, "T")


def _run(tail, **kw):
    model = Model("m")
    model.add(_TailBlock("b", tail))
    dae = flatten(model)
    return simulate(dae, np.linspace(0.0, 0.01, 11), **kw)


def test_default_linear_solver_handles_subnormal_squared_entries():
    res = _run(TAIL)
    for name in ("b.s", "b.held", "b.m_u", "b.washed", "b.T"):
        assert np.all(np.isfinite(res[name])), name
    # the tiny coupling changes nothing visible: same trajectory as without it
    ref = _run(0.0)
    assert np.allclose(res["b.held"], ref["b.held"], rtol=1e-9, atol=1e-12)
    assert np.allclose(res["b.m_u"], ref["b.m_u"], rtol=1e-9, atol=1e-12)


def test_casadi_qr_still_breaks_on_them():
    """Documents why the default is not CasADi's QR (fails if CasADi ever fixes it)."""
    with pytest.raises(IntegrationError):
        _run(TAIL, options={"linear_solver": "qr"})
