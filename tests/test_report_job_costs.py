"""What the report's job runner saves (validation.report_content, issue 16): one BLAS
thread per process in the workers (the caller's count back afterwards), and the
prerequisite's shared steady states, inherited by the transient jobs."""

import os

import pytest

from validation import report_content
from validation.results import Section, check_le


def _openblas_counts() -> dict:
    """The loaded OpenBLAS libraries' thread counts. numpy's and scipy's wheels (what
    pyproject.toml installs) bundle OpenBLAS, so in CI none found is a failure; elsewhere
    (numpy on MKL or Accelerate) the setting has nothing to act on and the test skips."""
    counts = report_content._blas_thread_counts()
    if not counts:
        if os.environ.get("CI"):
            pytest.fail("no OpenBLAS library found in this process: numpy's and scipy's "
                        "wheels bundle one; the BLAS-thread setting would act on nothing")
        pytest.skip("no OpenBLAS library found in this process")
    return counts


def _blas_part(quick):
    counts = report_content._blas_thread_counts()
    return [Section("blas", "BLAS", checks=[check_le(
        "largest BLAS thread count in the worker", float(max(counts.values())), 1.0, "-",
        str(counts))])]


def test_workers_run_one_blas_thread_and_the_caller_keeps_its_own(monkeypatch):
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    before = _openblas_counts()
    # a count of two here, so that the workers' one is theirs, not inherited by chance
    # (a library built for one thread, as another package may load, stays at one: the
    # reference is what the libraries report after the setting)
    report_content._blas_thread_counts(2)
    caller = report_content._blas_thread_counts()
    assert max(caller.values()) == 2
    try:
        monkeypatch.setenv("TURBOCTL_JOBS", "2")
        monkeypatch.setattr(report_content, "report_parts", lambda data=None: [
            ("a", "a", _blas_part), ("b", "b", _blas_part)])
        sections = report_content.build_sections(True)
        assert [s.key for s in sections] == ["blas", "blas"]
        assert all(s.passed for s in sections), [s.checks[0].detail for s in sections]
        assert report_content._blas_thread_counts() == caller
    finally:
        report_content._restore_blas_threads(before)


def test_the_users_blas_threads_are_left_alone(monkeypatch):
    before = _openblas_counts()
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    report_content._blas_thread_counts(2)
    chosen = report_content._blas_thread_counts()
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    try:
        assert report_content._blas_thread_counts(1) == {}
        assert report_content._blas_thread_counts() == chosen
    finally:
        report_content._restore_blas_threads(before)


def test_transient_jobs_tell_the_prerequisite_their_days(monkeypatch):
    """The full report's transient jobs name every day for the prerequisite to trim its
    maximum and idle at; the quick one none (its one run at ISA trims its own)."""
    from validation import engine_transients as et

    monkeypatch.setattr(report_content, "_SHARED", {})
    report_content._transient_jobs(False)
    assert [d.name for d in report_content._SHARED["transient_days"]] == list(et.DAYS)
    report_content._transient_jobs(True)
    assert report_content._SHARED["transient_days"] == []
