"""Benchmark: 50 ms solenoid current step (0 -> 0.4 A, seed Fig 10) of the FCU.

``plant.simulate`` (CVODES on the compiled right-hand side and Jacobian, scaled states)
against python-control's ``input_output_response`` on ``plant.nlsys()`` with LSODA,
same tolerances (``rtol``, and ``atol`` scaled per state as ``plant.simulate`` scales
it), on 501 and 6,001 output points, cold / warm / repeated (``_common.simulation_bench``).
Prints the ratios and the metered-flow difference. Target: >= 100x faster warm, final
flow within 0.1 %.

Run: ``python bench/bench_fcu.py``
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import first_call_main, simulation_bench  # noqa: E402

import plants  # noqa: E402
from linearize import trim  # noqa: E402

TOL = {"rtol": 1e-6, "atol": 1e-8}


def zero_current_state(plant) -> np.ndarray:
    """Steady state at 0 A. The valve and core rest on their seats there, so Newton gets
    there by continuation down from the nominal current."""
    op = None
    for current in np.linspace(plant.params.nominal_current, 0.0, 21):
        op = trim(plant, fix={"current": current}, initial=op)
    return op.states


def scenario(points: int):
    plant = plants.load("fcu")
    return plant, np.linspace(0.0, 0.05, points), {"current": 0.4}, \
        zero_current_state(plant), TOL


def compare(plant, ours, lsoda):
    k = plant.output_index("metered_flow")
    q_ours, q_lsoda = ours.outputs[k, -1], lsoda.outputs[k, -1]
    worst = np.max(np.abs(ours.outputs[k] - lsoda.outputs[k])) / q_ours
    print(f"    final metered flow ours {q_ours * 6e4:.5f} L/min, LSODA {q_lsoda * 6e4:.5f} "
          f"L/min, relative difference {abs(q_ours / q_lsoda - 1):.2e} (largest along the "
          f"trace {worst:.2e} of final)")


def main() -> int:
    if first_call_main(scenario, sys.argv):
        return 0
    simulation_bench(__file__, "fcu 50 ms step 0 -> 0.4 A", scenario, compare)
    return 0


if __name__ == "__main__":
    sys.exit(main())
