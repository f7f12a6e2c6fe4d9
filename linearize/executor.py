"""A deterministic executor for many independent samples: all local cores or a cluster.

:func:`run_samples` evaluates ``task(index)`` for every index of a run:

- **Backends.** ``jobs=1``: in this process. Otherwise joblib's ``loky`` process pool on
  ``jobs`` workers (default: every core), or, when a Dask scheduler is named
  (``scheduler="tcp://host:8786"`` or the ``TURBOCTL_SCHEDULER`` environment variable),
  that cluster's workers (``dask.distributed`` is imported only then).
- **Deterministic.** A task must depend on its index only (a sample's random numbers are
  drawn from a generator seeded by ``(seed, index)``: :func:`plants.uncertainty.
  sample_unit`), and every worker runs its linear algebra on one BLAS thread (loky's
  ``inner_max_num_threads=1``; Dask's nannies set the same variables), so the results are
  bitwise the same whatever the backend, the worker count and the order of completion.
- **Batches.** Indices go to the workers in batches sized so that the per-task overhead
  (pickling, a round trip: about a millisecond) stays small against the samples
  (:func:`batch_size`).
- **Failures.** A sample whose task raises is recorded with its reason (``"TrimError:
  ..."``) and counted; it never stops the run.
- **Cache and resume.** With ``cache`` (a :class:`SampleCache`), every finished batch is
  appended to a JSON-lines file; a rerun with the same inputs' hash evaluates only the
  samples not in it, and a file written for other inputs is refused.
- **Progress.** ``progress(done, total, failed, elapsed)`` after every batch;
  :class:`StderrProgress` prints the count, the rate and the remaining time on stderr.
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from plants.errors import TurboctlError

__all__ = ["SampleOutcome", "SampleCache", "SampleCacheError", "SchedulerError",
           "StderrProgress", "run_samples", "batch_size", "default_jobs",
           "resolve_scheduler", "SCHEDULER_VARIABLE"]

#: the environment variable naming a Dask scheduler when ``--scheduler`` is not given
SCHEDULER_VARIABLE = "TURBOCTL_SCHEDULER"
_CACHE_FORMAT = "turboctl-samples/1"
_ADDRESS = re.compile(r"^(tcp|tls|inproc|ucx|ws|wss)://[^\s/]+(:\d{1,5})?/?$")


class SampleCacheError(TurboctlError, ValueError):
    """A sample cache that belongs to other inputs, or cannot be read or written."""


class SchedulerError(TurboctlError, ValueError):
    """A Dask scheduler address that is malformed or cannot be reached."""


@dataclass(frozen=True)
class SampleOutcome:
    """One sample: its index, the task's result (a JSON-able dict) or the reason it
    failed."""

    index: int
    result: dict | None
    reason: str | None = None

    @property
    def ok(self) -> bool:
        return self.reason is None

    def to_dict(self) -> dict:
        return {"index": self.index, "result": self.result, "reason": self.reason}


def default_jobs() -> int:
    """Every core this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def batch_size(n: int, workers: int, per_worker: int = 32, largest: int = 16) -> int:
    """Indices per task: about ``per_worker`` batches for each worker, at most
    ``largest``, at least one. A task's overhead (pickling, a round trip) is about a
    millisecond and a sample tens of them, so small batches cost little, while the last
    batch is all that runs on one worker when the others are done: 16 samples of 60 ms
    leave at most a second of a 1,000-sample run to one core (at 64 a batch, four)."""
    return max(1, min(largest, math.ceil(n / max(1, workers * per_worker))))


