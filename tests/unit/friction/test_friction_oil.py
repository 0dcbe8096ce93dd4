"""Vogel viscosity, paper Eq. 12 (SAE 30 check values from engine-data.md section 3)."""
import math

import casadi as ca
import pytest

from engine_model.friction import oil


def vogel_celsius_by_hand(theta_c, C=0.0246e-3, t1=1432.3, t2=132.9):
    # Eq. 12 exactly as printed: C exp(Theta1 / (Theta + Theta2)), Theta in degC
    return C * math.exp(t1 / (theta_c + t2))


@pytest.mark.parametrize("theta_c, expected_mPas", [(90.0, 15.2), (60.0, 41.3)])
def test_sae30_check_values(theta_c, expected_mPas):
    mu = oil.vogel_viscosity(theta_c + 273.15)
    assert mu * 1e3 == pytest.approx(expected_mPas, abs=0.05)


@pytest.mark.parametrize("theta_c", [20.0, 60.0, 90.0, 120.0])
def test_kelvin_form_equals_printed_celsius_form(theta_c):
    assert oil.vogel_viscosity(theta_c + 273.15) == pytest.approx(
        vogel_celsius_by_hand(theta_c), rel=1e-13)
    assert oil.vogel_viscosity_celsius(theta_c) == pytest.approx(
        vogel_celsius_by_hand(theta_c), rel=1e-13)


def test_vogel_temperature_is_273_minus_theta2():
    assert oil.vogel_temperature() == pytest.approx(140.25)


def test_symbolic_and_float_agree():
    T = ca.SX.sym("T")
    f = ca.Function("mu", [T], [oil.vogel_viscosity(T), ca.jacobian(oil.vogel_viscosity(T), T)])
    mu, dmu = f(363.15)
    assert float(mu) == pytest.approx(oil.vogel_viscosity(363.15), rel=1e-14)
    assert float(dmu) < 0.0  # thinner when hotter
    assert isinstance(oil.vogel_viscosity(363.15), float)
