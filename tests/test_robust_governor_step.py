"""The governor's nonlinear step in a robust run: the sampled closed-loop engine
(validation.engine_closed_loop) on a sampled engine, one short sample (the machinery;
the documented yields come from bench/bench_robust.py)."""

import math

import pytest

from validation.robust import _evaluator, evaluate_sample, robust_context


@pytest.fixture(scope="module")
def governor_ctx(engine_outer):  # the shipped outer loop, tuned once per test run
    # a record of 0.3 s: far shorter than the loop's 1.2 s settling (a cheap sample
    # whose settling check must fail), long enough to see the step's rise
    return robust_context("governor", seed=0, step_duration=0.3)


def test_governor_sample_runs_the_nonlinear_step_on_the_sampled_engine(governor_ctx):
    r = evaluate_sample(governor_ctx, 0)
    m, checks = r["metrics"], r["checks"]
    assert {"nonlinear_overshoot", "nonlinear_steady_state_error"} <= set(checks)
    assert math.isfinite(m["nonlinear_overshoot_pct"])
    # 0.3 s of a 1 % reference step: the PT speed has moved toward the new reference
    # (the error left is under the whole step) but is not yet in the 2 % band
    assert 2.0 < m["nonlinear_steady_state_error_pct"] < 100.0
    assert checks["nonlinear_steady_state_error"] is False and r["passed"] is False
    # the linear evaluation alone has no nonlinear metric
    lin = _evaluator(governor_ctx).evaluate(
        _evaluator(governor_ctx).uncertainty.sample(0, 0), nonlinear=False)
    assert not any(k.startswith("nonlinear") for k in lin["metrics"])
    assert lin["metrics"]["phase_margin_deg"] == m["phase_margin_deg"]


def test_governor_step_only_for_the_shipped_outer_loop_governor(governor_ctx):
    from design.controllers import Controller

    ev = _evaluator(governor_ctx)
    shipped = ev.fixed
    assert ev.governor_step_applies(shipped)
    other = Controller(shipped.structure, {k: 2 * v for k, v in shipped.gains.items()},
                       sign=shipped.sign, bias=shipped.bias)
    assert not ev.governor_step_applies(other)