def resolve_scheduler(address: str | None) -> str | None:
    """The Dask scheduler address to use: ``address``, else ``$TURBOCTL_SCHEDULER``,
    else None (local cores). A malformed address is a :class:`SchedulerError` (checked
    before anything is computed)."""
    text = address if address is not None else os.environ.get(SCHEDULER_VARIABLE) or None
    if text is None:
        return None
    text = text.strip()
    if not _ADDRESS.match(text):
        origin = "--scheduler" if address is not None else f"${SCHEDULER_VARIABLE}"
        raise SchedulerError(f"{origin} {text[:80]!r}: not a Dask scheduler address "
                             f"(e.g. tcp://HOST:8786)")
    return text


def _one_line(exc: BaseException) -> str:
    text = str(exc).replace("\n", " ").strip()
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _run_batch(task: Callable[[int], dict], indices: Sequence[int]) -> list[SampleOutcome]:
    """Run ``task`` on each index; an exception is that sample's recorded failure."""
    out = []
    for i in indices:
        try:
            result = task(int(i))
        except Exception as exc:  # any failure of one sample is data, not an abort
            out.append(SampleOutcome(int(i), None, _one_line(exc)))
        else:
            out.append(SampleOutcome(int(i), result, None))
    return out


class SampleCache:
    """Finished samples of a run as JSON lines in ``path``: a header with the inputs'
    hash, then one line per sample. A line cut short by an interruption is ignored (its
    sample runs again). JSON numbers round-trip exactly, so a resumed run's results
    are bitwise those of an uninterrupted one."""

    def __init__(self, path: str | os.PathLike, inputs_hash: str):
        self.path = Path(path)
        self.inputs_hash = inputs_hash

    def load(self) -> dict[int, SampleOutcome]:
        """The cached samples (empty for a new file). Refuses a cache of other inputs."""
        if not self.path.exists():
            return {}
        try:
            lines = self.path.read_text().splitlines()
        except (OSError, UnicodeDecodeError) as exc:
            raise SampleCacheError(f"{self.path}: cannot read the sample cache ({exc})") \
                from None
        try:
            header = json.loads(lines[0]) if lines else {}
        except ValueError:
            header = {}
        if header.get("format") != _CACHE_FORMAT:
            raise SampleCacheError(f"{self.path}: not a turboctl sample cache")
        if header.get("inputs") != self.inputs_hash:
            raise SampleCacheError(
                f"{self.path}: the cached samples were computed for other inputs (plant, "
                f"parameter or uncertainty file, design, seed or sample count differ); "
                f"give a new --out folder, or remove this one to start again")
        done: dict[int, SampleOutcome] = {}
        for line in lines[1:]:
            try:
                d = json.loads(line)
                done[int(d["index"])] = SampleOutcome(int(d["index"]), d["result"],
                                                      d["reason"])
            except (ValueError, KeyError, TypeError):
                continue  # the line an interruption cut short
        return done

    def append(self, outcomes: Iterable[SampleOutcome]) -> None:
        new = not self.path.exists()
        try:
            with open(self.path, "a+") as fh:
                fh.seek(0, os.SEEK_END)
                if fh.tell():  # after a line an interruption cut short: start a new one
                    fh.seek(fh.tell() - 1)
                    if fh.read(1) != "\n":
                        fh.write("\n")
                if new:
                    fh.write(json.dumps({"format": _CACHE_FORMAT,
                                         "inputs": self.inputs_hash}) + "\n")
                for o in outcomes:
                    fh.write(json.dumps(o.to_dict()) + "\n")
                fh.flush()
        except OSError as exc:
            raise SampleCacheError(f"{self.path}: cannot write the sample cache "
                                   f"({exc.strerror or exc})") from None


