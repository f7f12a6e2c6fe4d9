"""Benchmark: how cost grows with work (issue 16, deliverable 6).

Series (each point the best of ``--repeat`` runs, warm: the plant built and its functions
compiled by a first run that is not counted):

- **simulate vs simulated duration**: the IGV EHSA, a current step 0.3 -> 0.1 A at 5 ms,
  output every 1 ms, durations 0.05 to 0.4 s (the output points grow with it);
- **simulate vs output points**: the same 0.2 s run with 101 to 6,001 output points;
- **modelset vs grid points**: ``linearize.model_set`` of the EHSA over supply pressure x
  piston position (current freed), 1 to 1,000 points;
- **report vs grid density** (``--with-report`` only: the full report is minutes of two
  cores): ``turboctl report --quick`` against the full grids, as two points.

A straight line ``time = fixed + slope x work`` is fitted to each series by least
squares; printed are the points, the slope (the constant per unit of work), the fixed
cost and the coefficient of determination R^2 (1: exactly linear).

Run: ``python bench/bench_scaling.py [--repeat N] [--with-report]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import plants  # noqa: E402
from linearize import model_set  # noqa: E402


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def line_fit(work, seconds) -> tuple[float, float, float]:
    """``(slope, fixed, R^2)`` of ``seconds = fixed + slope * work``."""
    x, y = np.asarray(work, dtype=float), np.asarray(seconds, dtype=float)
    A = np.column_stack([x, np.ones_like(x)])
    (slope, fixed), *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = y - (slope * x + fixed)
    total = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(resid @ resid) / total if total > 0 else 1.0
    return float(slope), float(fixed), r2


def step_run(plant, duration: float, points: int):
    t = np.linspace(0.0, duration, points)
    current = np.where(t < 0.005, 0.3, 0.1)
    return lambda: plant.simulate(t, inputs={"current": current})


def simulate_vs_duration(igv, repeat):
    rows = []
    for duration in (0.25, 0.5, 1.0, 2.0):
        points = int(round(duration / 1e-3)) + 1
        run = step_run(igv, duration, points)
        run()  # warm
        rows.append((duration, best(run, repeat), f"{points} points"))
    return "simulate (IGV) vs simulated duration", "s simulated", rows


def simulate_vs_points(igv, repeat):
    rows = []
    for points in (101, 501, 2001, 6001):
        run = step_run(igv, 0.2, points)
        run()
        rows.append((points, best(run, repeat), "0.2 s"))
    return "simulate (IGV, 0.2 s) vs output points", "output point", rows


def modelset_vs_points(igv, repeat):
    rows = []
    for npress, npos in ((1, 1), (2, 5), (10, 10), (20, 50)):
        grid = {"supply_pressure": list(np.linspace(15e5, 37e5, npress)),
                "piston_position": list(np.linspace(0.01, 0.05, npos))}
        model_set(igv, {k: v[:1] for k, v in grid.items()}, free=["current"])  # warm
        seconds = best(lambda grid=grid: model_set(igv, grid, free=["current"]),
                       max(1, repeat if npress * npos <= 100 else 1))
        rows.append((npress * npos, seconds, f"{npress} x {npos}"))
    return "modelset (IGV, trim + linearize) vs grid points", "grid point", rows


def report_vs_density():
    rows = []
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    for quick in (True, False):
        with tempfile.TemporaryDirectory(prefix="turboctl-bench-scaling-") as tmp:
            argv = [sys.executable, "-m", "turboctl", "report", "--allow-fail", "--out",
                    str(Path(tmp) / "report")] + (["--quick"] if quick else [])
            t0 = time.perf_counter()
            subprocess.run(argv, env=env, check=True, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
            seconds = time.perf_counter() - t0
        rows.append((1 if quick else 2, seconds, "--quick" if quick else "full grids"))
    return "turboctl report vs grid density (1 quick, 2 full)", "density step", rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per point (best)")
    ap.add_argument("--with-report", action="store_true",
                    help="also time the quick and the full report (minutes)")
    opts = ap.parse_args()
    igv = plants.load("igv")
    series = [simulate_vs_duration(igv, opts.repeat), simulate_vs_points(igv, opts.repeat),
              modelset_vs_points(igv, opts.repeat)]
    if opts.with_report:
        series.append(report_vs_density())
    summary = []
    for title, unit, rows in series:
        print(f"\n{title}")
        print(f"  {'work':>10}  {'seconds':>9}  note")
        for work, seconds, note in rows:
            print(f"  {work:>10g}  {seconds:9.4f}  {note}")
        slope, fixed, r2 = line_fit([r[0] for r in rows], [r[1] for r in rows])
        summary.append((title, unit, slope, fixed, r2))
    print(f"\n{'series':<50}  {'per unit of work':>26}  {'fixed s':>8}  {'R^2':>6}")
    for title, unit, slope, fixed, r2 in summary:
        per = f"{slope * 1e3:.4g} ms / {unit}"
        print(f"{title:<50}  {per:>26}  {fixed:8.4f}  {r2:6.3f}")
    if not opts.with_report:
        print("\nreport vs grid density: not run (--with-report: the quick and the full "
              "report, minutes of two cores)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
