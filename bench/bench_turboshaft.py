"""Benchmark: 5 s of the coupled turboshaft with current steps on all three actuators.

``plant.simulate`` (CVODES, exact Jacobian, scaled states) against python-control's
``input_output_response`` on ``plant.nlsys()`` with LSODA, same tolerances (``atol`` per
state = ``atol * state_scales``, as ``simulate`` scales it). Prints the ratio, the
real-time factor of ``plant.simulate`` (simulated / wall time) and the largest output
difference between the two. Targets: >= 20x faster than LSODA, faster than real time.

Steps (from the nominal state, the engine at its design point):
fuel current +0.02 A at 0.5 s; IGV current 0.25 A in [1.0, 1.3) s; PTS current 0.27 A
in [2.0, 2.3) s (the EHSAs integrate: a pulse moves the vanes and leaves them there).

Run: ``python bench/bench_turboshaft.py``
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import best_of, control_response  # noqa: E402

import plants  # noqa: E402

RTOL, ATOL = 1e-6, 1e-8
DURATION = 5.0
WATCH = ["engine_tit", "engine_hp_speed", "engine_shaft_power", "fuel_mass_flow",
         "igv_vane_angle", "pts_vane_angle"]


def scenario(plant, points=5001):
    t = np.linspace(0.0, DURATION, points)
    u0 = plant.nominal_inputs()
    null_igv, null_pts = plant.params.igv.null_current, plant.params.pts.null_current
    inputs = {
        "fuel_current": np.where(t >= 0.5, u0[plant.input_index("fuel_current")] + 0.02,
                                 u0[plant.input_index("fuel_current")]),
        "igv_current": np.where((t >= 1.0) & (t < 1.3), 0.25, null_igv),
        "pts_current": np.where((t >= 2.0) & (t < 2.3), 0.27, null_pts),
    }
    return t, inputs


def run(plant, x0, points):
    t, inputs = scenario(plant, points)
    ours_s, ours = best_of(lambda: plant.simulate(t, inputs=inputs, x0=x0, rtol=RTOL,
                                                  atol=ATOL))
    # in-process: the capped child of _common would block on a result this large
    lsoda_s, lsoda = best_of(lambda: control_response(plant, t, inputs, x0, "LSODA", RTOL,
                                                      ATOL), repeat=1)
    step_ms = DURATION / (points - 1) * 1e3
    print(f"output grid {step_ms:g} ms ({points} points)")
    print(f"  plant.simulate (CVODES)          {ours_s * 1e3:9.1f} ms   "
          f"real-time factor {DURATION / ours_s:6.1f}x")
    print(f"  input_output_response LSODA      {lsoda_s * 1e3:9.1f} ms   "
          f"ratio {lsoda_s / ours_s:6.1f}x")
    for name in WATCH:
        k = plant.output_index(name)
        a, b = ours.outputs[k], np.asarray(lsoda.outputs)[k]
        scale = max(np.abs(a).max(), plant.outputs[k].scale)
        print(f"    {name:22s} final {a[-1]:12.6g} vs {b[-1]:12.6g}   "
              f"max |diff| / scale {np.abs(a - b).max() / scale:.2e}")


def main() -> int:
    plant = plants.load("turboshaft")
    x0 = plant.nominal_state()
    print(f"turboshaft: {plant.nstates} states, {DURATION:g} s with current steps")
    for points in (5001, 501):
        run(plant, x0, points)
    return 0


if __name__ == "__main__":
    sys.exit(main())
