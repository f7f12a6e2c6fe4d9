"""Benchmark: the sampled ECU loop on the nonlinear plant, 1 s at 1 kHz.

``validation.closed_loop.simulate_sampled_loop`` (the whole run one CasADi ``mapaccum``
over the samples, CVODES between samples on the compiled plant + LVDT filter) against
python-control's sampled-data recipe on the same equations: the ECU law
(:class:`design.ecu_law.EcuLaw`, the one the report uses) stepped in Python, the
one-sample computation delay as a queue, and the plant with its LVDT filter
(``plant.nlsys()`` of the same connected plant) advanced sample by sample with
``input_output_response`` (LSODA, same tolerances). Loops: the IGV EHSA and the FCU
metering valve, a reference step of 20 % of the stroke at 0.1 s from mid-stroke.
Prints the ratio and the largest position difference. Target: >= 100x.

The coupled plant with the sampled ECU (the engine transients) is measured by
``bench/bench_engine_transients.py`` (real-time factor, target >= 20x).

Run: ``python bench/bench_sampled_loop.py [igv|fcu] [--baseline-seconds S]``
(``S``: simulated seconds of the python-control recipe, default 1; its time is scaled
to 1 s when shorter).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import best_of  # noqa: E402

import plants  # noqa: E402
from design import build_loop, default_spec, tune  # noqa: E402
from design.ecu_law import EcuLaw  # noqa: E402
from linearize import trim  # noqa: E402
from plants.compose import connect  # noqa: E402
from validation.closed_loop import lvdt_filter, simulate_sampled_loop  # noqa: E402

RTOL, ATOL = 1e-6, 1e-8
DURATION = 1.0
POSITION = {"igv": "piston_position", "fcu": "metering_valve_position"}


def case(name: str):
    plant = plants.load(name)
    design = tune(build_loop(name), default_spec(name))
    pos = POSITION[name]
    if name == "igv":
        x_mid = 0.5 * plant.params.stroke
    else:
        x_mid = design.loop.operating_point[pos]
    op = trim(plant, fix={pos: x_mid}, free=[design.loop.actuator])
    law = EcuLaw.for_loop(design.loop, anti_windup="back_calculation")
    x0 = op.state(pos)
    step = 0.2 * x0

    def reference(t):
        return x0 + (step if t >= 0.1 else 0.0)
    return plant, design.loop, law, op, reference


def recipe(plant, loop, law, op, reference, duration):
    """python-control's sampled-data recipe (see the module docstring)."""
    import control

    held = connect({"plant": plant, "lvdt": lvdt_filter(loop.sensor.filter_cutoff)},
                   {"lvdt.signal": f"plant.{loop.measurement}"},
                   prefixes={"plant": "", "lvdt": "lvdt_"}, outputs=["lvdt.filtered"],
                   name=f"{plant.name}_with_lvdt")
    sys_ = held.nlsys()
    dt = loop.ecu.sample_time
    n = int(round(duration / dt))
    delay = loop.ecu.discrete_delay()
    ad, bd, cd, dd = (np.atleast_2d(np.asarray(m, float)) for m in (delay.A, delay.B,
                                                                    delay.C, delay.D))
    ia = plant.input_index(loop.actuator)
    im = plant.output_index(loop.measurement)
    u = np.asarray(op.inputs, float).copy()
    x = np.concatenate([np.asarray(op.states, float),
                        [plant.output(op.states, u)[im]]])
    xc = law.initial_state()
    queue = np.full(delay.nstates, u[ia])
    scales = held.state_scales()
    positions = [x[plant.state_index(POSITION[plant.name])]]
    for k in range(n):
        tk = k * dt
        xc, cmd = law.step(xc, reference(tk), x[plant.nstates])
        applied = float((cd @ queue)[0] + dd[0, 0] * cmd) if delay.nstates else cmd
        queue = (ad @ queue + bd[:, 0] * cmd) if delay.nstates else queue
        u[ia] = applied
        r = control.input_output_response(
            sys_, [tk, tk + dt], np.repeat(u[:, None], 2, axis=1), x,
            solve_ivp_method="LSODA",
            solve_ivp_kwargs={"rtol": RTOL, "atol": ATOL * scales})
        x = np.asarray(r.states)[:, -1]
        positions.append(x[plant.state_index(POSITION[plant.name])])
    return np.asarray(positions)


def main() -> int:
    names = [a for a in sys.argv[1:] if a in POSITION] or list(POSITION)
    base_s = DURATION
    if "--baseline-seconds" in sys.argv:
        base_s = float(sys.argv[sys.argv.index("--baseline-seconds") + 1])
    for name in names:
        plant, loop, law, op, reference = case(name)
        t0 = time.perf_counter()
        first = simulate_sampled_loop(plant, law, loop, DURATION, reference, x0=op,
                                      rtol=RTOL, atol=ATOL)
        first_s = time.perf_counter() - t0
        ours_s, ours = best_of(lambda a=(plant, law, loop, reference, op):
                               simulate_sampled_loop(a[0], a[1], a[2], DURATION, a[3],
                                                     x0=a[4], rtol=RTOL, atol=ATOL))
        t0 = time.perf_counter()
        theirs = recipe(plant, loop, law, op, reference, base_s)
        theirs_s = (time.perf_counter() - t0) * DURATION / base_s
        pos = ours.outputs[POSITION[name]][:theirs.size]
        diff = np.max(np.abs(pos - theirs)) / abs(reference(1.0) - reference(0.0))
        scaled = "" if base_s == DURATION else f" (scaled from {base_s:g} s)"
        print(f"{name} sampled loop, {DURATION:g} s at "
              f"{1 / loop.ecu.sample_time:g} Hz: python-control recipe "
              f"{theirs_s:8.2f} s{scaled}"
              f" | simulate_sampled_loop first call {first_s * 1e3:8.1f} ms "
              f"({theirs_s / first_s:6.1f}x), repeated {ours_s * 1e3:8.1f} ms "
              f"({theirs_s / ours_s:6.1f}x)")
        print(f"    largest position difference {diff:.2e} of the step")
        del first
    return 0


if __name__ == "__main__":
    sys.exit(main())
