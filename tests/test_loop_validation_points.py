"""The report's small-step validation runs each scheduled point as an executor task: a
point that fails is a failed check naming its reason, and the other points still run."""
import pytest

from validation import loop_validation as lv


def _steps(section):
    return next(s for s in section.subsections if s.key.endswith("_steps"))


def test_a_failing_point_is_a_failed_check_not_an_abort(monkeypatch):
    original = lv._StepTask.__call__

    def flaky(self, index):
        if index == 1:
            raise RuntimeError("trim did not converge (injected)")
        return original(self, index)

    monkeypatch.setattr(lv._StepTask, "__call__", flaky)
    steps = _steps(lv.validate_loop("igv", quick=True))
    failed = [c for c in steps.checks if not c.passed]
    assert len(failed) == 1
    assert "small steps run" in failed[0].name
    assert "injected" in failed[0].detail
    points = len(lv.scheduled_points(
        {v: list(a) for v, a in zip(*_grid_of("igv"))}))
    assert len(steps.tables[0].rows) == points - 1  # every other point ran


def _grid_of(name):
    gs, _ = lv.loop_artifacts(name, quick=True)
    return gs.variables, gs.axes


def test_no_point_running_fails_the_section(monkeypatch):
    def broken(self, index):
        raise RuntimeError("solver failed (injected)")

    monkeypatch.setattr(lv._StepTask, "__call__", broken)
    with pytest.raises(RuntimeError, match="no grid point"):
        lv.validate_loop("igv", quick=True)
