"""Bench of the exports (run by hand: ``python3 bench/bench_export.py``; never a test).

1. The exported C controllers' step time [us per sample] for every loop (igv, pts, fcu
   scheduled; the governor with its limiters and scheduled acceleration/deceleration
   limits), measured by a C timing harness compiled with gcc (the library's flags,
   ``-std=c99 -Wall -Wextra -Werror -pedantic -O2``) that replays the back-to-back test
   vectors in a loop; target under 5 us. Double and float.
2. The closed loop with the C law in place of the Python one on the nonlinear plant
   (position loops: the sampled loop of ``validation.closed_loop``; the governor: the
   sampled engine of ``validation.engine_closed_loop``), the largest difference.
3. FMU: the hook :func:`bench_fmu` below, filled in by the FMU export's owner.

``--quick``: fewer timing repetitions, no governor closed loop.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from design import c_export as ce  # noqa: E402

HARNESS = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "turboctl_{name}.h"

static const double inputs[{rows}][{cols}] = {{
{table}
}};

static double now(void)
{{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}}

int main(void)
{{
    {name}_state s;
    {name}_measurements m;
    volatile turboctl_real sink = 0;
    double best = 1e30;
    int rep, k;
    for (rep = 0; rep < {repeats}; rep++) {{
        double t0;
        {name}_init(&s);
        t0 = now();
        for (k = 0; k < {steps}; k++) {{
            const double *row = inputs[k % {rows}];
{assign}
            sink += {name}_step(&s, &m, (turboctl_real)row[0]);
        }}
        t0 = now() - t0;
        if (t0 < best) best = t0;
    }}
    printf("%.6f\n", 1e6 * best / {steps});
    return sink != sink;  /* keeps the calls */
}}
"""


def step_time_us(law, files: dict, float_build: bool = False, steps: int = 200000,
                 repeats: int = 5) -> float:
    """The C law's step time [us]: best of ``repeats`` loops of ``steps`` samples."""
    name = "governor" if isinstance(law, ce.GovernorLaw) else law.loop
    inputs = ce.test_vectors(law, 1000)
    fields = [f[0] for f in ce._ctypes_structs(law, ctypes.c_double)[0]._fields_]
    assign = [f"            m.{f} = (turboctl_real)row[{1 + k}];" for k, f in enumerate(fields)]
    if isinstance(law, ce.GovernorLaw):
        for j, n in enumerate(law.law.selection.names[1:]):
            assign.append(f"            s.{ce.c_identifier(n)}_limit = "
                          f"(turboctl_real)row[{1 + len(fields) + j}];")
    table = ",\n".join("    {" + ", ".join(repr(float(v)) for v in row) + "}"
                       for row in inputs)
    main = HARNESS.format(name=name, rows=inputs.shape[0], cols=inputs.shape[1],
                          table=table, repeats=repeats, steps=steps,
                          assign="\n".join(assign))
    with tempfile.TemporaryDirectory(prefix="turboctl-bench-") as tmp:
        for f, text in files.items():
            Path(tmp, f).write_text(text)
        Path(tmp, "main.c").write_text(main)
        flags = list(ce.CFLAGS) + (["-DTURBOCTL_FLOAT"] if float_build else [])
        subprocess.run([ce.compiler(), *flags, "-o", "bench", "main.c", f"turboctl_{name}.c",
                        "-lm"], cwd=tmp, check=True)
        out = subprocess.run(["./bench"], cwd=tmp, check=True, capture_output=True,
                             text=True).stdout
    return float(out.strip())


