"""Model sets: trim and linearize over a grid of scheduling variables.

A scheduling variable is a state or an input (held at the grid value through ``fix``), an
output (constrained), or a parameter (the plant rebuilt with ``plant.with_params``).
A name that is both (the EHSA's ``supply_pressure`` is an input and a parameter) is taken
as the signal; prefix ``param:`` to mean the parameter. The sweep is a continuation: each
point starts from its neighbour's solution, so it is fast and follows one branch.
"""

from __future__ import annotations

import itertools
import sys
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from plants.errors import ArgumentTypeError, SignalError

from .arguments import (
    LINEARIZE_OPTIONS,
    TRIM_OPTIONS,
    check_plant,
    flag,
    name_list,
    name_mapping,
    number_list,
    option_keys,
)
from .errors import DegeneratePointError, LinearizationError, TrimError, TrimSpecificationError
from .linear import linearize
from .operating_point import OperatingPoint
from .trim import trim

__all__ = ["ModelSet", "model_set", "text_progress"]


@dataclass(frozen=True)
class ModelSet:
    """Linear models over a grid.

    Attributes
    ----------
    plant : str
    names : tuple of str
        Scheduling variables, in grid order.
    axes : tuple of ndarray
        Grid values of each variable (SI).
    models : list of control.StateSpace
        Row-major over the grid (the last variable varies fastest).
    points : list of dict
        Scheduling values of each model (``name -> value``).
    operating_points : list of OperatingPoint
    """

    plant: str
    names: tuple[str, ...]
    axes: tuple[np.ndarray, ...]
    models: list
    points: list[dict]
    operating_points: list[OperatingPoint]

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a) for a in self.axes)

    def __len__(self) -> int:
        return len(self.models)

    def __iter__(self):
        return iter(zip(self.points, self.models, self.operating_points))

    def __getitem__(self, index):
        """A model by flat index or by grid index tuple."""
        if isinstance(index, tuple):
            index = int(np.ravel_multi_index(index, self.shape))
        return self.models[index]

    def values(self, name: str) -> np.ndarray:
        """The scheduling values of ``name`` at every model (flat order)."""
        if name not in self.names:
            raise SignalError(f"model set has no scheduling variable {name!r}; "
                              f"variables: {', '.join(self.names)}")
        return np.array([p[name] for p in self.points])

    def array(self, attr: str = "A") -> np.ndarray:
        """Stacked matrices (``"A"``, ``"B"``, ``"C"``, ``"D"``) with the grid's shape in
        front (needs every model of one order)."""
        mats = [np.asarray(getattr(m, attr)) for m in self.models]
        return np.array(mats).reshape(self.shape + mats[0].shape)


def _classify(plant, name: str) -> tuple[str, str]:
    if name.startswith("param:"):
        return "param", name[len("param:"):]
    if name in plant.state_names or name in plant.input_names or name in plant.output_names:
        return "signal", name
    return "param", name  # plant.with_params names an unknown key


