"""Benchmark: wall time, CPU time, first progress line and peak memory of the full
``turboctl report`` on the defaults.

Prints the wall time (target: under 20 s on 2 cores with a warm compile cache; cold,
under twice that), the CPU time of the command and its workers (user + system: on a
machine shared with other work, wall / CPU says how much of it the report got), the
time of the first progress line on stderr (target: within 2 s) and the peak memory of
the largest process, and each job's wall and CPU time as its progress step reports them
(the report's parts run as jobs on two processes: validation.report_content). The load
average before and after says how busy the machine was. ``--cold`` runs with an empty
compile cache (``TURBOCTL_CACHE`` a new folder); ``--quick`` the quick report;
``--keep DIR`` writes the report to ``DIR`` (a new or report folder) and keeps it, to
compare its check values (``summary.json``) and CSV data with another run's.

Run: ``python bench/bench_report.py [--quick] [--cold] [--keep DIR]``
"""

from __future__ import annotations

import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> int:
    args = sys.argv[1:]
    if "-h" in args or "--help" in args:
        print(__doc__.strip())
        return 0
    quick = "--quick" in args
    cold = "--cold" in args
    keep = args[args.index("--keep") + 1] if "--keep" in args[:-1] else None
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(keep) if keep else Path(tmp) / "report"
        env = dict(os.environ)
        if cold:
            env["TURBOCTL_CACHE"] = str(Path(tmp) / "cache")
        cmd = [sys.executable, "-m", "turboctl", "report", "--out", str(out), "--allow-fail"]
        if quick:
            cmd.append("--quick")
        load_before = os.getloadavg()[0]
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
    steps = re.findall(r"\] +\d+/\d+ +([\d.]+)s (.+?) \(([\d.]+) s, CPU ([\d.]+) s\)",
                       (first_line + err_rest).replace("\r", "\n"))
    if steps:
        print(f"{'job':48s} {'ended at':>9s} {'wall':>7s} {'CPU':>7s}")
        for at, title, w, c in steps:
            print(f"{title:48s} {float(at):8.1f}s {float(w):6.1f}s {float(c):6.1f}s")
        print(f"{'jobs in total':48s} {'':9s} {sum(float(s[2]) for s in steps):6.1f}s "
              f"{sum(float(s[3]) for s in steps):6.1f}s")
    if proc.returncode != 0:
        print((first_line + err_rest).strip()[-2000:])
    print(f"turboctl report{' --quick' if quick else ''} ({'cold' if cold else 'warm'} "
          f"compile cache): wall {wall:.1f} s (target < 20 s), CPU {cpu:.1f} s, first "
          f"progress line after {first:.2f} s (target < 2 s): {first_line.strip()!r}, peak "
          f"memory {peak_mib:.0f} MiB, output {size / 1e6:.1f} MB, exit {proc.returncode}, "
          f"load average {load_before:.1f} before, {os.getloadavg()[0]:.1f} after (2 cores "
          f"shared with that much other work stretch the wall time)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
