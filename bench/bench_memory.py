"""Benchmark: peak memory of ``turboctl compare`` and ``turboctl fit`` on a long measured
record (issue 16, deliverable 5: a 1e6-row record under 500 MB peak).

A synthetic rig record of the IGV EHSA is written first (the plant with a 20 % larger
discharge coefficient, replayed in chunks, plus measurement noise; the current steps
0.3 -> 0.1 A at 20 ms): ``time [s], current [A], piston_position [mm], pressure_a
[bar]`` and ``# supply_pressure: 37 bar``. Then each command runs as a fresh
``python -m turboctl`` process and its peak resident memory (``ru_maxrss`` from
``wait4``) and wall time are printed:

- ``compare --plant igv --data FILE --plot DIR`` (replay, metrics, figures);
- ``fit --plant igv --data FILE --free discharge_coefficient --max-evaluations N``
  (residuals and the exact Jacobian over every sample, then compare before and after).

Run: ``python bench/bench_memory.py [--rows N] [--root CHECKOUT] [--max-evaluations N]``
(``--root`` runs the commands of another checkout, e.g. the main branch for a
before/after figure: there a record has at most about 218,000 rows, so give ``--rows
200000``).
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
from linearize import trim  # noqa: E402
from validation.compare import replay, simulated_output  # noqa: E402
from validation.data import Record  # noqa: E402

TARGET_MB = 500.0
NOISE = {"piston_position": 5e-5, "pressure_a": 2e4}  # SI


def write_record(path: Path, rows: int, duration: float) -> None:
    """The synthetic rig record (see the module docstring), written with numpy."""
    truth = plants.load("igv").with_params({"discharge_coefficient": 0.78})
    t = np.linspace(0.0, duration, rows)
    current = np.where(t < 0.02, 0.3, 0.1)
    op = trim(truth, fix={"piston_position": 0.04, "current": 0.3,
                          "supply_pressure": 37e5}, derivatives={"piston_position": None})
    rec = Record("long", "<bench>", t, {"current": current,
                                        "supply_pressure": np.full(rows, 37e5)},
                 {k: np.zeros(rows) for k in NOISE})
    response = replay(truth, rec, operating_point=op)
    rng = np.random.default_rng(0)
    y = {k: simulated_output(response, k) + rng.normal(0.0, s, rows)
         for k, s in NOISE.items()}
    table = np.column_stack([t, current, y["piston_position"] * 1e3, y["pressure_a"] / 1e5])
    with open(path, "w") as fh:
        fh.write("# record: long\n# supply_pressure: 37 bar\n"
                 "time [s],current [A],piston_position [mm],pressure_a [bar]\n")
        np.savetxt(fh, table, fmt="%.10g", delimiter=",")


def run(args: list[str], root: Path) -> tuple[float, float, int]:
    """Peak resident memory [MB], wall time [s] and exit status of one command.

    Measured by ``/usr/bin/time`` (GNU time) where it exists: a process forked from this
    one would start its high-water mark at this process's size (Linux keeps the mark
    across ``exec``); a small ``time`` process in between keeps the figure the
    command's own. Without it, ``wait4`` (an upper bound)."""
    env = dict(os.environ, PYTHONPATH=str(root))
    argv = [sys.executable, "-m", "turboctl", *args]
    gnu_time = Path("/usr/bin/time").exists()
    with tempfile.NamedTemporaryFile("r", suffix=".rss") as rss:
        if gnu_time:
            argv = ["/usr/bin/time", "-q", "-f", "%M", "-o", rss.name, *argv]
        t0 = time.perf_counter()
        # in the checkout: `python -m` puts the working folder first on the path
        proc = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE, cwd=root)
        err = proc.stderr.read()
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        text = rss.read().strip().splitlines()
    peak_kb = float(text[-1]) if gnu_time and text else float(usage.ru_maxrss)
    if proc.returncode not in (0, 1):
        print(err.decode(errors="replace").strip().splitlines()[-1:], file=sys.stderr)
    return peak_kb / 1024.0, wall, proc.returncode


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=1_000_000)
    ap.add_argument("--duration", type=float, default=0.35, help="record length [s]")
    ap.add_argument("--root", type=Path, default=ROOT, help="checkout to measure")
    ap.add_argument("--max-evaluations", type=int, default=2,
                    help="fit's evaluation budget (the peak is reached at the first "
                    "Jacobian)")
    opts = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="turboctl-bench-memory-") as tmp:
        data = Path(tmp) / "long.csv"
        t0 = time.perf_counter()
        write_record(data, opts.rows, opts.duration)
        size = data.stat().st_size / 1e6
        print(f"record: {opts.rows} rows over {opts.duration} s, {size:.0f} MB of CSV "
              f"(written in {time.perf_counter() - t0:.0f} s); checkout {opts.root}")
        base, _, _ = run(["--version"], opts.root)
        print(f"a bare `turboctl --version` process: {base:.0f} MB")
        cases = [
            ("compare (with figures)", ["compare", "--plant", "igv", "--data", str(data),
                                        "--plot", str(Path(tmp) / "figs")]),
            (f"fit (1 parameter, {opts.max_evaluations} evaluations)",
             ["fit", "--plant", "igv", "--data", str(data), "--free",
              "discharge_coefficient:0.5:0.9", "--max-evaluations",
              str(opts.max_evaluations), "--out", str(Path(tmp) / "cal.toml")]),
        ]
        print(f"{'command':<34} {'peak MB':>8} {'wall s':>8}  target  verdict")
        for label, args in cases:
            peak, wall, code = run(args, opts.root)
            verdict = "met" if peak < TARGET_MB and code in (0, 1) else "MISSED"
            if code not in (0, 1):
                verdict += f" (exit {code})"
            print(f"{label:<34} {peak:8.0f} {wall:8.1f}  <{TARGET_MB:.0f}  {verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
