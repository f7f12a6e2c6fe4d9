"""The report's parts on two processes (validation.report_content.build_sections): the
same sections in the report's order as one after the other, progress as parts end."""

import os
import threading

import pytest

from validation import report_content
from validation.results import Section, check_le


def _part(key, value):
    def fn(quick):
        return [Section(key, key.upper(), checks=[check_le(f"{key} pid", value, 1e9, "-",
                                                           str(os.getpid()))])]
    return fn


def _unpicklable(quick):
    sec = Section("lock", "LOCK")
    sec.tables = [threading.Lock()]  # a result that cannot travel between processes
    return [sec]


@pytest.fixture
def parts(monkeypatch):
    chosen = [("seed", "seed part", _part("seed", 1.0)),
              ("transients", "transient part", _part("transients", 2.0)),
              ("lock", "lock part", _unpicklable),
              ("loops", "loop part", _part("loops", 3.0))]
    monkeypatch.setattr(report_content, "report_parts", lambda data=None: chosen)
    return chosen


class _Progress:
    def __init__(self):
        self.steps, self.notes = [], []

    def __call__(self, what=""):
        self.steps.append(what)

    def note(self, what):
        self.notes.append(what)


def test_parallel_parts_come_back_in_order(parts, monkeypatch):
    monkeypatch.setenv("TURBOCTL_JOBS", "2")
    progress = _Progress()
    sections = report_content.build_sections(True, progress=progress)
    assert [s.key for s in sections] == ["seed", "transients", "lock", "loops"]
    assert [c.value for s in sections for c in s.checks] == [1.0, 2.0, 3.0]
    # computed elsewhere: the parts ran in worker processes (the lock part, whose result
    # cannot be pickled, ran again here)
    pids = {c.detail for s in sections for c in s.checks}
    assert str(os.getpid()) not in pids
    assert isinstance(sections[2].tables[0], type(threading.Lock()))
    assert sorted(progress.steps) == sorted(p[1] for p in parts)
    assert len(progress.notes) == 1 and "on 2 processes" in progress.notes[0]


def test_one_job_runs_in_this_process(parts, monkeypatch):
    monkeypatch.setenv("TURBOCTL_JOBS", "1")
    progress = _Progress()
    sections = report_content.build_sections(True, progress=progress)
    assert [s.key for s in sections] == ["seed", "transients", "lock", "loops"]
    assert {c.detail for s in sections for c in s.checks} == {str(os.getpid())}
    assert progress.steps == [p[1] for p in parts]  # in order, one after the other


def test_a_bad_job_count_is_named(monkeypatch):
    monkeypatch.setenv("TURBOCTL_JOBS", "two")
    with pytest.raises(ValueError, match="TURBOCTL_JOBS"):
        report_content.report_jobs()
