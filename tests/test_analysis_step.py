"""design.analysis's loop-free evaluations against python-control's own.

The step responses (:func:`design.analysis.step_output`, the blocked recursion the fast
evaluator also uses), the stacked frequency response and the disk margins replace
python-control calls with a Python loop per sample / frequency; each must give
python-control's numbers to rounding (the report's check values must not move)."""

import math

import control
import numpy as np
import pytest

from design import analysis
from design.analysis import loop_metrics, step_output
from design.controllers import Controller
from design.ecu import Lvdt
from design.loops import FeedbackLoop
from design.synthetic import ehsa_like, fcu_like


@pytest.fixture(scope="module")
def loops():
    ehsa = FeedbackLoop("ehsa", ehsa_like(), actuator="current", output="piston_position",
                        disturbance="load_force", sensor=Lvdt(gain=100.0), bias=0.3)
    fcu = FeedbackLoop("fcu", fcu_like(), actuator="current",
                       output="metering_valve_position", sensor=Lvdt(gain=4000.0), bias=0.4)
    return [ehsa.with_controller(Controller("pi", {"kp": 0.5, "ki": 2.0}, sign=-1)),
            fcu.with_controller(Controller("pi", {"kp": 2e-4, "ki": 4e-3}, sign=-1))]


def _close(ours, ref):
    ref = np.asarray(ref, dtype=float)
    assert ours.shape == ref.shape
    scale = np.max(np.abs(ref))
    assert np.max(np.abs(ours - ref)) <= 1e-12 * scale, np.max(np.abs(ours - ref)) / scale


@pytest.mark.parametrize("discrete", [True, False])
def test_step_output_is_python_controls_step_response(loops, discrete):
    for loop in loops:
        cl = loop.closed_loop(discrete)
        dt = loop.ecu.sample_time
        t = (np.arange(0.0, 0.5 + dt / 2, dt) if discrete else np.linspace(0.0, 0.5, 4000))
        for i, j in ((0, 0), (2, 0), (0, 1)):
            if j >= cl.ninputs:
                continue
            sys = cl[i, j]
            _close(step_output(sys, t), control.step_response(sys, t).outputs)


@pytest.mark.parametrize("seed", [0, 1])
def test_step_output_on_a_high_order_system(seed):
    """A random 24-state system, spectral radius 0.995 (slow: 7,001 samples, many
    blocks of the recursion), against scipy's dlsim and an extended-precision
    recursion (both roundings within 1e-12 of it)."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(24, 24))
    a *= 0.995 / np.max(np.abs(np.linalg.eigvals(a)))
    b, c, d = rng.normal(size=(24, 1)), rng.normal(size=(1, 24)), rng.normal(size=(1, 1))
    sys = control.ss(a, b, c, d, 1e-3)
    t = np.arange(0, 7001) * 1e-3
    ours = step_output(sys, t)
    _close(ours, control.step_response(sys, t).outputs)
    x, exact = np.zeros(24, dtype=np.longdouble), np.empty(t.size, dtype=np.longdouble)
    al, bl, cl = (m.astype(np.longdouble) for m in (a, b[:, 0], c[0]))
    for k in range(t.size):
        exact[k] = cl @ x + np.longdouble(d[0, 0])
        x = al @ x + bl
    _close(ours, exact)


def test_step_output_refuses_mimo(loops):
    with pytest.raises(ValueError, match="SISO"):
        step_output(loops[0].closed_loop(True), np.arange(3) * 1e-3)


@pytest.mark.parametrize("discrete", [True, False])
def test_frequency_response_and_disk_margins_are_python_controls(loops, discrete):
    for loop in loops:
        lsys = loop.loop_transfer(discrete)
        w = analysis.frequency_grid(loop, 400, discrete)
        x = np.exp(1j * w * lsys.dt) if discrete else 1j * w
        ref = np.asarray(lsys(x)).reshape(1, 1, -1)
        ours = analysis._evaluate(lsys, x, chunk=64)
        assert np.max(np.abs(ours - ref)) <= 1e-13 * np.max(np.abs(ref))
        for mine, theirs in zip(analysis._frd_margins(ours, w), control.stability_margins(
                control.frd(ref, w), returnall=True)):
            np.testing.assert_allclose(mine, theirs, rtol=1e-12)
        dm, dgm, dpm = control.disk_margins(lsys, w, skew=0.0)
        assert analysis._disk_margins(lsys, w, discrete) == pytest.approx(
            (dm, dgm, dpm), rel=1e-12)


def _python_control_way(monkeypatch):
    """design.analysis with its replacements put back to the python-control calls."""
    monkeypatch.setattr(analysis, "step_output",
                        lambda sys, t: np.asarray(control.step_response(sys, t).outputs))
    monkeypatch.setattr(analysis, "_evaluate", lambda sys, x: np.asarray(sys(x)).reshape(
        sys.noutputs, sys.ninputs, len(x)))
    monkeypatch.setattr(analysis, "_frd_margins", lambda resp, w: control.stability_margins(
        control.frd(resp, w), returnall=True))

    def disk(lsys, w, discrete, response=None):
        dm, dgm, dpm = control.disk_margins(lsys, w, skew=0.0)
        return float(dm), float(dgm), float(dpm)

    monkeypatch.setattr(analysis, "_disk_margins", disk)


@pytest.mark.parametrize("discrete", [True, False])
def test_loop_metrics_as_with_python_control(loops, discrete, monkeypatch):
    """Every metric as python-control's step_info / step_response / frd +
    stability_margins / disk_margins gave it (relative 1e-10: rounding only)."""
    ours = [loop_metrics(loop, discrete) for loop in loops]
    _python_control_way(monkeypatch)
    for got, loop in zip(ours, loops):
        ref = loop_metrics(loop, discrete)
        assert got.keys() == ref.keys()
        for key, value in ref.items():
            assert got[key] == pytest.approx(value, rel=1e-10, abs=1e-12), key


def test_disk_gain_margin_in_db_from_alpha(loops):
    """The disk-based gain margin is python-control's (already in dB: not 20 log10 of it
    again) and agrees with the disk margin alpha through the balanced disk's real-axis
    intercept gamma_max = (1 + alpha/2) / (1 - alpha/2) (Seiler, Packard and Gahinet, 'An
    introduction to disk margins', IEEE Control Systems 2020); the reference is that
    formula, not the implementation."""
    for loop in loops:
        for discrete in (True, False):
            m = loop_metrics(loop, discrete)
            alpha = m["disk_margin"]
            if alpha >= 2:  # the disk covers every gain increase
                assert m["disk_gain_margin_db"] == math.inf
                continue
            expected = 20 * math.log10((1 + alpha / 2) / (1 - alpha / 2))
            assert math.isclose(m["disk_gain_margin_db"], expected, rel_tol=1e-9), \
                (loop.name, discrete, m["disk_gain_margin_db"], expected)
            # the disk margin is the more conservative one
            assert m["disk_gain_margin_db"] <= m["gain_margin_db"] + 1e-9
