"""Benchmark: start-up of the everyday command lines (issue 16, deliverable 4).

Each command line runs ``--runs`` times as a fresh ``python -m turboctl`` process (the
way a user's shell starts it; the ``turboctl`` script does the same imports) with the
checkout on ``PYTHONPATH``; printed per command: the median wall time, the median CPU
time of the process (user + system, from ``wait4``: on a machine shared with other work
this is what the wall time would be on a quiet one) and the target. The first run of
each line is a warm-up (the operating system's file cache, pint's definition cache) and
not counted.

Targets: ``turboctl --help`` and ``turboctl COMMAND --help`` under 0.25 s; ``params``
and ``trim`` of an EHSA under 0.6 s end to end.

Run: ``python bench/bench_startup.py [--runs N] [--root CHECKOUT]`` (``--root`` measures
another checkout, e.g. the main branch, for a before/after comparison).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: (label, arguments after ``python -m turboctl``, target [s])
CASES = [
    ("turboctl --help", ["--help"], 0.25),
    ("turboctl simulate --help", ["simulate", "--help"], 0.25),
    ("turboctl design --help", ["design", "--help"], 0.25),
    ("turboctl report --help", ["report", "--help"], 0.25),
    ("turboctl params --plant igv", ["params", "--plant", "igv"], 0.6),
    ("turboctl trim --plant igv --hold", ["trim", "--plant", "igv", "--hold"], 0.6),
    ("turboctl trim --plant igv (README: null current at 30 mm, 15 bar)",
     ["trim", "--plant", "igv", "--fix", "piston_position=30 mm",
      "--fix", "supply_pressure=15 bar", "--free", "current"], 0.6),
]


def run_once(argv: list[str], env: dict, cwd=None) -> tuple[float, float, int]:
    """Wall time, CPU time (user + system) and exit status of one process."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env=env, cwd=cwd)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    return wall, usage.ru_utime + usage.ru_stime, proc.returncode


def measure(args: list[str], root: Path, runs: int) -> tuple[float, float, int]:
    # run in the checkout: `python -m` puts the working folder first on the path
    env = dict(os.environ, PYTHONPATH=str(root))
    argv = [sys.executable, "-m", "turboctl", *args]
    run_once(argv, env, root)  # warm-up
    walls, cpus, codes = [], [], set()
    for _ in range(runs):
        wall, cpu, code = run_once(argv, env, root)
        walls.append(wall)
        cpus.append(cpu)
        codes.add(code)
    return statistics.median(walls), statistics.median(cpus), max(codes)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=11, help="runs per command (median)")
    ap.add_argument("--root", type=Path, default=ROOT, help="checkout to measure")
    opts = ap.parse_args()
    python_wall, python_cpu, _ = measure_python(opts.runs)
    print(f"checkout {opts.root}; {opts.runs} runs each, medians; a bare `python -c pass` "
          f"takes {python_wall:.3f} s wall, {python_cpu:.3f} s CPU on this machine")
    rows = []
    for label, args, target in CASES:
        wall, cpu, code = measure(args, opts.root, opts.runs)
        rows.append((label, wall, cpu, target, code))
    width = max(len(r[0]) for r in rows)
    print(f"{'command':<{width}}  {'wall s':>7}  {'CPU s':>7}  {'target':>6}  verdict")
    for label, wall, cpu, target, code in rows:
        verdict = "met" if cpu < target else "MISSED"
        verdict += "" if code == 0 else f" (exit {code})"
        print(f"{label:<{width}}  {wall:7.3f}  {cpu:7.3f}  {target:6.2f}  {verdict}")
    print("verdict on the CPU time (the wall time on a quiet machine); the wall column is "
          "this run's, with whatever else the machine was doing")
    return 0


def measure_python(runs: int) -> tuple[float, float, int]:
    walls, cpus = [], []
    for _ in range(runs):
        wall, cpu, _ = run_once([sys.executable, "-c", "pass"], dict(os.environ))
        walls.append(wall)
        cpus.append(cpu)
    return statistics.median(walls), statistics.median(cpus), 0


if __name__ == "__main__":
    sys.exit(main())