def model_set(plant, grid: Mapping[str, Iterable[float]], *, fix: Mapping | None = None,
              free: Iterable[str] | None = None, inputs: Iterable[str] | None = None,
              outputs: Iterable[str] | None = None,
              progress: Callable[[int, int, dict], None] | None = None, hold: bool = False,
              linearize_options: Mapping | None = None, jobs: int | None = None,
              scheduler: str | None = None, **trim_options) -> ModelSet:
    """Trim and linearize ``plant`` at every point of ``grid``.

    Parameters
    ----------
    plant : plants.model.Plant
    grid : mapping
        ``name -> values`` (SI), e.g. ``{"supply_pressure": [1.5e6, 3.7e6],
        "piston_position": [0.006, 0.03, 0.054]}``.
    fix, free : optional
        Further trim specification (as :func:`linearize.trim`), e.g. ``free=["current"]``
        for an EHSA held at each stroke.
    inputs, outputs : optional
        Channels of the linear models.
    progress : callable, optional
        ``progress(done, total, point)`` after each point (see :func:`text_progress`).
    hold : bool
        Hold the plant's held states (see :func:`linearize.trim`).
    linearize_options : mapping, optional
        Passed to :func:`linearize.linearize` (``remove_states``, ``reduce``...).
    jobs : int, optional
        Run on :func:`linearize.executor.run_samples` with this many local workers, in
        fixed chunks of :data:`CHUNK_POINTS` points (each a continuation from a cold
        start), so the models are the same for any ``jobs``. ``None`` (and no
        ``scheduler``): one continuation over the whole grid in this process.
    scheduler : str, optional
        A Dask scheduler address: the chunks run on that cluster.
    **trim_options
        Passed to :func:`linearize.trim` (``bounds``, ``guess``, ``tolerance``...).

    Returns
    -------
    ModelSet

    Raises
    ------
    TrimError
        With the grid point that failed.
    """
    check_plant(plant)
    grid = name_mapping("model_set: grid", grid)
    if not grid:
        raise SignalError("model_set: the grid is empty")
    names = tuple(grid)
    kinds = [_classify(plant, n) for n in names]
    axes = tuple(number_list(f"model_set: grid values of {n!r}", grid[n]) for n in names)
    fix = name_mapping("model_set: fix", fix)
    free = name_list("model_set: free", free)
    hold = flag("model_set: hold", hold)
    if progress is not None and not callable(progress):
        raise ArgumentTypeError(f"model_set: progress must be a callable "
                                f"progress(done, total, point), not {type(progress).__name__}")
    for kind, name in kinds:
        if kind == "signal" and name in free:
            raise TrimSpecificationError(f"model_set: {name} is both swept (in the grid) "
                                         f"and free")
        if kind == "signal" and name in fix:
            raise TrimSpecificationError(f"model_set: {name} is both swept (in the grid) "
                                         f"and fixed")
    trim_options = option_keys("model_set: trim options", trim_options, TRIM_OPTIONS)
    linearize_options = option_keys("model_set: linearize_options", linearize_options,
                                    LINEARIZE_OPTIONS)
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, (int, np.integer))
                             or not 1 <= jobs <= MAX_JOBS):
        raise ArgumentTypeError(f"model_set: jobs must be a whole number from 1 to "
                                f"{MAX_JOBS}, not {jobs!r}"[:200])
    combos = [tuple(map(float, c)) for c in itertools.product(*axes)]
    spec = _PointSpec(names, tuple(kinds), dict(fix or {}), tuple(free or ()), hold,
                      dict(trim_options), dict(linearize_options or {}),
                      inputs, outputs)
    if jobs is None and scheduler is None:
        solved = _solve_chain(plant, spec, combos, progress, len(combos))
    else:
        solved = _solve_parallel(plant, spec, combos, progress, jobs, scheduler)
    points = [dict(zip(names, c)) for c in combos]
    ops = [op for op, _model in solved]
    models = [model for _op, model in solved]
    return ModelSet(plant.name, names, axes, models, points, ops)


#: the most local workers a model set starts
MAX_JOBS = 256

#: points per chunk of a parallel model set: a fixed size (not a function of the worker
#: count), so the continuation inside each chunk, and so every result, is the same
#: whatever the number of workers or the backend
CHUNK_POINTS = 16


@dataclass(frozen=True)
class _PointSpec:
    """What every point of one model set shares (picklable, for the workers)."""

    names: tuple
    kinds: tuple
    fix: dict
    free: tuple
    hold: bool
    trim_options: dict
    linearize_options: dict
    inputs: object
    outputs: object


def _solve_chain(plant, spec: _PointSpec, combos, progress=None, total: int = 0,
                 offset: int = 0) -> list:
    """Trim and linearize ``combos`` in order, each point started from its neighbour's
    solution (a continuation); ``[(op, model), ...]``. A failure raises, naming the
    point."""
    solved, previous, plants_by_params = [], {}, {}
    last = None
    for done, combo in enumerate(combos, start=offset + 1):
        point = dict(zip(spec.names, combo))
        overrides = {k[1]: v for k, v in zip(spec.kinds, combo) if k[0] == "param"}
        key = tuple(sorted(overrides.items()))
        pl = plants_by_params.get(key)
        if pl is None:
            try:
                pl = plant.with_params(overrides) if overrides else plant
            except ValueError as exc:
                names = spec.names
                raise SignalError(f"model_set: {names[0] if len(names) == 1 else 'grid'} "
                                  f"is not a state, input or output of {plant.name!r}, and "
                                  f"as a parameter: {exc}") from None
            plants_by_params = {key: pl}  # keep only the current one (and its caches)
        fixed = dict(spec.fix)
        fixed.update({k[1]: v for k, v in zip(spec.kinds, combo) if k[0] == "signal"})
        # continuation: start from the nearest solved point (same plant if possible)
        start = previous.get(key) or last
        try:
            op = trim(pl, fix=fixed, free=list(spec.free), hold=spec.hold, initial=start,
                      **spec.trim_options)
        except TrimError as exc:
            if start is None or isinstance(exc, (DegeneratePointError,
                                                 TrimSpecificationError)):
                raise type(exc)(f"model_set at {_fmt(point)}: {exc}") from None
            try:
                op = trim(pl, fix=fixed, free=list(spec.free), hold=spec.hold,
                          **spec.trim_options)
            except TrimError as exc2:
                raise TrimError(f"model_set at {_fmt(point)}: {exc2}") from None
        previous[key] = last = op
        try:
            model = linearize(pl, op, inputs=spec.inputs, outputs=spec.outputs,
                              **spec.linearize_options)
        except LinearizationError as exc:
            raise LinearizationError(f"model_set at {_fmt(point)}: {exc}") from None
        solved.append((op, model))
        if progress is not None:
            progress(done, total, point)
    return solved


