"""Sensor noise, ADC quantisation and ECU delay jitter in the nonlinear sampled step
(validation.closed_loop.simulate_sampled_loop's read_noise, quantisation and
delay_jitter; validation.robust seeds them per sample)."""

import numpy as np
import pytest

from plants.errors import SimulationError
from validation.closed_loop import simulate_sampled_loop
from validation.robust import _evaluator, _imperfections, evaluate_sample, robust_context


@pytest.fixture(scope="module")
def igv_step():
    ctx = robust_context("igv", seed=4)
    ev = _evaluator(ctx)
    loop, plant, op, _point = ev.loop_at(ev.uncertainty.nominal())
    y0 = float(op.state(loop.output)) if loop.output in plant.state_names else \
        float(op.output(loop.output))
    dt = loop.ecu.sample_time
    n = 40

    def run(**kw):
        sim = simulate_sampled_loop(plant, None, loop, n * dt, lambda t: y0 + 2e-4, x0=op, **kw)
        return sim.outputs[loop.output]

    return ctx, run, n, dt


def test_zero_noise_and_jitter_change_nothing(igv_step):
    _ctx, run, n, _dt = igv_step
    clean = run()
    np.testing.assert_array_equal(run(read_noise=np.zeros(n), delay_jitter=np.zeros(n)),
                                  clean)


def test_noise_quantisation_and_jitter_act_on_the_loop(igv_step):
    _ctx, run, n, dt = igv_step
    clean = run()
    rng = np.random.default_rng(0)
    noisy = run(read_noise=1e-3 * rng.standard_normal(n))
    late = run(delay_jitter=np.full(n, 0.5 * dt))
    coarse = run(quantisation=0.01)  # 10 mV: 0.1 mm of the IGV's 0.1 V/mm LVDT
    for y in (noisy, late, coarse):
        assert np.all(np.isfinite(y)) and np.max(np.abs(y - clean)) > 1e-9
    # a command held late by half a sample lags the clean response's rise
    k = int(np.argmax(np.abs(clean - clean[0]) > 1e-5))
    assert abs(late[k] - late[0]) < abs(clean[k] - clean[0])


@pytest.mark.parametrize("kw, message", [
    ({"read_noise": np.zeros(3)}, "read_noise needs 40"),
    ({"delay_jitter": np.full(40, 1.0)}, "delay_jitter values must lie in"),
    ({"read_noise": np.full(40, np.nan)}, "finite"),
    ({"quantisation": -1.0}, "quantisation"),
])
def test_bad_imperfections_refused(igv_step, kw, message):
    _ctx, run, _n, _dt = igv_step
    with pytest.raises(SimulationError, match=message):
        run(**kw)


def test_a_sample_draws_its_own_noise_from_seed_and_index():
    signals = {"lvdt_noise": 1e-3, "lvdt_quantisation": 2.44e-3, "ecu_delay_jitter": 2e-4}
    a = _imperfections(7, 3, signals, 0.05, 1e-3)
    b = _imperfections(7, 3, signals, 0.05, 1e-3)
    c = _imperfections(7, 4, signals, 0.05, 1e-3)
    np.testing.assert_array_equal(a["read_noise"], b["read_noise"])
    assert not np.array_equal(a["read_noise"], c["read_noise"])
    assert a["quantisation"] == 2.44e-3 and a["read_noise"].shape == (50,)
    assert 0 <= a["delay_jitter"].min() and a["delay_jitter"].max() <= 2e-4
    assert _imperfections(7, 3, {}, 0.05, 1e-3) == {}


def test_nonlinear_step_of_a_sample_sees_its_noise(igv_step):
    ctx, _run, _n, _dt = igv_step
    ev = _evaluator(ctx)
    first = evaluate_sample(ctx, 2)
    assert evaluate_sample(ctx, 2) == first  # reproducible from seed and index alone
    values = ev.uncertainty.sample(ctx.seed, 2)
    u = ev.uncertainty
    quiet = dict(zip(u.names, values))
    for name in ("lvdt_noise", "lvdt_quantisation", "ecu_delay_jitter"):
        quiet[name] = 0.0
    clean = ev.evaluate(np.array([quiet[n] for n in u.names]), index=2)
    # the linear metrics do not see the sensor and ECU imperfections; the step does
    assert clean["metrics"]["phase_margin_deg"] == first["metrics"]["phase_margin_deg"]
    assert clean["metrics"]["nonlinear_steady_state_error_pct"] != \
        first["metrics"]["nonlinear_steady_state_error_pct"]


def test_nonlinear_samples_bitwise_the_same_on_two_workers(igv_step):
    """The nonlinear step with its noise, on the shared graph, whatever ran before in the
    process: in this process (after other samples) and on two fresh loky workers."""
    from linearize.executor import run_samples
    from validation.robust import SampleTask

    ctx, _run, _n, _dt = igv_step
    task = SampleTask(ctx)
    here = run_samples(task, [1, 0], jobs=1)
    there = run_samples(task, [1, 0], jobs=2, batch=1)
    assert all(o.ok for o in here)
    assert [o.result for o in here] == [o.result for o in there]
