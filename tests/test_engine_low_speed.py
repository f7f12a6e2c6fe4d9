"""The engine at low corrected speed: ganged variable LPC stators, the steady operating
line inside both surge lines, the temperature guard exact in steady state, and a spool
that comes to rest instead of turning backwards (plants/engine/compressor.py,
assembly.py, thermo.py, shaft.py; docs/plants/engine.md, Low-speed matching)."""

import math

import casadi as ca
import numpy as np
import pytest

import plants
from linearize import ground_idle, trim
from plants.engine.compressor import axial_compressor
from plants.engine.shaft import SPOOL_STANDSTILL_SPEED, spool_acceleration
from plants.engine.thermo import AIR, smooth_floor, softplus_floor

DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def engine():
    return plants.load("engine")


def _lpc(p, flow, speed, igv, stagger, stages=5):
    return axial_compressor(
        flow, speed, 99_300.0, 288.15, math.pi / 2 - igv, stages=stages,
        mean_radius=p.lpc_mean_radius, first_area=p.lpc_inlet_area,
        contraction=p.lpc_area_contraction, rotor_inlet_angle=p.lpc_rotor_inlet_angle,
        rotor_outlet_angle=p.lpc_rotor_outlet_angle,
        stator_inlet_angle=p.lpc_stator_inlet_angle,
        stator_outlet_angle=p.lpc_stator_outlet_angle,
        work_done_factor=p.lpc_work_done_factor, stage_efficiency=p.lpc_stage_efficiency,
        friction_group=p.lpc_friction_group, gas=AIR, stator_stagger=stagger)


def test_a_closed_stator_row_unloads_the_next_rotor_only_through_its_swirl(engine):
    """Turning stator row 1 closed by 10 deg adds swirl ahead of rotor 2: rotor 2's
    incidence falls (the velocity triangle ``i = beta_1 - atan(C_x / (U - C_u))``
    with ``C_u = C_x cot(alpha_3 - delta)``), rotor 1 (upstream) is untouched; no stagger
    is the fixed-stator compressor exactly."""
    p = engine.params
    args = (p, 1.6, 0.6 * 2400.0, 35 * DEG)
    fixed = _lpc(*args, ())
    zero = _lpc(*args, (0.0, 0.0))
    turned = _lpc(*args, (10 * DEG, 0.0))
    inc = lambda r: [float(i) for i in r["incidences"]]  # noqa: E731
    assert inc(zero) == inc(fixed)
    assert float(zero["pressure_ratio"]) == float(fixed["pressure_ratio"])
    assert inc(turned)[0] == pytest.approx(inc(fixed)[0], abs=1e-12)
    assert inc(turned)[1] < inc(fixed)[1] - 3 * DEG
    # the rotor-2 incidence the triangle gives, from the stage-2 axial velocity
    st2 = _lpc(*args, (10 * DEG,), stages=1)
    rho2 = float(st2["p_out"]) / (float(AIR.R) * float(st2["T_out"]))
    cx2 = 1.6 / (rho2 * p.lpc_inlet_area * p.lpc_area_contraction)
    u = 0.6 * 2400.0 * p.lpc_mean_radius
    cu2 = cx2 / math.tan(p.lpc_stator_outlet_angle - 10 * DEG)
    expected = p.lpc_rotor_inlet_angle - math.atan2(cx2, u - cu2)
    assert inc(turned)[1] == pytest.approx(expected, abs=1e-9)


def test_the_gang_does_not_move_the_design_point(engine):
    """At the design IGV angle the ganged rows are at their design stagger: the design
    point (the calibration) is that of fixed stators."""
    fixed = engine.with_params(engine.params.replace(lpc_stator1_gang_ratio=0.0,
                                                     lpc_stator2_gang_ratio=0.0))
    x, u = engine.nominal_state(), engine.nominal_inputs()
    np.testing.assert_allclose(engine.output(x, u), fixed.output(x, u), rtol=1e-12,
                               atol=1e-12)


@pytest.fixture(scope="module")
def idle_line(engine):
    """The ISA idle of the transient studies: the ground-idle load at the idle PT speed,
    the vanes where their schedules put them there (IGV 33.7 deg, PTS 18.6 deg)."""
    gi = ground_idle(engine)
    return trim(engine, fix={"pt_speed": float(engine.params.pt_speed_idle),
                             "load_torque": float(gi.input("load_torque")),
                             "igv_angle": 33.7 * DEG, "pts_angle": 18.6 * DEG},
                free=["fuel_flow"], initial=gi)


def test_the_idle_operating_line_is_inside_both_surge_lines(engine, idle_line):
    """Before the ganged stators the LPC sat 1.9 % beyond its stall-incidence surge line at
    idle (the second rotor at 7.8 deg against the 7 deg stall); now both margins are
    positive, the HPC's above the 10 % the acceleration schedule keeps."""
    assert idle_line.output("lpc_surge_margin") > 0.01
    assert idle_line.output("hpc_surge_margin") > 0.11
    fixed = engine.with_params(engine.params.replace(lpc_stator1_gang_ratio=0.0,
                                                     lpc_stator2_gang_ratio=0.0))
    op = trim(fixed, fix={n: float(idle_line.input(n)) for n in ("load_torque",
                                                                 "igv_angle", "pts_angle")}
              | {"pt_speed": float(idle_line.state("pt_speed"))},
              free=["fuel_flow"], initial=idle_line)
    assert op.output("lpc_surge_margin") < idle_line.output("lpc_surge_margin") - 0.02


def test_the_temperature_guard_is_exact_in_the_operating_range():
    """softplus_floor: exact to rounding 40 widths above the floor (smooth_floor, the
    previous guard, is 1e-3 K off at 340 K), and still a floor below it."""
    f = lambda g, v: float(g(ca.DM(v), 100.0, 1.0))  # noqa: E731
    for t in (140.0, 288.15, 340.0, 1500.0):
        assert f(softplus_floor, t) == t
    assert f(smooth_floor, 340.0) - 340.0 == pytest.approx(1.0 / (4 * 240.0), rel=1e-3)
    assert f(softplus_floor, 0.0) == pytest.approx(100.0, abs=1e-12)
    assert f(softplus_floor, 100.0) == pytest.approx(100.0 + math.log(2.0))


def test_the_first_law_closes_at_ground_idle(engine):
    """Fuel heat = shaft power + exhaust enthalpy rise + mechanical and combustion losses,
    to 1e-5 of the fuel heat at ground idle (was -1.9e-5 with the smooth_floor guard)."""
    op = ground_idle(engine)
    heat = op.output("heat_added")
    spent = (op.output("shaft_power") + op.output("exhaust_enthalpy_rise")
             + op.output("mechanical_losses") + op.output("combustion_loss"))
    assert abs(heat - spent) < 1e-5 * heat


def test_a_braking_torque_fades_only_at_standstill():
    """At any running speed the spool equation is ``J dw/dt = G`` exactly; at rest a
    braking torque does not turn it backwards (dw/dt = 0), a driving torque still
    accelerates it, and below zero speed a braking torque pushes it back toward rest."""
    acc = lambda g, w: float(spool_acceleration(0.5, g, 0.0, 0.0, ca.DM(w)))  # noqa: E731
    for w in (50.0, 1178.0, 2356.0):
        assert acc(-20.0, w) == -40.0 and acc(30.0, w) == 60.0
    assert acc(-20.0, 0.0) == pytest.approx(0.0, abs=1e-3)
    assert acc(30.0, 0.0) == pytest.approx(60.0, rel=1e-9)
    assert acc(-20.0, -0.5 * SPOOL_STANDSTILL_SPEED) > 0
