"""Robustness Monte Carlo: per-sample cost per loop, parallel efficiency, 1000 IGV samples.

Run by hand (never by the tests): ``python bench/bench_robust.py [--samples 1000]``.
Prints, measured in this run on this machine (a shared machine inflates every figure):

- the same samples on the rebuild path and on the same-graph path
  (``Plant.with_params`` / ``Plant.with_values``), paired per sample: the cost of each
  and their ratio;
- per loop (igv, pts, fcu with the nonlinear step; the governor with its step on the
  sampled closed-loop engine): the seconds per
  sample on one worker, the overall yield with its 95 % interval, the worst sample's
  disk margin and the worst case over the uncertainty box;
- the parallel efficiency: the same IGV samples on one and on two workers (target
  >= 1.7x), after each pool's warm-up, alternated (paired);
- ``--samples`` IGV samples with the nonlinear step on every core (target < 60 s for
  1000 on 2 cores).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from linearize.executor import default_jobs, run_samples  # noqa: E402
from validation.robust import (  # noqa: E402
    SampleTask,
    _evaluator,
    robust_context,
    robust_run,
)


def per_loop(loop: str, n: int, budget: int) -> None:
    ctx = robust_context(loop, seed=0)
    t0 = time.perf_counter()
    run_samples(SampleTask(ctx), 1, jobs=1)  # warm-up: plant, schedule, compiled paths
    t1 = time.perf_counter()
    result = robust_run(ctx, n, jobs=1, worst_budget=budget, sensitivities=False)
    t2 = time.perf_counter()
    y = result.yields["overall"]
    worst = result.worst_sample("disk_margin")
    wc = result.worst_case or {}
    print(f"{loop:9s} warm-up {t1 - t0:5.1f} s; {n} samples + worst case {t2 - t1:6.1f} s; "
          f"yield {100 * y['yield']:.1f} % (95 % CI {100 * y['interval'][0]:.1f}.."
          f"{100 * y['interval'][1]:.1f}), failed {y['failed_samples']}; worst sample "
          f"#{worst.index if worst else '-'} DM "
          f"{worst.result['metrics']['disk_margin'] if worst else float('nan'):.3f}; worst "
          f"case DM {wc.get('value', float('nan')):.3f} ({wc.get('evaluations', 0)} evals, "
          f"nonlinear check {'passed' if wc.get('passed') else 'failed'})", flush=True)
    t3, c3 = time.perf_counter(), time.process_time()
    run_samples(SampleTask(ctx), range(100, 100 + n), jobs=1)
    print(f"{loop:9s} {1e3 * (time.perf_counter() - t3) / n:.0f} ms per sample wall, "
          f"{1e3 * (time.process_time() - c3) / n:.0f} ms CPU (one worker; {_load()})",
          flush=True)


def _load() -> str:
    try:
        return "load average " + " ".join(f"{v:.1f}" for v in os.getloadavg()) + \
            f" on {os.cpu_count()} cores"
    except OSError:  # pragma: no cover - not Unix
        return "load average unknown"


def same_graph(loop: str, n: int) -> None:
    """The same samples on the rebuild path (``Plant.with_params``: the CasADi graph
    built again per sample) and on the same-graph path (``Plant.with_values``), one
    after the other per sample, in this process: wall and CPU time per sample, paired
    (a shared machine slows both alike), and the largest difference of the metrics."""
    ctx = robust_context(loop, seed=5)
    ev = _evaluator(ctx)
    ev.evaluate(ev.uncertainty.sample(5, 10**6))  # warm-up: compiled libraries, template
    wall = {"rebuild": 0.0, "same graph": 0.0}
    cpu = dict(wall)
    worst = 0.0
    for i in range(n):
        values = ev.uncertainty.sample(ctx.seed, i)
        out = {}
        for path in wall:
            if path == "rebuild":
                ev.plant.with_values = ev.plant.with_params  # the old path, same plant
            t, c = time.perf_counter(), time.process_time()
            try:
                out[path] = ev.evaluate(values)["metrics"]
            finally:
                wall[path] += time.perf_counter() - t
                cpu[path] += time.process_time() - c
                ev.plant.__dict__.pop("with_values", None)
        worst = max([worst] + [abs(out["rebuild"][k] - v) for k, v in out["same graph"].items()
                               if v != out["rebuild"][k] and math.isfinite(v)])
    print(f"{loop:9s} per sample, paired over {n}: rebuild {1e3 * wall['rebuild'] / n:.0f} ms "
          f"wall / {1e3 * cpu['rebuild'] / n:.0f} ms CPU, same graph "
          f"{1e3 * wall['same graph'] / n:.0f} ms / {1e3 * cpu['same graph'] / n:.0f} ms: "
          f"{wall['rebuild'] / wall['same graph']:.2f}x (CPU "
          f"{cpu['rebuild'] / cpu['same graph']:.2f}x); largest metric difference {worst:.3g}"
          f" ({_load()})", flush=True)


def efficiency(n: int, rounds: int = 2) -> None:
    """One and two workers on the same ``n`` IGV samples, alternated ``rounds`` times
    (paired: the machine's other load falls on both), each pool warmed first."""
    ctx = robust_context("igv", seed=1)
    times = {1: [], 2: []}
    for _ in range(rounds):
        for jobs in (1, 2):
            run_samples(SampleTask(ctx), range(10**6, 10**6 + 2 * jobs), jobs=jobs, batch=1)
            t = time.perf_counter()
            run_samples(SampleTask(ctx), n, jobs=jobs)
            times[jobs].append(time.perf_counter() - t)
    t1, t2 = sum(times[1]), sum(times[2])
    print(f"parallel: {n} IGV samples x {rounds}: {t1 / rounds:.1f} s on 1 worker, "
          f"{t2 / rounds:.1f} s on 2: {t1 / t2:.2f}x (target >= 1.7x; rounds "
          f"{', '.join(f'{a / b:.2f}x' for a, b in zip(times[1], times[2]))}; {_load()})",
          flush=True)


class TimedTask(SampleTask):
    """A sample task that also returns the CPU time its worker spent on the sample
    (the bench's only: what the run costs whatever else the machine runs)."""

    def __call__(self, index: int) -> dict:
        c = time.process_time()
        out = dict(super().__call__(index))
        out["cpu_s"] = time.process_time() - c
        return out


def thousand(n: int) -> None:
    ctx = robust_context("igv", seed=2)
    jobs = default_jobs()
    t = time.perf_counter()
    out = run_samples(TimedTask(ctx), n, jobs=jobs)
    dt = time.perf_counter() - t
    cpu = sum(o.result["cpu_s"] for o in out if o.ok)
    print(f"{n} IGV samples with the nonlinear step on {jobs} cores: {dt:.1f} s "
          f"(pool start included; target < 60 s for 1000 on 2 cores); "
          f"{sum(not o.ok for o in out)} failed; the workers' CPU in the samples {cpu:.1f} s "
          f"({1e3 * cpu / n:.0f} ms a sample: {cpu / jobs:.1f} s on {jobs} idle cores) "
          f"({_load()})", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--per-loop", type=int, default=20)
    ap.add_argument("--efficiency", type=int, default=200)
    ap.add_argument("--same-graph", type=int, default=20,
                    help="samples of the paired rebuild / same-graph comparison (0 skips)")
    ap.add_argument("--budget", type=int, default=100)
    ap.add_argument("--loops", default="igv,pts,fcu,governor",
                    help="comma-separated loops of the per-loop part ('' skips it)")
    a = ap.parse_args()
    for loop in [x for x in a.loops.split(",") if x]:
        per_loop(loop, a.per_loop if loop != "governor" else max(3, a.per_loop // 4),
                 a.budget if loop != "governor" else max(10, a.budget // 4))
    if a.same_graph:
        for loop in ("igv", "fcu"):
            same_graph(loop, a.same_graph)
    if a.efficiency:
        efficiency(a.efficiency)
    if a.samples:
        thousand(a.samples)


if __name__ == "__main__":
    main()
