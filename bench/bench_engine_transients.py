"""Benchmark: the 20 s idle -> maximum -> idle manoeuvre on the coupled turboshaft under
the sampled ECU (validation.engine_transients): engine + FCU + IGV/PTS EHSAs (57 states)
and three LVDT filters integrated by CVODES between the 1 ms ECU samples, the FCU, IGV
and PTS position laws and the governor/limiter selection every sample, one CasADi
``mapaccum`` for the run. Prints the wall time and the real-time factor (simulated time /
wall time; target >= 10x).

Manoeuvre (ISA, sea level): from the trimmed idle (PT speed reference 50 %, drivetrain
demand 0.19), the throttle (PT speed reference and drivetrain demand together) moved to
maximum (100 %, demand 1) at 1 s and back to idle at 11 s, each move a ramp of ``RAMP``
seconds (5 s by default; ``--ramp 0``: slams, which with the selection of today, without
an acceleration schedule, drive the LPC into surge and the run out of the physical domain
at about 1.04 s; the run then still integrates all 20 s and is timed the same).

Run: ``python bench/bench_engine_transients.py [--ramp S] [--rtol R]``
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

DURATION = 20.0


def throttle_profile(idle: float, maximum: float, ramp: float):
    """Idle until 1 s, to maximum (ramp of ``ramp`` s), back to idle from 11 s."""
    def move(t, t0, a, b):
        if ramp <= 0:
            return a if t < t0 else b
        return a + (b - a) * min(max((t - t0) / ramp, 0.0), 1.0)

    return lambda t: move(t, 1.0, idle, maximum) if t < 11.0 else move(t, 11.0, maximum,
                                                                        idle)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ramp", type=float, default=5.0, help="throttle ramp time [s]")
    ap.add_argument("--rtol", type=float, default=None, help="CVODES rtol (default the "
                    "studies' STUDY_RTOL; atol = rtol / 100)")
    ap.add_argument("--method", choices=("rodas3", "cvodes"), default=None,
                    help="integration between samples (default: both, rodas3 the fast path)")
    args = ap.parse_args()
    from validation.engine_transients import (
        DAYS,
        STUDY_ATOL,
        STUDY_RTOL,
        coupled_engine_ecu,
        simulate_coupled,
    )

    rtol = STUDY_RTOL if args.rtol is None else args.rtol
    atol = STUDY_ATOL if args.rtol is None else args.rtol / 100
    t0 = time.perf_counter()
    model = coupled_engine_ecu()
    idle, mx = model.idle(), model.maximum()
    start = model.steady(DAYS["isa"], idle)
    t_build = time.perf_counter() - t0
    inputs = {"pt_speed_reference": throttle_profile(idle.pt_speed_reference,
                                                     mx.pt_speed_reference, args.ramp),
              "load_demand": throttle_profile(idle.load_demand, mx.load_demand, args.ramp)}
    n = int(round(DURATION / model.sample_time))
    print(f"coupled turboshaft + sampled ECU: {model.held.nstates} states, {n} ECU samples "
          f"(1 ms), ramp {args.ramp:g} s")
    print(f"  model, tuning and idle trim      {t_build:8.2f} s (once per process)")
    methods = [args.method] if args.method else ["cvodes", "rodas3"]
    runs = {}
    for method in methods:
        # the first call also builds (rodas3: compiles, or loads from the disk cache) the
        # run's function; time it and a second call
        times, cpu = [], []
        for _ in range(2):
            t0, c0 = time.perf_counter(), time.process_time()
            r = simulate_coupled(model, start, DURATION, inputs, truncate=True, rtol=rtol,
                                 atol=atol, method=method)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        runs[method] = r
        wall, cpu_s = min(times), min(cpu)
        label = (f"CVODES rtol {rtol:g}" if method == "cvodes" else
                 "RODAS3, compiled (fast path)")
        print(f"  {label}")
        print(f"    first call (build/compile)     {times[0]:8.2f} s")
        print(f"    20 s run (best of 2)           {wall:8.2f} s   "
              f"real-time factor {DURATION / wall:5.2f}x  ({wall / n * 1e3:.3f} ms per "
              f"sample)")
        print(f"    the same, process CPU time     {cpu_s:8.2f} s   "
              f"real-time factor {DURATION / cpu_s:5.2f}x")
    if len(runs) == 2:
        a, b = runs["cvodes"], runs["rodas3"]
        for name in ("engine_pt_speed", "engine_shaft_power", "engine_tit"):
            m = min(len(a[name]), len(b[name]))
            d = float(abs(a[name][:m] - b[name][:m]).max() / abs(a[name][:m]).max())
            print(f"    rodas3 vs cvodes, {name:20s} max rel. difference {d:.2e}")
    exit_ = r["domain_exit"]
    print("  domain: " + ("stayed inside" if exit_ is None else
                          f"left at {exit_['time']:.3f} s ({exit_['signal']})"))
    for name, sc, unit in (("engine_shaft_power", 1e-3, "kW"), ("engine_tit", 1.0, "K"),
                           ("engine_lpc_surge_margin", 100.0, "%")):
        v = r[name] * sc
        print(f"    {name:24s} min {v.min():9.4g}  max {v.max():9.4g} {unit}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
