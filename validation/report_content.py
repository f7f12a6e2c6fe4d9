"""What ``turboctl report`` contains: an ordered list of parts, each computing sections.

Each part is ``(key, title, fn)`` with ``fn(quick) -> list[Section]``; the command runs
them with a progress bar and renders the result. A part that cannot run on the plants
present is reported as a failed check naming the error, never skipped silently. The
shipped parts are :class:`SplitPart` objects: their work comes as jobs (a loop, an engine
study, a transient manoeuvre), which :func:`build_sections` runs on two processes, the
engine's outer-loop design computed once for all the jobs that need it.
"""

from __future__ import annotations

from collections.abc import Callable

import plants
from design.artifacts import load_artifact
from design.errors import DesignError

from .compare import compare_data
from .engine_transients import transient_sections
from .estimation import fit_data
from .loop_validation import validate_loop, validated_loops
from .results import FigureSpec, Section, Table, check_le, guarded
from .seed import seed_sections

__all__ = ["report_parts", "build_sections", "load_loop_artifacts", "report_jobs",
           "report_steps", "SplitPart", "PREREQUISITES"]


def _seed_section(seed: list[Section]) -> Section:
    return Section("seed", "Seed reproduction", "The toolbox's counterparts of the seed "
                    "paper's figures, each with its claim checked.", subsections=seed)


def _engine_section(studies: list[Section]) -> Section:
    return Section("engine", "Engine studies in closed loop", "The nonlinear engine under "
                    "its governor and TIT / HP-speed limiters (FCU loop as a lag, vanes on "
                    "their schedules): load acceptance, limiter engagement, and the effect "
                    "of fuel flow and of air flow (IGV, PTS) on the dynamic performance.",
                    subsections=studies)


def _transient_section(transients: list[Section]) -> Section:
    return Section("transients", "Engine transients on the coupled plant", "The coupled "
                    "turboshaft (engine + FCU + IGV and PTS EHSAs) under the sampled ECU "
                    "running the designed position loops and the governor/limiter "
                    "selection: idle -> maximum acceleration, maximum -> idle deceleration, "
                    "full load dump, load acceptance 50 -> 100 %, at the cold, standard, hot "
                    "and 3000 m days (--quick: the load acceptance at ISA).",
                    subsections=transients)


def load_loop_artifacts(files: list | None) -> dict:
    """``report --design FILE ...``: each file's artifact by loop and kind
    (``{loop: {"design": Design, "schedule": GainSchedule}}``), read and checked up
    front (a bad file is a DesignError naming it)."""
    out: dict = {}
    if not files:
        return out

    for path in files:
        art = load_artifact(path)
        loop = art.loop.name if hasattr(art, "controller") else art.loop
        kind = "design" if hasattr(art, "controller") else "schedule"
        if loop not in validated_loops():
            raise DesignError(f"{path}: loop {loop!r} has no report section; those with "
                              f"one: {', '.join(validated_loops())}")
        if kind in out.setdefault(loop, {}):
            raise DesignError(f"{path}: a second {kind} artifact for loop {loop!r}")
        out[loop][kind] = art
    return out


def data_section(plant_name: str, files: list, free: list | None = None) -> Section:
    """Measured data: comparison of the plant with the records and, with ``free``
    parameters, their estimation (``turboctl compare`` / ``turboctl fit``)."""
    plant = plants.load(plant_name)
    cmp = compare_data(plant, files)
    sec = Section("data", f"Measured data: {plant_name} against {len(files)} file(s)",
                  "Each record's measured inputs replayed through the nonlinear plant from "
                  "an operating point trimmed at its first sample (docs/measured-data.md).")
    fit_rows = cmp.fit_rows()
    if fit_rows:
        sec.tables.append(Table("Fit per record and output", list(fit_rows[0]), fit_rows))
    rep = cmp.repeat_rows()
    if rep:
        sec.tables.append(Table("Repeatability of the measurement", list(rep[0]), rep))
    figures = cmp.figures()
    if free:
        est = fit_data(plant, files, free)
        rows = est.parameter_rows()
        sec.tables.append(Table("Estimated parameters", list(rows[0]), rows))
        sec.tables.append(Table("Correlation", ["name"] + [r["name"] for r in rows],
                                est.correlation_rows()))
        sec.checks.append(check_le("fit: cost after over cost before",
                                   est.cost_after / est.cost_before, 1.0, "-",
                                   est.message))
        figures = est.figures()
    for stem, fig in figures:
        sec.figures.append(FigureSpec(stem, stem.replace("_", " "), figure=fig))
    return sec


