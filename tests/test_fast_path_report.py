"""The report's jobs on two processes (validation.report_content.build_sections): the
same sections in the report's order as one after the other, progress as jobs end (printed
by the process that ran the job), prerequisites computed once and inherited, figures
rendered where they were computed."""

import os
import threading

import pytest

from turboctl.progress import ProgressBar
from validation import report_content
from validation.results import FigureSpec, Section, check_le, guarded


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


def _bar(tmp_path, total):
    """A progress bar on a file every process appends to (the workers print their own
    steps, as the command's bar does on stderr)."""
    stream = open(tmp_path / "progress.txt", "a")  # noqa: SIM115 - closed by the caller
    return ProgressBar(total, "report", stream=stream)


def _lines(tmp_path, bar):
    bar.stream.close()
    return (tmp_path / "progress.txt").read_text().splitlines()


def test_parallel_parts_come_back_in_order(parts, monkeypatch, tmp_path):
    monkeypatch.setenv("TURBOCTL_JOBS", "2")
    bar = _bar(tmp_path, len(parts))
    sections = report_content.build_sections(True, progress=bar)
    lines = _lines(tmp_path, bar)
    assert [s.key for s in sections] == ["seed", "transients", "lock", "loops"]
    assert [c.value for s in sections for c in s.checks] == [1.0, 2.0, 3.0]
    # computed elsewhere: the parts ran in worker processes (the lock part, whose result
    # cannot be pickled, ran again here)
    pids = {c.detail for s in sections for c in s.checks}
    assert str(os.getpid()) not in pids
    assert isinstance(sections[2].tables[0], type(threading.Lock()))
    steps = [ln for ln in lines if "] " in ln]
    # one step per part (the lock part once: reported where it was kept), counted 1..4
    # across the processes
    assert sorted(ln.split("s ", 1)[1].rsplit(" (", 1)[0] for ln in steps) == \
        sorted(p[1] for p in parts)
    assert sorted(ln.split("] ")[1].split(" ")[0] for ln in steps) == \
        [f"{k}/4" for k in range(1, 5)]
    notes = [ln for ln in lines if "] " not in ln]
    assert len(notes) == 1 and "on 2 processes" in notes[0]
    assert bar.done == 4  # the parent's bar knows the workers' steps


def test_one_job_runs_in_this_process(parts, monkeypatch, tmp_path):
    monkeypatch.setenv("TURBOCTL_JOBS", "1")
    bar = _bar(tmp_path, len(parts))
    sections = report_content.build_sections(True, progress=bar)
    lines = _lines(tmp_path, bar)
    assert [s.key for s in sections] == ["seed", "transients", "lock", "loops"]
    assert {c.detail for s in sections for c in s.checks} == {str(os.getpid())}
    steps = [ln.split("s ", 1)[1].rsplit(" (", 1)[0] for ln in lines if "] " in ln]
    assert steps == [p[1] for p in parts]  # in order, one after the other


def test_a_bad_job_count_is_named(monkeypatch):
    monkeypatch.setenv("TURBOCTL_JOBS", "two")
    with pytest.raises(ValueError, match="TURBOCTL_JOBS"):
        report_content.report_jobs()


_MADE: list = []


def _prerequisite():
    _MADE.append(os.getpid())


def _needing(tag):
    """Jobs that read the prerequisite: they see the parent's (inherited), never their
    own."""
    def jobs(quick):
        def job(name):
            def fn(note):
                note(f"{name} half way")
                return [Section(name, name, checks=[check_le(
                    f"{name} made", float(len(_MADE)), 1.0, "-",
                    f"{os.getpid()} {_MADE}")])]
            return fn
        return [(f"{tag}{k}", f"{tag} {k}", job(f"{tag}{k}")) for k in range(3)]
    return jobs


def test_a_prerequisite_is_computed_once_and_inherited(monkeypatch, tmp_path):
    monkeypatch.setenv("TURBOCTL_JOBS", "2")
    _MADE.clear()
    monkeypatch.setitem(report_content.PREREQUISITES, "made", _prerequisite)
    split = report_content.SplitPart(
        _needing("n"), lambda secs: [Section("wrap", "WRAP", subsections=secs)], "made")
    free = report_content.SplitPart(_needing("f"))
    monkeypatch.setattr(report_content, "report_parts", lambda data=None: [
        ("free", "free part", free), ("needs", "needing part", split)])
    bar = _bar(tmp_path, 6)
    sections = report_content.build_sections(True, progress=bar)
    lines = _lines(tmp_path, bar)
    assert [s.key for s in sections] == ["f0", "f1", "f2", "wrap"]
    assert [s.key for s in sections[3].subsections] == ["n0", "n1", "n2"]
    assert _MADE == [os.getpid()]  # once, here
    needing = sections[3].subsections
    assert all(c.value == 1.0 and c.detail.endswith(f"[{os.getpid()}]")
               for s in needing for c in s.checks)
    assert all(c.detail.split()[0] != str(os.getpid()) for s in needing for c in s.checks)
    # the jobs' own progress notes (grid points, studies) reach the bar
    assert sum("half way" in ln for ln in lines) == 6
    # the split part called whole in one process gives the same sections
    whole = split(True)
    assert [s.key for s in whole[0].subsections] == ["n0", "n1", "n2"]


