"""Robustness Monte Carlo: per-sample cost per loop, parallel efficiency, 1000 IGV samples.

Run by hand (never by the tests): ``python bench/bench_robust.py [--samples 1000]``.
Prints, measured in this run on this machine (a shared machine inflates every figure):

- per loop (igv, pts, fcu with the nonlinear step; governor linear): the seconds per
  sample on one worker, the overall yield with its 95 % interval, the worst sample's
  disk margin and the worst case over the uncertainty box;
- the parallel efficiency: the same IGV samples on one and on two workers (target
  >= 1.7x), after each pool's warm-up;
- ``--samples`` IGV samples with the nonlinear step on every core (target < 60 s for
  1000 on 2 cores).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from linearize.executor import default_jobs, run_samples  # noqa: E402
from validation.robust import SampleTask, robust_context, robust_run  # noqa: E402


def per_loop(loop: str, n: int, budget: int) -> None:
    ctx = robust_context(loop, seed=0, nonlinear=loop != "governor")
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
    t3 = time.perf_counter()
    run_samples(SampleTask(ctx), range(100, 100 + n), jobs=1)
    print(f"{loop:9s} {1e3 * (time.perf_counter() - t3) / n:.0f} ms per sample (one worker)",
          flush=True)


def efficiency(n: int) -> None:
    ctx = robust_context("igv", seed=1)
    times = {}
    for jobs in (1, 2):
        run_samples(SampleTask(ctx), range(10**6, 10**6 + 2 * jobs), jobs=jobs, batch=1)
        t = time.perf_counter()
        run_samples(SampleTask(ctx), n, jobs=jobs)
        times[jobs] = time.perf_counter() - t
    print(f"parallel: {n} IGV samples {times[1]:.1f} s on 1 worker, {times[2]:.1f} s on 2: "
          f"{times[1] / times[2]:.2f}x (target >= 1.7x)", flush=True)


def thousand(n: int) -> None:
    ctx = robust_context("igv", seed=2)
    t = time.perf_counter()
    out = run_samples(SampleTask(ctx), n, jobs=default_jobs())
    dt = time.perf_counter() - t
    print(f"{n} IGV samples with the nonlinear step on {default_jobs()} cores: {dt:.1f} s "
          f"(pool start included; target < 60 s for 1000 on 2 cores); "
          f"{sum(not o.ok for o in out)} failed", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--per-loop", type=int, default=20)
    ap.add_argument("--efficiency", type=int, default=60)
    ap.add_argument("--budget", type=int, default=100)
    ap.add_argument("--loops", default="igv,pts,fcu,governor",
                    help="comma-separated loops of the per-loop part ('' skips it)")
    a = ap.parse_args()
    for loop in [x for x in a.loops.split(",") if x]:
        per_loop(loop, a.per_loop if loop != "governor" else max(3, a.per_loop // 4),
                 a.budget if loop != "governor" else max(10, a.budget // 4))
    efficiency(a.efficiency)
    thousand(a.samples)


if __name__ == "__main__":
    main()