class SplitPart:
    """A report part that may run as several jobs (on several processes).

    Called as ``part(quick)`` it computes the whole part in this process (what a caller
    of :func:`report_parts` gets); :meth:`jobs` gives the same work as independent
    ``(key, title, fn(note) -> list[Section])`` jobs, and :meth:`assemble` puts their
    sections together as the whole part's (same sections, same order). ``needs``: the
    process-wide prerequisite the jobs share (:data:`PREREQUISITES`), computed once
    before the workers that run them fork, so they inherit it instead of each computing
    it again."""

    def __init__(self, jobs: Callable, assemble: Callable = list, needs: str | None = None):
        self._jobs, self._assemble, self.needs = jobs, assemble, needs

    def jobs(self, quick: bool) -> list[tuple[str, str, Callable]]:
        return self._jobs(quick)

    def assemble(self, sections: list[Section]) -> list[Section]:
        return self._assemble(sections)

    def __call__(self, quick: bool) -> list[Section]:
        out: list[Section] = []
        for key, title, fn in self.jobs(quick):
            out.extend(guarded(key, title, lambda fn=fn: fn(_quiet)))
        return self.assemble(out)


def _quiet(text: str) -> None:
    """The note of a job run without a progress bar."""


def _engine_prerequisite() -> None:
    """The engine plant, its outer loop (tuned: the costliest step shared by the engine
    studies and the transients), the closed-loop engine and the coupled ECU model with
    its run's graph (:func:`validation.engine_transients.prepare_fast_path`), built in
    this process. (Their compiled functions are built by the first job that runs
    them: on a cold cache two workers compile the two models' at once, and a library
    being compiled is waited for, not compiled twice: plants.compiled.)"""
    from . import engine_closed_loop as ecl
    from . import engine_transients as et

    ecl.engine_design()
    model = et.coupled_engine_ecu()
    et.prepare_fast_path(model)
    # the steady states every transient job reads (each day's flat-rated maximum, a
    # secant of trims, and its idle), trimmed once here rather than once per job
    for day in _SHARED.get("transient_days", ()):
        model.maximum(day)
        model.engine_steady(day, model.idle())
    _closed_loop_engine()


#: what the prerequisites built, inherited by the workers forked after them
_SHARED: dict = {}


#: prerequisites shared by several jobs: name -> function computing them in-process
PREREQUISITES: dict[str, Callable[[], None]] = {"engine": _engine_prerequisite}


def _loop_jobs(quick: bool, artifacts: dict | None):
    artifacts = artifacts or {}

    def job(name, given):
        return lambda note: validate_loop(name, quick, note, schedule=given.get("schedule"),
                                          design=given.get("design"))

    return [(f"loop_{n}", f"loop {n}", job(n, artifacts.get(n, {})))
            for n in validated_loops()]


def _closed_loop_engine():
    """The closed-loop engine the studies share (built once per process, as
    :func:`validation.engine_closed_loop.engine_sections` builds it)."""
    from . import engine_closed_loop as ecl

    if "cl" not in _SHARED:
        _SHARED["cl"] = ecl.closed_loop_engine()
    return _SHARED["cl"]


def _engine_jobs(quick: bool):
    """The engine studies as :func:`validation.engine_closed_loop.engine_sections` runs
    them (same functions, arguments, keys and titles; tests/test_fast_path_report.py
    holds the two together), one job per study."""
    from . import engine_closed_loop as ecl

    duration = 20.0
    model = _closed_loop_engine
    studies = [
        ("engine_load", "load acceptance",
         lambda: ecl.load_acceptance(model(), duration=duration)),
        ("engine_load_no_limiters", "load acceptance without limiters",
         lambda: ecl._without_limiters(model(), duration)),
        ("engine_limiter", "limiter engagement",
         lambda: ecl.limiter_engagement(model(), duration=duration)),
        ("engine_protection", "protection transients",
         lambda: ecl.protection_transients(model(), duration=duration)),
        ("engine_fuel", "effect of fuel flow",
         lambda: ecl.fuel_flow_effect(model().engine, duration=10.0 if quick else 20.0)),
        ("engine_air", "effect of air flow",
         lambda: ecl.air_flow_effect(model(), duration=10.0 if quick else 20.0,
                                     closed_duration=10.0 if quick else 15.0)),
    ]
    return [(key, f"engine {title}", lambda note, fn=fn: fn()) for key, title, fn in studies]


