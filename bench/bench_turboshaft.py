"""Benchmark: 5 s of the engine (a fuel step) and of the coupled turboshaft (current steps
on all three actuators).

``plant.simulate`` (CVODES on the compiled right-hand side and Jacobian, scaled states)
against python-control's ``input_output_response`` on ``plant.nlsys()`` with LSODA, same
tolerances (``atol`` per state = ``atol * state_scales``, as ``simulate`` scales it), on
501 and 6,001 output points, cold / warm / repeated (``_common.simulation_bench``).
Prints the ratios, the real-time factor (simulated / wall time) and the largest output
differences. Target: >= 100x faster than LSODA warm.

Engine: from the design point, fuel flow +5 % at 0.5 s. Turboshaft, from the nominal
state (the engine at its design point): fuel current +0.02 A at 0.5 s; IGV current
0.25 A in [1.0, 1.3) s; PTS current 0.27 A in [2.0, 2.3) s (the EHSAs integrate: a
pulse moves the vanes and leaves them there).

Run: ``python bench/bench_turboshaft.py [engine|turboshaft]``
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import first_call_main, simulation_bench  # noqa: E402

import plants  # noqa: E402

TOL = {"rtol": 1e-6, "atol": 1e-8}
DURATION = 5.0
WATCH = {"turboshaft": ["engine_tit", "engine_hp_speed", "engine_shaft_power",
                        "fuel_mass_flow", "igv_vane_angle", "pts_vane_angle"],
         "engine": ["tit", "hp_speed", "shaft_power", "pt_speed"]}


def turboshaft_scenario(points: int):
    plant = plants.load("turboshaft")
    t = np.linspace(0.0, DURATION, points)
    u0 = plant.nominal_inputs()
    null_igv, null_pts = plant.params.igv.null_current, plant.params.pts.null_current
    fuel = u0[plant.input_index("fuel_current")]
    inputs = {
        "fuel_current": np.where(t >= 0.5, fuel + 0.02, fuel),
        "igv_current": np.where((t >= 1.0) & (t < 1.3), 0.25, null_igv),
        "pts_current": np.where((t >= 2.0) & (t < 2.3), 0.27, null_pts),
    }
    return plant, t, inputs, plant.nominal_state(), TOL


def engine_scenario(points: int):
    from linearize import trim

    plant = plants.load("engine")
    op = trim(plant)
    t = np.linspace(0.0, DURATION, points)
    fuel = op.input("fuel_flow")
    return plant, t, {"fuel_flow": np.where(t >= 0.5, 1.05 * fuel, fuel)}, op, TOL


SCENARIOS = {"engine": engine_scenario, "turboshaft": turboshaft_scenario}


def compare(plant, ours, lsoda):
    for name in WATCH[plant.name]:
        k = plant.output_index(name)
        a, b = ours.outputs[k], np.asarray(lsoda.outputs)[k]
        scale = max(np.abs(a).max(), plant.outputs[k].scale)
        print(f"    {name:22s} final {a[-1]:12.6g} vs {b[-1]:12.6g}   "
              f"max |diff| / scale {np.abs(a - b).max() / scale:.2e}")


def main() -> int:
    if sys.argv[1:2] == ["--first-call"]:  # the child of first_call: the plant 4th
        return 0 if first_call_main(SCENARIOS[sys.argv[3]], sys.argv) else 1
    names = [a for a in sys.argv[1:] if a in SCENARIOS] or list(SCENARIOS)
    for name in names:
        rows = simulation_bench(__file__, f"{name} {DURATION:g} s", SCENARIOS[name], compare,
                                extra=(name,))
        for n, _lsoda, _cold, _warm, rep, *_out in rows:
            print(f"    {name} real-time factor at {n} points (repeated): "
                  f"{DURATION / rep:.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