#: the errors a chunk may end with, carried back from a worker by name
_CHUNK_ERRORS = {cls.__name__: cls for cls in (
    TrimError, DegeneratePointError, TrimSpecificationError, LinearizationError,
    SignalError)}

_WORKER_PLANTS: dict = {}  # (plant name, parameters) -> plant, one per worker process


class _ChunkTask:
    """``task(i)``: chunk ``i`` of a model set, in any process (a worker rebuilds the
    plant from its registry name and parameter set; this process uses the plant given)."""

    def __init__(self, plant, spec: _PointSpec, chunks: list):
        self.plant = plant
        self.plant_key = (plant.name, plant.params)
        self.spec = spec
        self.chunks = chunks

    def __getstate__(self):
        state = dict(self.__dict__)
        state["plant"] = None  # CasADi graphs do not travel; the worker rebuilds it
        return state

    def _plant(self):
        if self.plant is not None:
            return self.plant
        key = self.plant_key
        found = next((p for k, p in _WORKER_PLANTS.items() if k == key), None)
        if found is None:
            from plants.registry import load

            found = load(key[0], key[1])
            _WORKER_PLANTS.clear()
            _WORKER_PLANTS[key] = found
        return found

    def __call__(self, index: int) -> dict:
        try:
            solved = _solve_chain(self._plant(), self.spec, self.chunks[index])
        except tuple(_CHUNK_ERRORS.values()) as exc:
            return {"error": type(exc).__name__, "message": str(exc)}
        return {"solved": solved}


def _rebuildable(plant) -> bool:
    """Whether a worker can rebuild ``plant`` (a registry plant with its parameter set)."""
    from plants.registry import available, default_parameters

    try:
        return (plant.name in available()
                and type(plant.params) is type(default_parameters(plant.name)))
    except Exception:  # any plant the registry cannot name runs in this process
        return False


def _solve_parallel(plant, spec: _PointSpec, combos, progress, jobs, scheduler) -> list:
    """The model set in fixed chunks of :data:`CHUNK_POINTS` on
    :func:`linearize.executor.run_samples` (local cores or a Dask cluster); each chunk is
    a continuation from a cold start, so the result does not depend on the workers."""
    from .executor import run_samples

    chunks = [combos[k:k + CHUNK_POINTS] for k in range(0, len(combos), CHUNK_POINTS)]
    if len(chunks) == 1 or not _rebuildable(plant):
        jobs, scheduler = 1, None
    task = _ChunkTask(plant, spec, chunks)
    ends = np.cumsum([len(c) for c in chunks])

    def report(done, total, failed, elapsed, fresh):
        if progress is not None and done:
            progress(int(ends[done - 1]), len(combos), dict(zip(spec.names,
                                                               chunks[done - 1][-1])))

    outcomes = run_samples(task, len(chunks), jobs=jobs, scheduler=scheduler, batch=1,
                           progress=report if progress is not None else None)
    solved = []
    for outcome in outcomes:
        result = outcome.result
        if result is None:  # an unexpected failure in a worker, named as it came
            raise TrimError(f"model_set: chunk {outcome.index + 1} of {len(chunks)} "
                            f"failed: {outcome.reason}")
        if "error" in result:
            raise _CHUNK_ERRORS[result["error"]](result["message"])
        solved.extend(result["solved"])
    return solved


def _fmt(point: dict) -> str:
    return ", ".join(f"{k}={v:.6g}" for k, v in point.items())


def text_progress(stream=None, width: int = 30, label: str = "model set"):
    """A ``progress(done, total, point)`` callback drawing a plain text bar.

    On a terminal the bar is redrawn in place; ``callback.clear()`` erases an unfinished
    bar, so that an error printed after a failed point stands on its own line.
    """
    out = stream or sys.stderr
    state = {"open": False}

    def callback(done: int, total: int, point: dict) -> None:
        filled = int(width * done / max(total, 1))
        tty = hasattr(out, "isatty") and out.isatty()
        text = f"{label} [{'#' * filled}{'-' * (width - filled)}] {done}/{total} {_fmt(point)}"
        out.write(("\r" + text.ljust(100)) if tty else text + "\n")
        state["open"] = tty and done < total
        if tty and done == total:
            out.write("\n")
        out.flush()

    def clear() -> None:
        if state["open"]:
            out.write("\r" + " " * 100 + "\r")
            out.flush()
            state["open"] = False

    callback.clear = clear
    return callback