def _transient_jobs(quick: bool):
    """The transients as :func:`validation.engine_transients.transient_sections` computes
    them, one job per manoeuvre (every day; quick: the load acceptance at ISA, one job)."""
    from . import engine_transients as et

    # the days the prerequisite trims the shared steady states at (_engine_prerequisite)
    _SHARED["transient_days"] = [] if quick else list(et.DAYS.values())
    if quick:
        return [("transients", "engine transients", lambda note: transient_sections(True))]

    def job(key):
        return lambda note: et.manoeuvre_section(et.coupled_engine_ecu(), key,
                                                 list(et.DAYS.values()), duration=None)

    return [(f"transient_{k}", f"transient {et.MANOEUVRES[k][0]}", job(k))
            for k in et.MANOEUVRES]


def _seed_jobs(quick: bool):
    return [("seed", "seed reproduction", lambda note: seed_sections(quick))]


def report_parts(data: dict | None = None, artifacts: dict | None = None
                 ) -> list[tuple[str, str, Callable[[bool], list[Section]]]]:
    """The report's parts, in order; ``data`` = ``{"plant", "files", "free"}`` adds the
    measured-data part; ``artifacts`` (:func:`load_loop_artifacts`) replace the shipped
    designs and schedules in the loop sections. Each part's function is a
    :class:`SplitPart` (or a plain ``fn(quick)``: one job)."""
    parts = [("loops", "position loops",
              SplitPart(lambda quick: _loop_jobs(quick, artifacts))),
             ("engine", "engine studies",
              SplitPart(_engine_jobs, lambda secs: [_engine_section(secs)], "engine")),
             ("transients", "engine transients",
              SplitPart(_transient_jobs, lambda secs: [_transient_section(secs)],
                        "engine")),
             ("seed", "seed reproduction",
              SplitPart(_seed_jobs, lambda secs: [_seed_section(secs)]))]
    if data and data.get("files"):
        parts.append(("data", "measured data", lambda quick: [data_section(
            data.get("plant", "igv"), list(data["files"]), data.get("free"))]))
    return parts


#: estimated cost of a job [s on one core, measured: the CPU time its progress step
#: shows], by key (the longest start first, so that the cores finish together); a job not
#: listed counts as 2 s
_JOB_COST = {"transient_accel": 3.3, "transient_decel": 2.5, "transient_accept": 3.2,
             "transient_dump": 2.5, "transients": 3.0, "loop_fcu": 1.9, "loop_igv": 2.2,
             "loop_pts": 2.1, "seed": 1.4, "data": 3.0, "engine_protection": 3.5,
             "engine_air": 3.0, "engine_limiter": 1.8, "engine_load": 1.2,
             "engine_load_no_limiters": 1.1, "engine_fuel": 0.4}


def report_jobs() -> int:
    """Processes the report's parts run on: ``$TURBOCTL_JOBS`` if set (1: in this
    process, one after the other), else 2 where there are two cores or more."""
    import os

    env = os.environ.get("TURBOCTL_JOBS", "").strip()
    if env:
        try:
            return max(1, int(env))
        except ValueError:
            raise ValueError(f"TURBOCTL_JOBS={env!r} is not a whole number") from None
    return 2 if (os.cpu_count() or 1) >= 2 else 1


def _expand(parts, quick: bool) -> list[dict]:
    """Every part's jobs, in the report's order: ``{part, key, title, fn, needs, cost}``
    (``fn(note) -> list[Section]``)."""
    jobs = []
    for i, (key, title, fn) in enumerate(parts):
        if isinstance(fn, SplitPart):
            for k, t, f in fn.jobs(quick):
                jobs.append({"part": i, "key": k, "title": t, "fn": f, "needs": fn.needs})
        else:
            jobs.append({"part": i, "key": key, "title": title,
                         "fn": lambda note, fn=fn: fn(quick), "needs": None})
    for j in jobs:
        j["cost"] = _JOB_COST.get(j["key"], 2.0)
    return jobs


def report_steps(quick: bool, data: dict | None = None, artifacts: dict | None = None) -> int:
    """The progress bar's steps of :func:`build_sections`: one per job."""
    parts = report_parts(data, artifacts) if artifacts else report_parts(data)
    return len(_expand(parts, quick))


def _assemble(parts, jobs: list[dict], results: dict) -> list[Section]:
    sections: list[Section] = []
    for i, (_key, _title, fn) in enumerate(parts):
        got = [s for n, j in enumerate(jobs) if j["part"] == i for s in results[n]]
        sections.extend(fn.assemble(got) if isinstance(fn, SplitPart) else got)
    return sections


