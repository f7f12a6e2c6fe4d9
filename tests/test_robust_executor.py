"""linearize.executor: deterministic on any backend, failures counted, resumable cache."""

import functools
import json
import operator

import pytest

from linearize.executor import (
    SampleCache,
    SampleCacheError,
    SchedulerError,
    batch_size,
    resolve_scheduler,
    run_samples,
)


def test_failures_are_recorded_and_counted():
    # 1/i: index 0 raises ZeroDivisionError; the run goes on and records the reason
    # (in process here; the loky and Dask paths run the same _run_batch: test_robust.py)
    task = functools.partial(operator.truediv, 1.0)
    for batch in (1, 2):
        out = run_samples(task, 5, jobs=1, batch=batch)
        assert [o.index for o in out] == [0, 1, 2, 3, 4]
        assert [o.ok for o in out] == [False, True, True, True, True]
        assert out[0].reason.startswith("ZeroDivisionError")
        assert [o.result for o in out[1:]] == [1.0, 0.5, 1 / 3, 0.25]


class _Counting:
    """In-process task counting its calls; raises KeyboardInterrupt at ``stop``."""

    def __init__(self, stop=None):
        self.calls, self.stop = [], stop

    def __call__(self, i):
        if i == self.stop:
            raise KeyboardInterrupt
        self.calls.append(i)
        return {"square": i * i, "third": i / 3}


def test_interrupted_run_resumes_from_the_cache(tmp_path):
    cache = SampleCache(tmp_path / "samples.jsonl", "hash-a")
    first = _Counting(stop=4)
    with pytest.raises(KeyboardInterrupt):
        run_samples(first, 7, jobs=1, batch=1, cache=cache)
    assert first.calls == [0, 1, 2, 3]
    # a line cut short by the interruption is ignored (its sample runs again)
    with open(cache.path, "a") as fh:
        fh.write('{"index": 5, "resu')
    second = _Counting()
    out = run_samples(second, 7, jobs=1, batch=1, cache=cache)
    assert second.calls == [4, 5, 6]
    assert [o.result["square"] for o in out] == [i * i for i in range(7)]
    # the cached floats come back bitwise
    assert [o.result["third"] for o in out] == [i / 3 for i in range(7)]
    third = _Counting()
    run_samples(third, 7, jobs=1, cache=cache)
    assert third.calls == []


def test_cache_of_other_inputs_is_refused(tmp_path):
    path = tmp_path / "samples.jsonl"
    run_samples(_Counting(), 2, jobs=1, cache=SampleCache(path, "hash-a"))
    with pytest.raises(SampleCacheError, match="other inputs"):
        run_samples(_Counting(), 2, jobs=1, cache=SampleCache(path, "hash-b"))
    path.write_text(json.dumps({"format": "something else"}) + "\n")
    with pytest.raises(SampleCacheError, match="not a turboctl sample cache"):
        SampleCache(path, "hash-a").load()


def test_scheduler_address_checked_up_front(monkeypatch):
    monkeypatch.delenv("TURBOCTL_SCHEDULER", raising=False)
    assert resolve_scheduler(None) is None
    assert resolve_scheduler("tcp://10.0.0.1:8786") == "tcp://10.0.0.1:8786"
    monkeypatch.setenv("TURBOCTL_SCHEDULER", "tcp://head:8786")
    assert resolve_scheduler(None) == "tcp://head:8786"
    monkeypatch.setenv("TURBOCTL_SCHEDULER", "head 8786")
    with pytest.raises(SchedulerError, match="TURBOCTL_SCHEDULER"):
        resolve_scheduler(None)
    with pytest.raises(SchedulerError, match="--scheduler"):
        resolve_scheduler("http//x")


def test_batches_keep_every_worker_busy():
    assert batch_size(1000, 2) == 16
    assert batch_size(100, 2) == 2
    assert batch_size(5, 4) == 1
    assert batch_size(10**6, 2) == 16
