"""Benchmark: 50 ms solenoid current step (0 -> 0.4 A, seed Fig 10) of the FCU.

``plant.simulate`` (CVODES, exact Jacobian, scaled states) against python-control's
``input_output_response`` on ``plant.nlsys()`` with LSODA, same tolerances (``rtol``, and
``atol`` scaled per state as ``plant.simulate`` scales it). Prints the time ratio and
the final metered-flow difference. Target: >= 20x faster, final flow within 0.1 %.

Run: ``python bench/bench_fcu.py``
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import best_of, control_response  # noqa: E402

import plants  # noqa: E402
from linearize import trim  # noqa: E402

RTOL, ATOL = 1e-6, 1e-8


def zero_current_state(plant) -> np.ndarray:
    """Steady state at 0 A. The valve and core rest on their seats there, so Newton gets
    there by continuation down from the nominal current."""
    op = None
    for current in np.linspace(plant.params.nominal_current, 0.0, 21):
        op = trim(plant, fix={"current": current}, initial=op)
    return op.states


def main() -> int:
    plant = plants.load("fcu")
    t = np.linspace(0.0, 0.05, 501)
    inputs = {"current": 0.4}
    x0 = zero_current_state(plant)
    k = plant.output_index("metered_flow")

    ours_s, ours = best_of(lambda: plant.simulate(t, inputs=inputs, x0=x0, rtol=RTOL,
                                                  atol=ATOL))
    lsoda_s, lsoda = best_of(lambda: control_response(plant, t, inputs, x0, "LSODA", RTOL,
                                                      ATOL), repeat=1)
    q_ours, q_lsoda = ours.outputs[k, -1], lsoda.outputs[k, -1]
    worst = np.max(np.abs(ours.outputs[k] - lsoda.outputs[k])) / q_ours
    print(f"fcu 50 ms step 0 -> 0.4 A: final metered flow ours {q_ours * 6e4:.5f} L/min, "
          f"LSODA {q_lsoda * 6e4:.5f} L/min, relative difference {abs(q_ours / q_lsoda - 1):.2e}"
          f" (largest along the trace {worst:.2e} of final)")
    print(f"plant.simulate (CVODES)          {ours_s * 1e3:9.1f} ms")
    print(f"input_output_response LSODA      {lsoda_s * 1e3:9.1f} ms   "
          f"ratio {lsoda_s / ours_s:7.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