class _Progress:
    """The caller's progress object shared by the worker processes: the step count is
    kept in shared memory (each step is printed by the process that made it, at once),
    and ``note`` lines report grid points and studies as they end."""

    def __init__(self, progress, counter=None):
        self.progress, self.counter = progress, counter

    def step(self, title: str) -> None:
        if not self.progress:
            return
        if self.counter is None:
            self.progress(title)
            return
        with self.counter.get_lock():
            if hasattr(self.progress, "done"):
                self.progress.done = self.counter.value
            self.progress(title)
            self.counter.value += 1

    def note(self, text: str) -> None:
        note = getattr(self.progress, "note", None)
        if note:
            if self.counter is None:
                note(text)
                return
            with self.counter.get_lock():
                note(text)


def _run_job(job: dict, progress: _Progress, render) -> tuple[list[Section], str]:
    """A job's sections (guarded; their figures rendered by ``render``) and the
    progress step that reports it: its title and wall time."""
    import time

    t0, c0 = time.perf_counter(), time.process_time()
    sections = guarded(job["key"], job["title"], lambda: job["fn"](progress.note))
    if render is not None:
        render(sections)
    return sections, (f"{job['title']} ({time.perf_counter() - t0:.1f} s, CPU "
                      f"{time.process_time() - c0:.1f} s)")


def _here(job: dict, progress: _Progress, render) -> list[Section]:
    sections, step = _run_job(job, progress, render)
    progress.step(step)
    return sections


def _worker(lanes, jobs, counters, folder, progress, render) -> None:
    """A forked worker: claims the next job of its lanes (shared counters: the
    longest first) until none is left; each job's sections pickled by value into
    ``folder`` (figures draw with closures), written whole or not at all."""
    import os

    import cloudpickle

    for lane in lanes:
        order, counter = jobs[lane], counters[lane]
        while True:
            with counter.get_lock():
                k = counter.value
                counter.value += 1
            if k >= len(order):
                break
            n = order[k]
            sections, step = _run_job(jobs["all"][n], progress, render)
            try:
                data = cloudpickle.dumps(sections)
            except Exception:  # sections that do not pickle: the parent runs the job again
                continue
            tmp = os.path.join(folder, f".{n}.tmp")
            with open(tmp, "wb") as fh:
                fh.write(data)
            os.replace(tmp, os.path.join(folder, f"{n}.pkl"))
            progress.step(step)


def _order(indices: list[int], jobs: list[dict]) -> list[int]:
    """The order the workers take ``indices`` in: each part's jobs the longest first, the
    parts taken in turn (the two first jobs of the engine lane are a transient and an
    engine study: on a cold cache two workers compile two models' functions at once, not
    wait for one), the part with the longest job first."""
    by_part: dict = {}
    for n in sorted(indices, key=lambda n: (-jobs[n]["cost"], n)):
        by_part.setdefault(jobs[n]["part"], []).append(n)
    queues = list(by_part.values())  # in the order of their longest jobs
    out = []
    while any(queues):
        for q in queues:
            if q:
                out.append(q.pop(0))
    return out


def _in_parallel(parts, jobs: list[dict], jobs_n: int, progress, render) -> list[Section]:
    """The jobs on ``jobs_n`` forked workers. Jobs without a prerequisite start at once
    (on ``jobs_n - 1`` workers while this process computes the prerequisites of the
    others, on all of them when there are none); once the prerequisites are computed,
    workers forked from here (so inheriting them) take the jobs that need them, then any
    left, keeping ``jobs_n`` processes busy. A job whose worker died or whose sections do
    not pickle runs again here: the report's content never depends on the way it was
    computed."""
    import multiprocessing as mp
    import pickle
    import shutil
    import tempfile
    from multiprocessing.connection import wait

    ctx = mp.get_context("fork")
    lanes = {"free": _order([n for n, j in enumerate(jobs) if not j["needs"]], jobs),
             "needs": _order([n for n, j in enumerate(jobs) if j["needs"]], jobs),
             "all": jobs}
    counters = {"free": ctx.Value("i", 0), "needs": ctx.Value("i", 0)}
    shared = _Progress(progress, ctx.Value("i", getattr(progress, "done", 0)))
    folder = tempfile.mkdtemp(prefix="turboctl-report-")
    procs = []

    def start(which):
        p = ctx.Process(target=_worker, args=(which, lanes, counters, folder, shared, render))
        p.start()
        procs.append(p)

    def left(lane):
        return counters[lane].value < len(lanes[lane])

    try:
        needs = sorted({jobs[n]["needs"] for n in lanes["needs"]})
        first = min(len(lanes["free"]), jobs_n - 1 if needs else jobs_n)
        for _ in range(first):
            start(("free",))
        for name in needs:
            try:
                PREREQUISITES[name]()
            except Exception:  # the jobs meet the same failure, each a failed check
                pass
        # (at most one worker per job and process: workers that die before claiming a
        # job are not replaced for ever; what they left runs here)
        while (left("needs") or left("free")) and len(procs) < len(jobs) + jobs_n:
            alive = [p for p in procs if p.is_alive()]
            if len(alive) < jobs_n:
                start(("needs", "free"))
            else:
                wait([p.sentinel for p in alive])
        for p in procs:
            p.join()
        results = {}
        for n, job in enumerate(jobs):
            path = f"{folder}/{n}.pkl"
            try:
                with open(path, "rb") as fh:
                    results[n] = pickle.loads(fh.read())
            except Exception:  # the worker died or the result did not travel: run it here
                results[n] = _here(job, shared, render)
        if hasattr(progress, "done"):  # the steps the workers made, for the caller's next
            progress.done = shared.counter.value
    finally:
        for p in procs:
            if p.is_alive():
                p.kill()
        shutil.rmtree(folder, ignore_errors=True)
    return _assemble(parts, jobs, results)