class StderrProgress:
    """``label: 120/1000 samples (2 failed), 41.3/s, 21 s left`` on stderr: rewritten in
    place on a terminal, one line about every 10 % otherwise (CI logs)."""

    def __init__(self, label: str = "samples", stream=None):
        self.label = label
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self._last = -1

    def __call__(self, done: int, total: int, failed: int, elapsed: float,
                 fresh: int | None = None) -> None:
        fresh = done if fresh is None else fresh
        rate = fresh / elapsed if elapsed > 0 else 0.0
        left = (total - done) / rate if rate > 0 else math.inf
        text = (f"{self.label}: {done}/{total} samples"
                + (f" ({failed} failed)" if failed else "")
                + f", {rate:.1f}/s, " + (f"{left:.0f} s left" if math.isfinite(left) else "")
                ).rstrip(", ")
        if self.tty:
            self.stream.write("\r" + text.ljust(78) + ("\n" if done >= total else ""))
        else:
            decile = int(10 * done / max(total, 1))
            if decile == self._last and done < total:
                return
            self._last = decile
            self.stream.write(text + "\n")
        self.stream.flush()


def _local(task, batches, jobs):
    if jobs == 1:
        for b in batches:
            yield _run_batch(task, b)
        return
    from joblib import Parallel, delayed, parallel_config

    # one BLAS thread per worker: bitwise-reproducible linear algebra, no oversubscription
    with parallel_config(backend="loky", n_jobs=jobs, inner_max_num_threads=1):
        # our batches are the tasks: joblib's own grouping of tasks stays off
        yield from Parallel(return_as="generator_unordered", batch_size=1)(
            delayed(_run_batch)(task, b) for b in batches)


def _dask(task, batches, address):
    try:
        from dask.distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - the test extra installs it
        raise SchedulerError(f"a scheduler was named ({address}) but dask.distributed is "
                             f"not installed: pip install 'dask[distributed]'") from exc
    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(f"cannot reach the Dask scheduler at {address} ({exc})") from None
    try:
        remote = client.scatter(task, broadcast=True)
        futures = [client.submit(_run_batch, remote, list(b), pure=False) for b in batches]
        for fut in as_completed(futures):
            yield fut.result()
    finally:
        client.close()


def run_samples(task: Callable[[int], dict], indices: int | Sequence[int], *,
                jobs: int | None = None, scheduler: str | None = None,
                batch: int | None = None, cache: SampleCache | None = None,
                progress: Callable | None = None) -> list[SampleOutcome]:
    """Evaluate ``task(i)`` for every index (``indices``: a count ``n`` for ``0..n-1``).

    Parameters
    ----------
    task : callable
        ``task(index) -> dict`` (JSON-able values); picklable (a module-level function
        or an instance of a module-level class) for the process and cluster backends.
    jobs : int, optional
        Local workers (default :func:`default_jobs`); 1 runs in this process.
    scheduler : str, optional
        A Dask scheduler address (already checked by :func:`resolve_scheduler`).
    batch : int, optional
        Indices per task (default :func:`batch_size`).
    cache : SampleCache, optional
        Where finished samples are kept; those already there are not run again.
    progress : callable, optional
        ``progress(done, total, failed, elapsed, fresh)``.

    Returns
    -------
    list of SampleOutcome
        Sorted by index, one per index.
    """
    wanted = list(range(indices)) if isinstance(indices, int) else [int(i) for i in indices]
    done = cache.load() if cache is not None else {}
    done = {i: o for i, o in done.items() if i in set(wanted)}
    todo = [i for i in wanted if i not in done]
    workers = 1 if scheduler is None and jobs == 1 else (jobs or default_jobs())
    size = batch or batch_size(len(todo), workers)
    batches = [todo[k:k + size] for k in range(0, len(todo), size)]
    start = time.perf_counter()
    failed = sum(not o.ok for o in done.values())
    cached = len(done)
    if progress and not todo:
        progress(len(done), len(wanted), failed, 0.0, 0)
    stream = _dask(task, batches, scheduler) if scheduler else _local(task, batches, workers)
    for outcomes in stream:
        if cache is not None:
            cache.append(outcomes)
        for o in outcomes:
            done[o.index] = o
            failed += not o.ok
        if progress:
            progress(len(done), len(wanted), failed, time.perf_counter() - start,
                     len(done) - cached)
    return [done[i] for i in wanted]