def position_closed_loop(loop: str, law, files: dict, duration: float = 0.1) -> float:
    """Largest relative difference of the positions, C law against the Python law in the
    sampled loop on the nonlinear plant, a 2 % step at a cell midpoint."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from test_export_c import _c_sampled_loop

    from design.artifacts import default_artifact
    from design.plant_loops import operating_point
    from validation.closed_loop import simulate_sampled_loop

    gs = law.law.schedule
    point = {v: float(0.5 * (a[0] + a[1])) for v, a in zip(gs.variables, gs.axes)}
    plant, op = operating_point(loop, point)
    nominal = default_artifact(loop, "design", "full").loop
    ref = float(op.state(nominal.output)) * 1.02
    py = simulate_sampled_loop(plant, law.law, nominal, duration, ref, x0=op)
    clib = ce.CLaw(law, ce.build_library(files, loop))
    c = _c_sampled_loop(plant, clib, law, nominal, duration, ref, op)
    want = py.outputs[nominal.output]
    return float(np.max(np.abs(c - want) / np.abs(want)))


def governor_closed_loop(law, files: dict, duration: float = 1.5) -> dict:
    """The sampled engine loop (validation.engine_closed_loop.simulate_sampled_engine:
    engine, FCU lag, vane loops; a load step at 0.2 s) against the same loop stepped in
    Python with the C governor: largest relative differences of PT speed and demand."""
    import casadi as ca

    from plants.integration import scaled_integrator, scaled_ode
    from validation.engine_closed_loop import (
        _LIMIT_INPUTS,
        closed_loop_engine,
        sampled_engine_loop,
        simulate_sampled_engine,
    )

    cl = closed_loop_engine()
    l_lo, l_hi = cl.load_torque_for(0.5), cl.load_torque_for(1.0)
    op = cl.steady(l_lo)
    dt = law.law.sample_time
    t = np.round(np.arange(0.0, duration + dt / 2, dt), 9)

    def load(s):
        return l_hi if s >= 0.2 else l_lo

    ref = simulate_sampled_engine(cl, t, op, {"load_torque": load})
    parts = sampled_engine_loop(cl)
    held, delay = parts["held"], parts["delay"]
    P = cl.plant
    scale = held.state_scales()
    z, ode = scaled_ode(held.x, ca.substitute(held.f, held.p, ca.DM(held.parameter_vector)),
                        scale)
    integ = scaled_integrator("bench_engine_interval", z, ode, p=held.u, grid=dt,
                              rtol=1e-6, atol=1e-8, max_steps=100000)
    hfun = ca.Function("h", [held.x, held.u], [ca.substitute(
        held.h, held.p, ca.DM(held.parameter_vector))])
    base = np.asarray(op.inputs, float)
    xs0 = np.asarray(op.states, float)
    nc, nq = held.nstates, law.law.nstates
    clib = ce.CLaw(law, ce.build_library(files, "governor"))
    clib.init()
    xq0 = xs0[nc:]
    for k in range(nq):  # the Python loop's law state, into the C state
        clib.state.x[k] = float(xq0[k])
    clib.state.primed = 1
    w0 = float(P.output(xs0, base)[P.output_index("fuel_demand")])
    if delay.nstates != 1:
        raise SystemExit("bench: the governor ECU's delay is not one sample")
    queue, zk = w0, xs0[:nc] / scale
    names = law.law.selection.input_names
    pt, wd = [], []
    for k in range(len(t) - 1):
        tm = (k + 0.5) * dt
        w = base.copy()
        w[P.input_index("load_torque")] = load(tm)
        uh = np.array([0.0 if n == "fuel_demand" else w[P.input_index(n)]
                       for n in held.input_names])
        y = np.asarray(hfun(zk * scale, uh)).ravel()
        meas = {n: (w[P.input_index(_LIMIT_INPUTS[n])] if n in _LIMIT_INPUTS else
                    w[P.input_index(n)] if n == "pt_speed_reference" else
                    y[held.output_index(n)]) for n in names}
        row = [meas[n] for n in names]
        demand, _sel = clib.step(row)
        wd.append(demand)
        uh[held.input_names.index("fuel_demand")] = queue
        queue = demand
        zk = np.asarray(integ(x0=zk, p=uh)["xf"]).ravel()
        pt.append(float(hfun(zk * scale, uh)[held.output_index("pt_speed")]))
    pt_ref = np.asarray(ref["pt_speed"][1:])
    wd_ref = np.asarray(ref["fuel_demand"][:-1])
    return {"pt_speed": float(np.max(np.abs(np.asarray(pt) - pt_ref) / np.abs(pt_ref))),
            "fuel_demand": float(np.max(np.abs(np.asarray(wd) - wd_ref) / np.abs(wd_ref))),
            "pt_speed_excursion": float(np.ptp(pt_ref)),
            "fuel_demand_excursion": float(np.ptp(wd_ref))}


# ------------------------------------------------------------------ FMU (hook)
def bench_fmu(quick: bool) -> list[str]:
    """FMU export bench: the FMU simulated through FMPy against ``plant.simulate``
    (wall-time ratio). HOOK for the FMU export's owner (plants.fmu); until it is filled
    in this reports that it is not measured here."""
    return ["FMU: not measured by this script yet (hook bench_fmu, plants.fmu)"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    if ce.compiler() is None:
        print("bench_export: no C compiler", file=sys.stderr)
        return 2
    repeats = 3 if args.quick else 7
    from validation.engine_closed_loop import engine_design

    laws = {loop: ce.position_law(loop) for loop in ("igv", "pts", "fcu")}
    _engine, outer = engine_design()
    ecu = outer["designs"]["governor"].loop.ecu
    laws["governor"] = ce.governor_law(outer["selection"], outer["limits"],
                                       ecu.sample_time, ecu.discretization)
    print(f"C step time (gcc {' '.join(ce.CFLAGS)}; best of {repeats} x 200000 steps "
          f"replaying the test vectors), target < 5 us")
    print(f"{'loop':10s} {'double [us]':>12s} {'float [us]':>12s} {'match (double)':>16s}"
          f" {'closed loop':>14s}")
    for loop, law in laws.items():
        files = ce.export_files(law, 1000)
        td = step_time_us(law, files, False, repeats=repeats)
        tf = step_time_us(law, files, True, repeats=repeats)
        match = ce.verify(law, files)["error"]
        t0 = time.perf_counter()
        if loop == "governor":
            # the sampled engine loop of validation.engine_closed_loop runs the fixed-gain
            # governor: compare it with the fixed-gain export (the same generator)
            fixed = ce.governor_law(outer["selection"], outer["limits"], ecu.sample_time,
                                    ecu.discretization, governor_schedule=None)
            cl = "skipped" if args.quick else (
                "{pt_speed:.1e} / {fuel_demand:.1e} (PT speed moved {pt_speed_excursion:.3g}"
                " rad/s, demand {fuel_demand_excursion:.3g} kg/s)").format(
                    **governor_closed_loop(fixed, ce.export_files(fixed, 1000)))
        else:
            cl = f"{position_closed_loop(loop, law, files):.1e}"
        print(f"{loop:10s} {td:12.3f} {tf:12.3f} {match:16.2e} {cl:>14s}"
              f"   ({time.perf_counter() - t0:.1f} s)", flush=True)
    for line in bench_fmu(args.quick):
        print(line)
    return 0


if __name__ == "__main__":
    os.environ.setdefault("TURBOCTL_COMPILE", "1")
    sys.exit(main())