#: the thread-count functions of the OpenBLAS builds numpy and scipy load (get, set)
_BLAS_THREADS = (("scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"),
                 ("scipy_openblas_get_num_threads", "scipy_openblas_set_num_threads"),
                 ("openblas_get_num_threads", "openblas_set_num_threads"))


def _blas_thread_counts(count: int | None = None) -> dict:
    """The loaded OpenBLAS libraries' thread counts (``{path: threads}``), each set to
    ``count`` if given. The report's processes each run on one core of their own: a
    second BLAS thread per process only contends for it (the trims' SVDs of 60 x 60
    Jacobians took 40 times longer with two threads per process on two busy cores, the
    position loops' jobs a third more CPU). Left as they are where the user chose
    (``OPENBLAS_NUM_THREADS``, ``OMP_NUM_THREADS``) or the libraries are not found."""
    import ctypes
    import os

    if count is not None and any(os.environ.get(v) for v in ("OPENBLAS_NUM_THREADS",
                                                             "OMP_NUM_THREADS")):
        return {}
    try:
        import scipy.linalg  # noqa: F401  (its own OpenBLAS loaded, to be set too)

        with open("/proc/self/maps") as fh:
            paths = {ln.split()[-1] for ln in fh if "openblas" in ln.rsplit("/", 1)[-1]}
    except (ImportError, OSError):
        return {}
    out = {}
    for path in sorted(paths):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for get, put in _BLAS_THREADS:
            if hasattr(lib, get) and hasattr(lib, put):
                out[path] = int(getattr(lib, get)())
                if count is not None:
                    getattr(lib, put)(int(count))
                break
    return out


def _restore_blas_threads(counts: dict) -> None:
    """Set the thread counts :func:`_blas_thread_counts` returned back."""
    import ctypes

    for path, n in counts.items():
        lib = ctypes.CDLL(path)
        for _get, put in _BLAS_THREADS:
            if hasattr(lib, put):
                getattr(lib, put)(n)
                break


def build_sections(quick: bool = False, progress=None, data: dict | None = None,
                   artifacts: dict | None = None, render=None) -> list[Section]:
    """Run every part; a part that raises becomes a section with one failed check.

    The parts' jobs (:class:`SplitPart`) run on :func:`report_jobs` processes (forked
    workers, the longest job first, the prerequisites shared by several jobs computed
    once: :func:`_in_parallel`); the sections come back in the report's order, the same
    content as one after the other. ``progress(title)`` is called as each job ends,
    ``progress.note(text)``, where the progress object has it, at the start and as the
    grid points and studies inside a job end. ``render(sections)``, if given, is called
    on each job's sections where they were computed (the report renders its figures
    there, on every core).
    """
    # report_parts(data) stays callable with one argument (the tests replace it)
    parts = report_parts(data, artifacts) if artifacts else report_parts(data)
    jobs_n = report_jobs()
    note = getattr(progress, "note", None)
    jobs = _expand(parts, quick)
    procs = min(jobs_n, len(jobs))
    if note:
        note(f"computing {len(parts)} parts ({', '.join(p[1] for p in parts)}) as "
             f"{len(jobs)} jobs on {procs} process{'es' if procs > 1 else ''}")
    if procs > 1:
        # one BLAS thread per process (inherited by the workers), as it was afterwards
        before = _blas_thread_counts()
        _blas_thread_counts(1)
        try:
            return _in_parallel(parts, jobs, jobs_n, progress, render)
        finally:
            _restore_blas_threads(before)
    local = _Progress(progress)
    return _assemble(parts, jobs, {k: _here(j, local, render) for k, j in enumerate(jobs)})
