"""Property-based tests of the hydraulic element library."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from plants.elements import (
    annular_leakage,
    chamber_pressure_rate,
    end_stop_force,
    four_way_land_areas,
    hydraulic_amplifier_flows,
    land_area,
    mass_spring_damper_acceleration,
    nozzle_null_gap,
    orifice_flow,
    smooth_positive,
    transition_pressure,
)

RHO = 870.0
_dp = ca.SX.sym("dp")
_area = ca.SX.sym("a")
_q = orifice_flow(0.65, _area, _dp, RHO, 2000.0)
ORIFICE = ca.Function("q", [_area, _dp], [_q])
ORIFICE_SLOPE = ca.Function("dq", [_area, _dp], [ca.jacobian(_q, _dp)])

pressures = st.floats(min_value=-5e7, max_value=5e7, allow_nan=False)
areas = st.floats(min_value=1e-9, max_value=1e-4)


@given(areas, pressures)
def test_orifice_flow_is_odd_in_pressure_drop(area, dp):
    assert float(ORIFICE(area, dp)) == pytest.approx(-float(ORIFICE(area, -dp)), rel=1e-12,
                                                      abs=1e-300)


@given(areas, pressures, st.floats(min_value=1.0, max_value=1e6))
def test_orifice_flow_is_strictly_increasing(area, dp, step):
    assert float(ORIFICE(area, dp + step)) > float(ORIFICE(area, dp))


@given(areas)
def test_orifice_slope_is_finite_and_continuous_through_zero(area):
    slope0 = float(ORIFICE_SLOPE(area, 0.0))
    assert math.isfinite(slope0) and slope0 > 0
    for eps in (1e-6, -1e-6):
        assert float(ORIFICE_SLOPE(area, eps)) == pytest.approx(slope0, rel=1e-6)


@given(areas, st.floats(min_value=1e6, max_value=5e7))
def test_orifice_is_turbulent_far_from_zero(area, dp):
    turbulent = 0.65 * area * math.sqrt(2 * dp / RHO)
    assert float(ORIFICE(area, dp)) == pytest.approx(turbulent, rel=1e-3)


def test_transition_pressure_of_a_small_orifice_is_a_fraction_of_a_bar():
    dp_cr = transition_pressure(0.65, math.pi / 4 * 0.4e-3**2, RHO, 32e-6, 12.0)
    assert 100.0 < float(dp_cr) < 1e4


contact_x = st.floats(min_value=-0.1, max_value=0.1)
contact_v = st.floats(min_value=-10.0, max_value=10.0)


@given(contact_x, contact_v)
def test_seat_force_is_zero_inside_the_stroke(x, v):
    lower, upper = -0.05, 0.05
    if lower < x < upper:
        for side, lim in (("upper", upper), ("lower", lower)):
            assert float(end_stop_force(x, v, lim, 1e8, 1e4, side)) == 0.0


@given(st.floats(min_value=1e-7, max_value=0.05), contact_v)
def test_seat_force_restores_outside_the_stroke(penetration, v):
    k, c = 1e8, 1e4
    x_up, x_low = 0.05 + penetration, -0.05 - penetration
    upper = float(end_stop_force(x_up, v, 0.05, k, c, "upper"))
    lower = float(end_stop_force(x_low, v, -0.05, k, c, "lower"))
    assert upper < 0.0 or (v < 0 and upper == 0.0)  # pushes back unless leaving fast
    assert lower > 0.0 or (v > 0 and lower == 0.0)
    # at rest, or moving further out, the force pushes back with at least k * penetration
    if v >= 0:
        assert upper <= -k * (x_up - 0.05) * (1 - 1e-12)
    if v <= 0:
        assert lower >= k * (-0.05 - x_low) * (1 - 1e-12)


@given(st.floats(min_value=-1e-3, max_value=1e-3))
def test_four_way_lands_are_symmetric(x):
    pa, at, pb, bt = (float(a) for a in four_way_land_areas(x, 0.01, 0.0, 1e-7))
    mpa, mat, mpb, mbt = (float(a) for a in four_way_land_areas(-x, 0.01, 0.0, 1e-7))
    assert pa == pytest.approx(mpb) and at == pytest.approx(mbt)
    assert pa == pytest.approx(bt) and pb == pytest.approx(at)
    assert mpa == pytest.approx(pb) and mat == pytest.approx(bt)
    assert pa > 0 and pb > 0


@given(st.floats(min_value=-1e-3, max_value=1e-3), st.floats(min_value=-2e-5, max_value=2e-5))
def test_land_area_matches_sharp_edge_away_from_the_edge(x, lap):
    exact = 0.01 * max(x - lap, 0.0)
    assert float(land_area(0.01, x, lap, 1e-7)) == pytest.approx(exact, abs=0.01 * 1e-7)


def test_overlap_shuts_the_land_until_the_lap_is_crossed():
    assert float(land_area(0.01, 5e-6, 1e-5, 1e-8)) < 1e-12
    assert float(land_area(0.01, 2e-5, 1e-5, 1e-8)) == pytest.approx(1e-7, rel=1e-3)


@given(st.floats(min_value=-1.0, max_value=1.0))
def test_smooth_positive_bounds(x):
    eps = 1e-3
    value = float(smooth_positive(x, eps))
    assert value > 0
    assert abs(value - max(x, 0.0)) <= eps / 2 + 1e-15


def test_chamber_pressure_rate_signs():
    assert chamber_pressure_rate(1e9, 1e-6, 1e-6, 0.0) == pytest.approx(1e9)
    assert chamber_pressure_rate(1e9, 1e-6, 0.0, 1e-6) == pytest.approx(-1e9)


def test_annular_leakage_formula():
    q = annular_leakage(6e-3, 3e-6, 1e-3, 0.028, 1e6)
    assert q == pytest.approx(math.pi * 6e-3 * 27e-18 / (12 * 0.028 * 1e-3) * 1e6)


def test_mass_spring_damper_equilibrium():
    # F = F0 + k x at rest
    assert mass_spring_damper_acceleration(2.0, 10.0, 5.0, 0.0, 100.0, 5.0, 0.05) == 0.0


@settings(max_examples=30)
@given(st.floats(min_value=5e5, max_value=5e6))
def test_amplifier_balances_at_the_null_gap_for_any_supply(ps):
    gap = float(nozzle_null_gap(0.4e-3, 1.0e-3, 0.5))
    q_in, q_out = hydraulic_amplifier_flows(ps, 0.5 * ps, 0.0, gap, 0.4e-3, 1.0e-3, 0.65,
                                            RHO, 1.0)
    assert float(q_in) == pytest.approx(float(q_out), rel=2e-3)


def test_elements_accept_symbols_and_floats_alike():
    x = ca.SX.sym("x")
    expr = end_stop_force(x, 0.0, 0.0, 1e6, 0.0, "lower")
    f = ca.Function("f", [x], [expr])
    assert float(f(-1e-3)) == pytest.approx(1e3)
    assert np.isfinite(float(orifice_flow(0.6, 0.0, 0.0, RHO, 1.0)))


def test_end_stop_rejects_unknown_side():
    with pytest.raises(ValueError, match="side"):
        end_stop_force(0.0, 0.0, 0.0, 1.0, 1.0, "middle")
