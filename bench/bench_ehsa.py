"""Benchmark: 0.5 s open-loop current step of the IGV EHSA.

``plant.simulate`` (CVODES, exact Jacobian, scaled states) against python-control's
``input_output_response`` on ``plant.nlsys()`` with LSODA and with the default RK45
(capped at 60 s), same tolerances. Prints the time ratios and the final-stroke
difference. Target: >= 20x faster than LSODA, final stroke within 0.1 %.

Run: ``python bench/bench_ehsa.py``
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import best_of, control_response, control_response_capped  # noqa: E402

import plants  # noqa: E402

RTOL, ATOL = 1e-6, 1e-8


def main() -> int:
    plant = plants.load("igv")
    t = np.linspace(0.0, 0.5, 501)
    inputs = {"current": 0.2}  # mid-travel at 0.5 s: a discriminating final value
    x0 = plant.nominal_state()
    k = plant.output_index("piston_position")

    ours_s, ours = best_of(lambda: plant.simulate(t, inputs=inputs, x0=x0, rtol=RTOL,
                                                  atol=ATOL))
    lsoda_s, lsoda = best_of(lambda: control_response(plant, t, inputs, x0, "LSODA", RTOL,
                                                      ATOL), repeat=1)
    rk45_s, rk45_out = control_response_capped("igv", t, inputs, x0, "RK45", RTOL, ATOL, 60.0)

    y_ours, y_lsoda = ours.outputs[k, -1], lsoda.outputs[k, -1]
    print(f"igv 0.5 s step to 0.2 A: final stroke ours {y_ours * 1e3:.4f} mm, "
          f"LSODA {y_lsoda * 1e3:.4f} mm, difference {abs(y_ours / y_lsoda - 1) * 100:.4f} %")
    print(f"plant.simulate (CVODES)          {ours_s * 1e3:9.1f} ms")
    print(f"input_output_response LSODA      {lsoda_s * 1e3:9.1f} ms   "
          f"ratio {lsoda_s / ours_s:7.1f}x")
    if rk45_s is None:
        print(f"input_output_response RK45       > 60 s (capped)   ratio > {60 / ours_s:7.0f}x")
    else:
        print(f"input_output_response RK45       {rk45_s * 1e3:9.1f} ms   ratio "
              f"{rk45_s / ours_s:7.1f}x (final {rk45_out[k, -1] * 1e3:.4f} mm)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
