"""Benchmark: wall time and peak memory of the full ``turboctl report`` on the defaults.

Target: under 60 s on the 2-core machine. Run: ``python bench/bench_report.py [--quick]``.
"""

from __future__ import annotations

import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> int:
    quick = "--quick" in sys.argv[1:]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "report"
        cmd = [sys.executable, "-m", "turboctl", "report", "--out", str(out), "--allow-fail"]
        if quick:
            cmd.append("--quick")
        t0 = time.perf_counter()
        done = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        peak_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file()) if out.exists() else 0
    print(done.stdout.strip())
    if done.returncode != 0:
        print(done.stderr.strip()[-2000:])
    print(f"turboctl report{' --quick' if quick else ''}: wall {wall:.1f} s (target < 60 s), "
          f"peak memory {peak_mib:.0f} MiB, output {size / 1e6:.1f} MB, exit {done.returncode}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
