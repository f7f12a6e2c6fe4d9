"""Benchmark: 0.5 s open-loop current step of the IGV EHSA.

``plant.simulate`` (CVODES on the compiled right-hand side and Jacobian, scaled states)
against python-control's ``input_output_response`` on ``plant.nlsys()`` with LSODA,
same tolerances, on 501 and 6,001 output points: cold (a new process, an empty compile
cache: gcc included), warm (a new process, the cache filled) and repeated (best of 3).
``--rk45`` adds the default RK45 (capped at 60 s). Prints the ratios and the final
stroke difference. Target: >= 100x faster than LSODA warm, final stroke within 0.1 %.

Run: ``python bench/bench_ehsa.py [--rk45]``
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import control_response_capped, first_call_main, simulation_bench  # noqa: E402

import plants  # noqa: E402

TOL = {"rtol": 1e-6, "atol": 1e-8}


def scenario(points: int):
    plant = plants.load("igv")
    t = np.linspace(0.0, 0.5, points)
    inputs = {"current": 0.2}  # mid-travel at 0.5 s: a discriminating final value
    return plant, t, inputs, plant.nominal_state(), TOL


def compare(plant, ours, lsoda):
    k = plant.output_index("piston_position")
    y_ours, y_lsoda = ours.outputs[k, -1], lsoda.outputs[k, -1]
    print(f"    final stroke ours {y_ours * 1e3:.4f} mm, LSODA {y_lsoda * 1e3:.4f} mm, "
          f"difference {abs(y_ours / y_lsoda - 1) * 100:.4f} %")


def main() -> int:
    if first_call_main(scenario, sys.argv):
        return 0
    rows = simulation_bench(__file__, "igv 0.5 s step to 0.2 A", scenario, compare)
    if "--rk45" in sys.argv:
        plant, t, inputs, x0, tol = scenario(501)
        rk45_s, _out = control_response_capped("igv", t, inputs, x0, "RK45", tol["rtol"],
                                               tol["atol"], 60.0)
        rep = rows[0][4]
        print("input_output_response RK45 (501 points): "
              + (f"> 60 s (capped), ratio > {60 / rep:.0f}x" if rk45_s is None else
                 f"{rk45_s * 1e3:.1f} ms, ratio {rk45_s / rep:.1f}x"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
