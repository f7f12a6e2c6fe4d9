"""The fast simulate path (issue 16): the CVODES Jacobian in the states only, outputs
evaluated when read, the domain of a dense grid checked coarse-then-dense. Each compared
against the plain way of computing the same thing (never against wall time)."""

import pickle

import casadi as ca
import numpy as np
import pytest

import plants
from plants import simulation
from plants.compiled import compiled_with_jacobian, compiler_available
from plants.errors import SimulationError
from plants.model import ModelBuilder


@pytest.fixture(scope="module")
def fcu():
    return plants.load("fcu")


def _tank(output_bound=None, state_bound=None, head=None):
    """level' = -level from 1 m: level = exp(-t) crosses 0.5 m at ln 2 s."""
    b = ModelBuilder("tank", plants.load("fcu").params)
    b.input("inflow", "m**3/s", "inflow", nominal=0.0, scale=1.0)
    level = b.state("level", "m", "level", scale=1.0, nominal=1.0)
    b.set_rhs("level", -level)
    b.output("head", "m", "head", level if head is None else head(level))
    if output_bound is not None:
        b.domain("head", low=output_bound, reason="test bound on an output")
    if state_bound is not None:
        b.domain("level", low=state_bound, reason="test bound on a state")
    return b.build()


@pytest.mark.skipif(not compiler_available(), reason="no C compiler")
def test_state_only_jacobian_equals_the_graphs(tmp_path, monkeypatch):
    monkeypatch.setenv("TURBOCTL_CACHE", str(tmp_path))
    z, u, p = ca.SX.sym("z", 3), ca.SX.sym("u"), ca.SX.sym("p", 2)
    ode = ca.vertcat(-p[0] * z[0] + u, z[0] * z[1] - p[1] * z[2], ca.sin(z[2]) * u)
    fun = ca.Function("speed_rhs", [z, u, p], [ode], ["z", "u", "p"], ["dz"])
    fast = compiled_with_jacobian(fun, only_input=0)
    assert fast is not fun
    jac = fast.jacobian()
    args = ([1.0, 2.0, 3.0], 0.7, [2.0, 3.0])
    exact = ca.Function("j", [z, u, p], [ca.jacobian(ode, z)])(*args)
    assert np.allclose(np.array(jac(*args, 0)[0]), np.array(exact), rtol=1e-14, atol=0)
    # the other inputs are declared not differentiable: structurally zero blocks
    assert jac.sparsity_out(1).nnz() == 0 and jac.sparsity_out(2).nnz() == 0
    assert np.allclose(np.array(fast(*args)), np.array(fun(*args)), rtol=1e-15)


def test_outputs_are_evaluated_when_read_and_equal_the_output_map(fcu):
    t = np.linspace(0.0, 0.01, 41)
    r = fcu.simulate(t, inputs={"current": 0.3})
    assert r._pending is not None  # nothing evaluated yet
    expected = simulation.outputs_at(fcu, r.states, r.inputs)
    assert np.array_equal(r.outputs, expected) and r._pending is None
    again = pickle.loads(pickle.dumps(r))  # by value
    assert np.array_equal(again.outputs, expected) and again._pending is None


def test_a_non_finite_output_is_an_error_when_read():
    tank = _tank(head=lambda level: ca.sqrt(level - 0.5))  # NaN after ln 2 s
    r = tank.simulate(np.linspace(0.0, 1.0, 11), x0=[1.0])
    with pytest.raises(SimulationError, match="'head' is not finite at t = 0.7 s"):
        r.outputs  # noqa: B018


@pytest.mark.parametrize("bounds", [{"output_bound": 0.5}, {"state_bound": 0.5}])
def test_coarse_then_dense_domain_check_finds_the_crossing_of_the_dense_one(
        monkeypatch, bounds):
    tank = _tank(**bounds)
    t = np.linspace(0.0, 2.0, 20001)  # checked coarse first, 40 samples apart
    with pytest.raises(SimulationError) as coarse:
        tank.simulate(t, x0=[1.0])
    monkeypatch.setattr(simulation, "DOMAIN_COARSE_CHECKS", 10**9)  # every sample
    with pytest.raises(SimulationError) as dense:
        tank.simulate(t, x0=[1.0])
    assert coarse.value.time == dense.value.time
    assert coarse.value.signal == dense.value.signal
    assert abs(coarse.value.time - np.log(2.0)) < 1e-5