def test_figures_render_where_computed(monkeypatch):
    monkeypatch.setenv("TURBOCTL_JOBS", "2")

    def part(quick):
        return [Section("fig", "FIG", figures=[FigureSpec("f", "F", lambda fig: None)])]

    monkeypatch.setattr(report_content, "report_parts", lambda data=None: [
        ("a", "a", part), ("b", "b", part)])

    def render(sections):
        for s in sections:
            for spec in s.figures:
                spec.png = f"rendered in {os.getpid()}"

    sections = report_content.build_sections(True, render=render)
    assert all(s.figures[0].png.startswith("rendered in ") for s in sections)
    assert all(s.figures[0].png != f"rendered in {os.getpid()}" for s in sections)


def test_transient_jobs_are_transient_sections(monkeypatch):
    """The full report's transient jobs make the calls transient_sections makes, in the
    same order (recorded on stand-ins: the runs themselves take minutes)."""
    from validation import engine_transients as et

    calls = []
    monkeypatch.setattr(et, "coupled_engine_ecu", lambda *a: "model")
    monkeypatch.setattr(et, "manoeuvre_section", lambda model, key, days, duration=None:
                        calls.append((model, key, [d.name for d in days], duration))
                        or Section(f"transient_{key}", key))
    expected = et.transient_sections(False)
    reference = list(calls)
    calls.clear()
    jobs = report_content._transient_jobs(False)
    got = [s for k, t, fn in jobs for s in guarded(k, t, lambda fn=fn: fn(print))]
    assert calls == reference and [s.key for s in got] == [s.key for s in expected]
    assert [k for k, _t, _f in jobs] == [s.key for s in expected]


def test_engine_jobs_are_engine_sections(monkeypatch):
    """The report's engine-study jobs call what engine_sections calls, with the same
    arguments, keys and titles (recorded on stand-ins for the studies)."""
    from validation import engine_closed_loop as ecl

    calls = []

    class Model:
        engine = "engine"

    def stand_in(name):
        def fn(*args, **kwargs):
            calls.append((name, tuple(type(a).__name__ if isinstance(a, Model) else a
                                      for a in args), kwargs))
            return Section(f"s{len(calls)}", name)
        return fn

    for name in ("load_acceptance", "_without_limiters", "limiter_engagement",
                 "protection_transients", "fuel_flow_effect", "air_flow_effect"):
        monkeypatch.setattr(ecl, name, stand_in(name))
    monkeypatch.setattr(ecl, "closed_loop_engine", Model)
    monkeypatch.setattr(report_content, "_SHARED", {})
    for quick in (False, True):
        titles = []
        expected = ecl.engine_sections(quick, progress=titles.append)
        reference = list(calls)
        calls.clear()
        jobs = report_content._engine_jobs(quick)
        got = [s for k, t, fn in jobs for s in guarded(k, t, lambda fn=fn: fn(print))]
        assert calls == reference and len(got) == len(expected)
        assert [t for _k, t, _f in jobs] == titles
        calls.clear()


def test_a_job_whose_worker_dies_runs_here(monkeypatch):
    monkeypatch.setenv("TURBOCTL_JOBS", "2")
    parent = os.getpid()

    def dies_elsewhere(quick):
        if os.getpid() != parent:
            os._exit(3)  # the worker crashes (as on a segfault) before its result is kept
        return [Section("dies", "DIES", checks=[check_le("here", 1.0, 2.0)])]

    monkeypatch.setattr(report_content, "report_parts", lambda data=None: [
        ("ok", "ok part", _part("ok", 1.0)), ("dies", "dying part", dies_elsewhere),
        ("ok2", "ok part 2", _part("ok2", 2.0))])
    sections = report_content.build_sections(True)
    assert [s.key for s in sections] == ["ok", "dies", "ok2"]
    assert [c.value for s in sections for c in s.checks] == [1.0, 1.0, 2.0]
