"""The plant core: one symbolic source for simulate, nlsys and evaluation."""

import control
import numpy as np
import pytest

import plants
from plants.errors import SignalError, SimulationError


@pytest.fixture(scope="module")
def igv():
    return plants.load("igv")


def test_names_units_and_shapes(igv):
    assert igv.nstates == len(igv.state_names) == 10
    assert igv.input_names == ["current", "supply_pressure", "load_force"]
    assert "piston_position" in igv.output_names and "lvdt_signal" in igv.output_names
    assert igv.signal("supply_pressure").display_unit == "bar"


def test_nominal_state_is_steady_except_the_held_integrator(igv):
    x0 = igv.nominal_state()
    assert x0[igv.state_index("piston_position")] == pytest.approx(0.03)
    xdot = igv.rhs(x0) / igv.state_scales()
    free = [i for i, n in enumerate(igv.state_names) if n != "piston_position"]
    assert np.max(np.abs(xdot[free])) < 1e-9


def test_nlsys_has_the_same_names_and_equations(igv):
    sys = igv.nlsys()
    assert isinstance(sys, control.NonlinearIOSystem)
    assert sys.state_labels == igv.state_names
    assert sys.input_labels == igv.input_names
    assert sys.output_labels == igv.output_names
    x = igv.nominal_state() * 1.01
    u = np.array([0.2, 30e5, 50.0])
    np.testing.assert_allclose(sys.dynamics(0.0, x, u), igv.rhs(x, u), rtol=0, atol=0)
    np.testing.assert_allclose(sys.output(0.0, x, u), igv.output(x, u), rtol=0, atol=0)


def test_simulate_returns_named_time_response(igv):
    t = np.linspace(0, 0.05, 51)
    r = igv.simulate(t, inputs={"current": 0.1})
    assert isinstance(r, control.TimeResponseData)
    assert r.output_labels == igv.output_names and r.state_labels == igv.state_names
    assert r.outputs.shape == (igv.noutputs, 51) and r.states.shape == (igv.nstates, 51)
    k = igv.input_index
    assert np.all(r.inputs[k("current")] == 0.1)
    assert np.all(r.inputs[k("supply_pressure")] == pytest.approx(37e5))  # nominal kept


def test_input_forms_agree(igv):
    t = np.linspace(0, 0.05, 101)
    y = igv.output_index("piston_position")
    const = igv.simulate(t, inputs={"current": 0.2}).outputs[y]
    array = igv.simulate(t, inputs={"current": np.full(t.size, 0.2)}).outputs[y]
    func = igv.simulate(t, inputs={"current": lambda tk: 0.2}).outputs[y]
    np.testing.assert_allclose(array, const, rtol=1e-12)
    np.testing.assert_allclose(func, const, rtol=1e-12)


def test_x0_forms(igv):
    t = np.linspace(0, 0.02, 21)
    by_name = igv.simulate(t, x0={"piston_position": 0.01})
    assert by_name.states[igv.state_index("piston_position"), 0] == pytest.approx(0.01)

    class Op:  # any object with states and inputs arrays acts as an operating point
        states = igv.nominal_state()
        inputs = np.array([0.25, 20e5, 0.0])

    r = igv.simulate(t, x0=Op())
    assert r.inputs[igv.input_index("current"), 0] == 0.25
    assert r.inputs[igv.input_index("supply_pressure"), -1] == 20e5


@pytest.mark.parametrize("kwargs,match", [
    ({"inputs": {"curent": 0.1}}, "no input 'curent'.*did you mean 'current'"),
    ({"inputs": {"current": float("nan")}}, "not finite"),
    ({"inputs": {"current": np.zeros(3)}}, "3 values given for 11"),
    ({"x0": np.zeros(3)}, "3 values, expected 10"),
    ({"x0": {"piston_posn": 0.0}}, "no state 'piston_posn'"),
])
def test_bad_signals_raise_signal_error(igv, kwargs, match):
    with pytest.raises(SignalError, match=match):
        igv.simulate(np.linspace(0, 0.01, 11), **kwargs)


def test_bad_time_grid(igv):
    with pytest.raises(SignalError, match="strictly increasing"):
        igv.simulate([0.0, 0.1, 0.05])


def test_integration_failure_names_time_and_state(igv):
    with pytest.raises(SimulationError, match=r"reached t = .* s with state solenoid_force="):
        igv.simulate(np.linspace(0, 0.1, 3), inputs={"current": 0.0}, max_steps=3)


def test_with_params_rebuilds(igv):
    low = igv.with_params({"supply_pressure": "15 bar"})
    assert low.nominal_inputs()[low.input_index("supply_pressure")] == pytest.approx(15e5)
    assert igv.nominal_inputs()[igv.input_index("supply_pressure")] == pytest.approx(37e5)
