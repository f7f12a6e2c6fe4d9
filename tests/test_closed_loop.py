"""Sampled closed loop on the nonlinear plant (validation.closed_loop)."""

import numpy as np
import pytest

import plants
from design import build_loop, controller_block, default_spec, tune
from linearize import trim
from plants.errors import SimulationError
from validation.closed_loop import compare_step, simulate_sampled_loop, step_metrics


@pytest.fixture(scope="module")
def fcu_case():
    plant = plants.load("fcu")
    design = tune(build_loop("fcu"), default_spec("fcu"))
    x = design.loop.operating_point["metering_valve_position"]
    op = trim(plant, fix={"metering_valve_position": x}, free=["current"])
    return plant, design, op


@pytest.fixture(scope="module")
def igv_case():
    plant = plants.load("igv")
    design = tune(build_loop("igv"), default_spec("igv"))
    op = trim(plant, fix={"piston_position": 0.5 * plant.params.stroke}, free=["current"])
    return plant, design, op


def test_hold_at_the_operating_point_stays_put(igv_case):
    plant, design, op = igv_case
    block = controller_block(design, include_filter=False)
    ref = op.state("piston_position")
    r = simulate_sampled_loop(plant, block, design.loop, 0.2, ref, x0=op)
    assert np.max(np.abs(r.outputs["piston_position"] - ref)) < 1e-6 * plant.params.stroke
    assert r.time[1] - r.time[0] == pytest.approx(design.loop.ecu.sample_time)


def test_fcu_small_step_matches_the_linear_prediction(fcu_case):
    plant, design, op = fcu_case
    block = controller_block(design, include_filter=False)
    step = 0.02 * op.state("metering_valve_position")
    c = compare_step(plant, op, design, block, step, 0.15)
    assert all(ch.passed for ch in c.checks), [(ch.name, ch.value) for ch in c.checks]
    assert c.nonlinear["rise_time_s"] == pytest.approx(c.linear["rise_time_s"], rel=0.1)


def test_current_is_held_delayed_and_limited(igv_case):
    plant, design, op = igv_case
    block = controller_block(design, include_filter=False)
    target = 0.95 * plant.params.stroke  # a large move saturates the current
    r = simulate_sampled_loop(plant, block, design.loop, 0.3, target, x0=op)
    lo, hi = design.loop.ecu.current_low, design.loop.ecu.current_high
    applied, command = r.outputs["current"], r.outputs["current_command"]
    assert np.all(applied >= lo - 1e-12) and np.all(applied <= hi + 1e-12)
    assert np.min(applied) == pytest.approx(lo) or np.max(applied) == pytest.approx(hi)
    # one-sample computation delay: what is applied at k+1 was commanded at k
    np.testing.assert_allclose(applied[1:-1], command[:-2], rtol=0, atol=1e-15)


def test_step_metrics_of_a_first_order_response():
    t = np.linspace(0, 1, 10001)
    y = 1 - np.exp(-t / 0.1)
    m = step_metrics(t, y, 0.0, 1.0)
    assert m["rise_time_s"] == pytest.approx(0.1 * np.log(9), rel=1e-3)
    assert m["overshoot_pct"] == pytest.approx(0.0, abs=1e-9)
    assert m["settling_time_s"] == pytest.approx(0.1 * np.log(50), rel=2e-2)


def test_bad_duration_is_an_error(igv_case):
    plant, design, op = igv_case
    block = controller_block(design, include_filter=False)
    with pytest.raises(SimulationError, match="under two samples"):
        simulate_sampled_loop(plant, block, design.loop, 1e-4, 0.03, x0=op)
