"""The "same graph, new numbers" path (plants.model.Plant.with_values) against the rebuild
path (Plant.with_params): the same declarations, operating points, linearizations,
simulations and Monte Carlo metrics, from one shared graph.

The rebuild path is the reference: it is the plant built from scratch by its builder with
the numbers, as every other stage builds it."""

from dataclasses import dataclass

import numpy as np
import pytest

import plants
from linearize import linearize, trim
from plants.errors import ParameterError
from plants.model import ModelBuilder, clip_number
from plants.parameters import ParameterSet, parameter


def _overrides(plant, names, factor=1.03):
    return {n: getattr(plant.params, n) * factor for n in names}


@pytest.mark.parametrize("name, changed", [
    ("igv", ("supply_pressure", "null_current", "stroke", "piston_diameter", "piston_mass",
             "bulk_modulus")),
    ("fcu", ("nominal_current", "nominal_downstream_pressure", "nominal_pump_speed",
             "bulk_modulus")),
])
def test_same_graph_matches_a_rebuilt_plant(name, changed):
    base = plants.load(name)
    ov = _overrides(base, changed)
    rebuilt, same = base.with_params(ov), base.with_values(ov)
    # one graph for every parameter set; the declarations computed from the numbers
    assert same.f_function is base.with_values({}).f_function
    assert same.f_function is not rebuilt.f_function
    for group in ("states", "inputs", "outputs", "domain"):
        assert getattr(same, group) == getattr(rebuilt, group), group
    assert same.held_states == rebuilt.held_states
    # the builder used the numbers: the nominal inputs moved with them
    assert same.nominal_inputs().tolist() != base.nominal_inputs().tolist()
    np.testing.assert_array_equal(same.parameter_vector, rebuilt.parameter_vector)
    np.testing.assert_array_equal(same.nominal_state(), rebuilt.nominal_state())
    op_a, op_b = trim(rebuilt, hold=True), trim(same, hold=True)
    np.testing.assert_allclose(op_b.states, op_a.states, rtol=1e-12, atol=0)
    sa = linearize(rebuilt, op_a)
    sb = linearize(same, op_b)
    for m in ("A", "B", "C", "D"):
        np.testing.assert_allclose(getattr(sb, m), getattr(sa, m), rtol=1e-12, atol=1e-300)


def test_same_graph_simulation_matches_rebuild():
    base = plants.load("igv")
    ov = _overrides(base, ("supply_pressure", "piston_mass", "null_current"), 0.95)
    rebuilt, same = base.with_params(ov), base.with_values(ov)
    t = np.linspace(0.0, 0.02, 21)
    step = {"current": rebuilt.params.null_current * 0.9}
    ra, rb = rebuilt.simulate(t, step), same.simulate(t, step)
    np.testing.assert_allclose(rb.outputs, ra.outputs, rtol=1e-12, atol=1e-15)


def test_same_graph_checks_values_as_the_rebuild_path():
    base = plants.load("igv")
    with pytest.raises(ParameterError, match="piston_mass"):
        base.with_values({"piston_mass": -1.0})
    with pytest.raises(ParameterError, match="piston_mas"):
        base.with_values({"piston_mas": 2.0})


@dataclass(frozen=True, kw_only=True)
class _TankParameters(ParameterSet):
    area: float = parameter("m**2", "cross-section", positive=True, high=10.0)
    drain: float = parameter("m**2/s", "drain coefficient", positive=True, high=10.0)


def _tank(params, branch=False, scale_from_area=False):
    b = ModelBuilder("tank", params)
    level = b.state("level", "m", "level", scale=params.area if scale_from_area else 1.0,
                    nominal=clip_number(params.area / 2, 0.1, 10.0))
    inflow = b.input("inflow", "m**3/s", "inflow", nominal=params.drain * 0.5, scale=1.0,
                     low=0.0, high=10.0 * params.drain)
    if branch and params.area > 1.0:  # a Python branch on a number: cannot be traced
        inflow = 2.0 * inflow
    b.set_rhs("level", (inflow - b.p.drain * level) / b.p.area)
    b.output("level", "m", "level", level)
    return b.build(rebuild=lambda prm: _tank(prm, branch, scale_from_area))


@pytest.mark.parametrize("branch, scale_from_area, traced, shared", [
    (False, False, True, True),
    (False, True, True, False),   # a scale of p: the plants keep their own caches
    (True, False, False, False),  # a branch on a number: the rebuild path
])
def test_tracing_declarations_of_a_small_plant(branch, scale_from_area, traced, shared):
    base = _tank(_TankParameters(area=2.0, drain=0.1), branch, scale_from_area)
    same = base.with_values({"area": 3.0, "drain": 0.2})
    rebuilt = base.with_params({"area": 3.0, "drain": 0.2})
    assert (same._template is not None) == traced
    assert (traced and same._template.shared) == shared
    assert same.states == rebuilt.states and same.inputs == rebuilt.inputs
    assert same.inputs[0].nominal == 0.1 and same.inputs[0].high == 2.0
    assert same.states[0].nominal == 1.5
    np.testing.assert_array_equal(same.nominal_state(), rebuilt.nominal_state())
    np.testing.assert_array_equal(same.rhs([1.0], [0.3]), rebuilt.rhs([1.0], [0.3]))


def test_robust_sample_on_the_same_graph_matches_the_rebuild_path():
    from validation.robust import _evaluator, robust_context

    ctx = robust_context("igv", seed=11)
    ev = _evaluator(ctx)
    values = ev.uncertainty.sample(ctx.seed, 3)
    same = ev.evaluate(values)
    ev.plant.with_values = ev.plant.with_params  # the same plant on the rebuild path
    try:
        rebuilt = ev.evaluate(values)
    finally:
        del ev.plant.with_values
    assert same["checks"] == rebuilt["checks"]
    assert set(same["metrics"]) == set(rebuilt["metrics"])
    assert "nonlinear_overshoot_pct" in same["metrics"]
    for k, v in rebuilt["metrics"].items():
        assert same["metrics"][k] == pytest.approx(v, rel=1e-12, abs=1e-300), k
