"""Benchmark: wall time, CPU time, first progress line and peak memory of the full
``turboctl report`` on the defaults.

Prints the wall time (target: under 20 s on 2 cores with a warm compile cache; cold,
under twice that), the CPU time of the command and its workers (user + system: on a
machine shared with other work, wall / CPU says how much of it the report got), the
time of the first progress line on stderr (target: within 2 s) and the peak memory of
the largest process. ``--cold`` runs with an empty compile cache (``TURBOCTL_CACHE`` a new
folder); ``--quick`` the quick report.

Run: ``python bench/bench_report.py [--quick] [--cold]``
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> int:
    quick = "--quick" in sys.argv[1:]
    cold = "--cold" in sys.argv[1:]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "report"
        env = dict(os.environ)
        if cold:
            env["TURBOCTL_CACHE"] = str(Path(tmp) / "cache")
        cmd = [sys.executable, "-m", "turboctl", "report", "--out", str(out), "--allow-fail"]
        if quick:
            cmd.append("--quick")
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, env=env)
        first_line = proc.stderr.readline()
        first = time.perf_counter() - t0
        err_rest = proc.stderr.read()
        stdout = proc.stdout.read()
        proc.wait()
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        peak_mib = after.ru_maxrss / 1024
        size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file()) if out.exists() else 0
    print(stdout.strip())
    if proc.returncode != 0:
        print((first_line + err_rest).strip()[-2000:])
    print(f"turboctl report{' --quick' if quick else ''} ({'cold' if cold else 'warm'} "
          f"compile cache): wall {wall:.1f} s (target < 20 s), CPU {cpu:.1f} s, first "
          f"progress line after {first:.2f} s (target < 2 s): {first_line.strip()!r}, peak "
          f"memory {peak_mib:.0f} MiB, output {size / 1e6:.1f} MB, exit {proc.returncode}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
