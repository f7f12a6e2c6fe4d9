"""What ``turboctl report`` contains: an ordered list of parts, each computing sections.

Each part is ``(key, title, fn)`` with ``fn(quick) -> list[Section]``; the command runs
them in order with a progress bar and renders the result. A part that cannot run on the
plants present is reported as a failed check naming the error, never skipped silently.
"""

from __future__ import annotations

from collections.abc import Callable

import plants
from design.artifacts import load_artifact
from design.errors import DesignError

from .compare import compare_data
from .engine_closed_loop import engine_sections
from .engine_transients import transient_sections
from .estimation import fit_data
from .loop_validation import loop_sections, validated_loops
from .results import FigureSpec, Section, Table, check_le, guarded
from .seed import seed_sections

__all__ = ["report_parts", "build_sections", "load_loop_artifacts", "report_jobs"]


def _seed_part(quick: bool) -> list[Section]:
    seed = seed_sections(quick)
    return [Section("seed", "Seed reproduction", "The toolbox's counterparts of the seed "
                    "paper's figures, each with its claim checked.", subsections=seed)]


def _engine_part(quick: bool) -> list[Section]:
    return [Section("engine", "Engine studies in closed loop", "The nonlinear engine under "
                    "its governor and TIT / HP-speed limiters (FCU loop as a lag, vanes on "
                    "their schedules): load acceptance, limiter engagement, and the effect "
                    "of fuel flow and of air flow (IGV, PTS) on the dynamic performance.",
                    subsections=engine_sections(quick))]


def _transient_part(quick: bool) -> list[Section]:
    return [Section("transients", "Engine transients on the coupled plant", "The coupled "
                    "turboshaft (engine + FCU + IGV and PTS EHSAs) under the sampled ECU "
                    "running the designed position loops and the governor/limiter "
                    "selection: idle -> maximum acceleration, maximum -> idle deceleration, "
                    "full load dump, load acceptance 50 -> 100 %, at the cold, standard, hot "
                    "and 3000 m days (--quick: the load acceptance at ISA).",
                    subsections=transient_sections(quick))]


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


def _loops_part(quick: bool, artifacts: dict | None = None) -> list[Section]:
    return loop_sections(quick, artifacts=artifacts)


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


def report_parts(data: dict | None = None, artifacts: dict | None = None
                 ) -> list[tuple[str, str, Callable[[bool], list[Section]]]]:
    """The report's parts, in order; ``data`` = ``{"plant", "files", "free"}`` adds the
    measured-data part; ``artifacts`` (:func:`load_loop_artifacts`) replace the shipped
    designs and schedules in the loop sections."""
    parts = [("loops", "position loops",
              lambda quick: _loops_part(quick, artifacts)),
             ("engine", "engine studies", _engine_part),
             ("transients", "engine transients", _transient_part),
             ("seed", "seed reproduction", _seed_part)]
    if data and data.get("files"):
        parts.append(("data", "measured data", lambda quick: [data_section(
            data.get("plant", "igv"), list(data["files"]), data.get("free"))]))
    return parts


#: the parts in the order they are handed to the workers: the longest first, so that the
#: two cores finish together (measured: the transients, then the loops)
_LONGEST_FIRST = ("transients", "loops", "engine", "seed", "data")
#: the parts of a forked run, set before the workers fork (they inherit it)
_FORKED: dict = {}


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


def _run_forked(index: int) -> bytes:
    """One part in a worker (forked: the part's function is inherited, not pickled),
    its sections returned pickled by value (figures draw with closures)."""
    import cloudpickle

    key, title, fn = _FORKED["parts"][index]
    return cloudpickle.dumps(guarded(key, title, lambda: fn(_FORKED["quick"])))


def _in_parallel(parts, quick: bool, jobs: int, progress) -> dict:
    """Every part on ``jobs`` forked workers, the longest first; ``{index: sections}``.
    A part whose worker fails (a crash, sections that do not pickle) runs again here, so
    the report's content never depends on the way it was computed."""
    import multiprocessing as mp
    import pickle
    from concurrent.futures import ProcessPoolExecutor, as_completed

    _FORKED.update(parts=parts, quick=quick)
    order = sorted(range(len(parts)), key=lambda i: (
        _LONGEST_FIRST.index(parts[i][0]) if parts[i][0] in _LONGEST_FIRST else 99, i))
    done: dict = {}
    pool = ProcessPoolExecutor(max_workers=min(jobs, len(parts)),
                               mp_context=mp.get_context("fork"))
    try:
        futures = {pool.submit(_run_forked, i): i for i in order}
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                done[i] = pickle.loads(fut.result())
            except Exception:  # the worker died or its result did not pickle: run it here
                key, title, fn = parts[i]
                done[i] = guarded(key, title, lambda fn=fn: fn(quick))
            if progress:
                progress(parts[i][1])
    finally:
        pool.shutdown(wait=False, cancel_futures=True)
        _FORKED.clear()
    return done


def build_sections(quick: bool = False, progress=None, data: dict | None = None,
                   artifacts: dict | None = None) -> list[Section]:
    """Run every part; a part that raises becomes a section with one failed check.

    The parts run on :func:`report_jobs` processes (forked workers, the longest part
    first; the sections come back in the report's order, the same content as one after
    the other). ``progress(title)`` is called as each part ends; ``progress.note(text)``,
    where the progress object has it, at the start.
    """
    sections: list[Section] = []
    # report_parts(data) stays callable with one argument (the tests replace it)
    parts = report_parts(data, artifacts) if artifacts else report_parts(data)
    jobs = report_jobs()
    note = getattr(progress, "note", None)
    if note:
        note(f"computing {len(parts)} parts ({', '.join(p[1] for p in parts)}) on "
             f"{min(jobs, len(parts))} process{'es' if min(jobs, len(parts)) > 1 else ''}")
    if jobs > 1 and len(parts) > 1:
        done = _in_parallel(parts, quick, jobs, progress)
        for i in range(len(parts)):
            sections.extend(done[i])
        return sections
    for key, title, fn in parts:
        sections.extend(guarded(key, title, lambda fn=fn: fn(quick)))
        if progress:
            progress(title)
    return sections
