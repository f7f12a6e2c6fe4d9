"""The compiled fast path of plant.simulate and the sampled loop (plants.simulation,
plants.compiled): same numbers as the interpreted graph, a fallback without a C
compiler, the disk cache, numpy evaluation through FunctionBuffer."""

import casadi as ca
import numpy as np
import pytest

import plants
from plants import compiled as compiled_module
from plants import simulation
from plants.compiled import compiled_graph, compiler_available, evaluate

needs_compiler = pytest.mark.skipif(not compiler_available(),
                                    reason="no C compiler: the interpreted path only")


def _fcu_step(plant):
    t = np.linspace(0.0, 0.02, 201)
    # tight tolerances: at the default rtol 1e-6 the two paths' different rounding moves
    # CVODES' step choices across the current step enough to differ by 3e-4 of the
    # solenoid core velocity's range; at 1e-9 they agree to 2e-8
    return plant.simulate(t, inputs={"current": np.where(t < 0.005, 0.3, 0.5)},
                          rtol=1e-9, atol=1e-11)


@needs_compiler
def test_compiled_simulation_equals_the_interpreted_one(monkeypatch):
    fast_plant = plants.load("fcu")
    fast = _fcu_step(fast_plant)
    assert simulation._fast(fast_plant) is not None  # the compiled path did run
    monkeypatch.setenv("TURBOCTL_COMPILE", "0")
    slow_plant = plants.load("fcu")
    slow = _fcu_step(slow_plant)
    assert simulation._fast(slow_plant) is None
    # the same graph in C and in CasADi's virtual machine: they differ by rounding only
    # (merged subexpressions, the C compiler's order), which moves CVODES' step choices
    # a little; the runs agree to a tenth of the tolerance's scale, where a wrong
    # Jacobian, input or parameter order would be off by orders of magnitude more
    scale = np.maximum(np.abs(slow.outputs).max(axis=1, keepdims=True), 1e-12)
    assert np.max(np.abs(fast.outputs - slow.outputs) / scale) < 1e-6
    sx = np.maximum(np.abs(slow.states).max(axis=1, keepdims=True), 1e-12)
    assert np.max(np.abs(fast.states - slow.states) / sx) < 1e-6


def test_without_a_compiler_one_note_and_the_same_run(monkeypatch, capsys):
    monkeypatch.setattr(compiled_module.shutil, "which", lambda name: None)
    monkeypatch.delenv("TURBOCTL_COMPILE", raising=False)
    monkeypatch.setitem(simulation._NOTE, "shown", False)
    plant = plants.load("fcu")
    first = _fcu_step(plant)
    second = _fcu_step(plants.load("fcu"))
    err = capsys.readouterr().err
    assert err.count("no C compiler") == 1, err  # one line, once per process
    np.testing.assert_array_equal(first.outputs, second.outputs)
    assert np.all(np.isfinite(first.outputs))


def test_turned_off_compiling_prints_nothing(monkeypatch, capsys):
    monkeypatch.setenv("TURBOCTL_COMPILE", "0")
    monkeypatch.setitem(simulation._NOTE, "shown", False)
    _fcu_step(plants.load("fcu"))
    assert "no C compiler" not in capsys.readouterr().err


@needs_compiler
def test_compiled_graph_is_loaded_from_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TURBOCTL_CACHE", str(tmp_path))
    x = ca.SX.sym("x", 3)
    fun = ca.Function("fast_path_probe", [x], [ca.sin(x) * ca.sum1(x) + x[0] * x[1]])
    fast = compiled_graph(fun, jacobian=True)
    assert fast.class_name() == "External"
    v = np.array([0.3, -1.2, 2.0])
    np.testing.assert_allclose(np.asarray(fast(v)).ravel(), np.asarray(fun(v)).ravel(),
                               rtol=1e-14)
    # the Jacobian travels with it (what CVODES asks)
    jac_ref = np.asarray(ca.Function("j", [x], [ca.jacobian(fun(x), x)])(v))
    y = ca.MX.sym("y", 3)
    jf = ca.Function("jf", [y], [ca.jacobian(fast(y), y)])
    np.testing.assert_allclose(np.asarray(jf(v)), jac_ref, rtol=1e-12)
    assert len(list(tmp_path.glob("fast_path_probe-jac-*.so"))) == 1

    def no_build(*args, **kwargs):
        raise AssertionError("rebuilt although cached")
    monkeypatch.setattr(compiled_module, "_build", no_build)
    again = compiled_graph(fun, jacobian=True)  # same graph: loaded, not rebuilt
    np.testing.assert_allclose(np.asarray(again(v)).ravel(), np.asarray(fun(v)).ravel(),
                               rtol=1e-14)


def test_a_failed_build_falls_back(tmp_path, monkeypatch):
    monkeypatch.setenv("TURBOCTL_CACHE", str(tmp_path))
    monkeypatch.setattr(compiled_module, "_build", lambda *a, **k: False)
    x = ca.SX.sym("x")
    fun = ca.Function("fast_path_failing", [x], [x**2])
    assert compiled_graph(fun) is fun or not compiler_available()


def test_evaluate_matches_the_plain_call():
    x = ca.SX.sym("x", 2, 3)
    p = ca.SX.sym("p")
    fun = ca.Function("f", [x, p], [p * x, ca.sum2(x)])
    xv = np.arange(6.0).reshape(2, 3)
    (a, b), stats = evaluate(fun, [xv, 2.0])
    assert stats == {}
    np.testing.assert_array_equal(a, 2.0 * xv)
    np.testing.assert_array_equal(b, xv.sum(axis=1, keepdims=True))
    # a missing input is zero; a broadcast one goes through CasADi's own call
    (a0, _), _ = evaluate(fun, [xv])
    np.testing.assert_array_equal(a0, 0.0 * xv)
    mapped = fun.map(4)
    (am, _), _ = evaluate(mapped, [np.tile(xv, 4), np.arange(4.0)])
    np.testing.assert_array_equal(am[:, 3:6], 1.0 * xv)


def test_evaluate_raises_the_integrators_reason():
    x = ca.SX.sym("x")
    integ = ca.integrator("blowup", "cvodes", {"x": x, "ode": x**2}, 0.0, 2.0,
                          {"max_num_steps": 50, "show_eval_warnings": False,
                           "disable_internal_warnings": True})
    with pytest.raises(RuntimeError):
        evaluate(integ, [1.0])
