"""The FCU's own hydraulic elements: pump (eq 38), relief valve, conical poppet (eqs
52-53) and the contoured metering area (eq 59)."""

import math

import casadi as ca
import pytest
from hypothesis import given
from hypothesis import strategies as st

from plants.elements import (
    conical_poppet_area,
    contoured_metering_area,
    fixed_displacement_pump_flow,
    relief_valve_area,
)

R, A2, B1, XMAX, EPS = 2.484e-3, 2.9, 0.39, 1.0e-3, 2e-7


def metering(x, minimum=0.0):
    return float(contoured_metering_area(x, R, A2, B1, XMAX, EPS, minimum))


def sharp_metering(x):
    """Eq 59 with the clamp taken literally (mm in, m^2 out)."""
    xi = min(max(x, 0.0), XMAX)
    r_mm = R * 1e3 - (0.0029 * (xi * 1e3) ** 2 + 0.39 * xi * 1e3)
    return math.pi * ((R * 1e3) ** 2 - r_mm**2) * 1e-6


@given(st.floats(0.02e-3, 0.98e-3))
def test_metering_area_is_eq59_read_in_millimetres(x):
    assert metering(x) == pytest.approx(sharp_metering(x), rel=1e-3)


def test_metering_area_limits():
    full = sharp_metering(XMAX)
    assert metering(-1e-4) < 1e-3 * full           # seated: closed but for the smoothing
    assert metering(5e-3) == pytest.approx(full, rel=1e-6)  # past the contour: constant
    assert metering(-1e-4, minimum=1e-7) == pytest.approx(1e-7, rel=1e-2)


@given(st.floats(-0.2e-3, 1.2e-3), st.floats(1e-7, 1e-4))
def test_metering_area_never_decreases_with_stroke(x, dx):
    assert metering(x + dx) >= metering(x) - 1e-18


def test_pump_flow_is_displacement_times_revolutions_less_slip():
    q = fixed_displacement_pump_flow(5e-6, 2 * math.pi * 75.0, 3e-12, 30e5)
    assert float(q) == pytest.approx(5e-6 * 75.0 - 3e-12 * 30e5)


@given(st.floats(0.0, 1000.0), st.floats(0.0, 100e5))
def test_pump_flow_falls_with_pressure_and_grows_with_speed(speed, dp):
    q = float(fixed_displacement_pump_flow(5e-6, speed, 3e-12, dp))
    assert q <= 5e-6 * speed / (2 * math.pi) + 1e-18
    assert float(fixed_displacement_pump_flow(5e-6, speed + 1.0, 3e-12, dp)) > q


def test_relief_area_closed_below_cracking_and_proportional_above():
    grad, crack, smooth = 4.2e-12, 60e5, 0.2e5
    assert float(relief_valve_area(40e5, crack, grad, smooth)) < 1e-4 * grad * 10e5
    assert float(relief_valve_area(70e5, crack, grad, smooth)) == pytest.approx(
        grad * 10e5, rel=1e-4)


@given(st.floats(1e-6, 1e-3), st.floats(math.radians(10), math.radians(80)))
def test_poppet_area_is_the_frustum_between_the_seat_edges(x, theta):
    d = 8e-3
    h = x * math.sin(theta)
    inner = d - 2 * x * math.sin(theta) * math.cos(theta)    # eq 52: d_pp
    expected = math.pi * h * (d + inner) / 2
    assert float(conical_poppet_area(x, d, theta, 1e-9)) == pytest.approx(
        expected, rel=1e-4, abs=1e-14)


def test_seated_poppet_keeps_only_the_smoothing_leak():
    area = float(conical_poppet_area(-1e-4, 8e-3, math.radians(45), 2e-7))
    # a lift of smoothing / 2 = 0.1 um on the 8 mm seat
    assert 0.0 < area < 1.01 * math.pi * 8e-3 * 1e-7 * math.sin(math.radians(45))


def test_new_elements_accept_symbols():
    x = ca.SX.sym("x")
    for expr in (contoured_metering_area(x, R, A2, B1, XMAX, EPS),
                 conical_poppet_area(x, 8e-3, 0.7, EPS),
                 relief_valve_area(x, 60e5, 4e-12, 2e4),
                 fixed_displacement_pump_flow(5e-6, x, 3e-12, 30e5)):
        grad = ca.Function("g", [x], [ca.jacobian(expr, x)])
        assert math.isfinite(float(grad(1e-4)))
