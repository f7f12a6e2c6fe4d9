"""Benchmark: a plant's FMU simulated through FMPy against ``plant.simulate``.

For each plant: the export time (CasADi code generation + gcc at the export's default
-O1, or the level given as ``-O0``/``-O2`` on the command line; then from the disk
cache), and the wall time of the same current (fuel-flow) step simulated by

- ``plant.simulate`` (CVODES through CasADi, exact Jacobian),
- FMPy's Model Exchange loop with its CVODE (the FMU's compiled C for f and h; FMPy's
  CVODE forms its Jacobian by finite differences and runs its loop in Python),
- FMPy calling the FMU's Co-Simulation interface (the embedded fixed-step RODAS3 in C,
  100 us steps, the engine 1 ms, one communication point every output interval),

at the same relative tolerance (1e-6, the default of ``plant.simulate``), with the
largest relative output difference of each FMU run (see tests/test_export_fmu.py for
the definition; here the sample at the step instant is left out). Ratios above 1 mean
the FMU path is slower.

Run: ``python bench/bench_export_fmu.py [-O0|-O1|-O2] [igv fcu engine ...]`` (default:
igv fcu engine at -O1; the engine's first export compiles for about 19 s of CPU at
-O1, 6 s at -O0, 51 s at -O2; the turboshaft's 19 s at -O1, 8 s at -O0)
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import best_of  # noqa: E402

import plants  # noqa: E402
from plants.fmu import DEFAULT_OPTIMIZATION, OPTIMIZATION_LEVELS, write_fmu  # noqa: E402

#: plant -> (input stepped, value after the step, duration [s])
STEPS = {
    "igv": ("current", 0.35, 0.05),
    "pts": ("current", 0.35, 0.05),
    "fcu": ("current", 0.6, 0.02),
    "engine": ("fuel_flow", 0.09, 0.5),
    "turboshaft": ("fuel_current", 0.7, 0.2),
}
RTOL = 1e-6


def run(name: str, folder: Path, optimization: str = DEFAULT_OPTIMIZATION) -> None:
    import fmpy

    inp, value, duration = STEPS[name]
    path = folder / f"{name}.fmu"
    t0 = time.perf_counter()
    write_fmu(name, path, optimization=optimization)
    first = time.perf_counter() - t0
    cached, _ = best_of(lambda: write_fmu(name, path, optimization=optimization), repeat=1)
    plant = plants.load(name)
    u0 = plant.nominal_inputs()[plant.input_index(inp)]
    t = np.linspace(0.0, duration, 101)
    t1 = t[20]
    signal = np.array([(0.0, u0), (t1, u0), (t1, value), (duration, value)],
                      dtype=[("time", float), (f"inputs.{inp}", float)])
    outputs = [f"outputs.{n}" for n in plant.output_names]

    def python():
        return plant.simulate(t, inputs={inp: lambda s: u0 if s < t1 else value},
                              breakpoints=[t1], rtol=RTOL, atol=RTOL * 1e-2)

    def fmu(kind):
        return fmpy.simulate_fmu(str(path), stop_time=duration, input=signal,
                                 output=outputs, output_interval=duration / 100,
                                 record_events=False, fmi_type=kind,
                                 relative_tolerance=RTOL)

    py_s, ref = best_of(python)
    me_s, me = best_of(lambda: fmu("ModelExchange"))
    cs_s, cs = best_of(lambda: fmu("CoSimulation"))

    # the sample at the step instant is left out: an output that is an input (the
    # engine's fuel_flow) is sampled there before the step by one and after by the other
    keep = t != t1

    def error(result):
        worst = 0.0
        for k, o in enumerate(outputs):
            reference = np.asarray(ref.outputs[k])[keep]
            peak = np.max(np.abs(reference))
            if peak > 0.0:  # an output identically zero (a flag) has no relative error
                worst = max(worst, float(np.max(np.abs(result[o][keep] - reference)) / peak))
        return worst

    print(f"{name:10s} {optimization} export {first:6.1f} s first, {cached:5.2f} s cached | "
          f"{duration * 1e3:5.0f} ms step: simulate {py_s * 1e3:7.1f} ms, "
          f"FMPy ME {me_s * 1e3:7.1f} ms (x{me_s / py_s:5.2f}, err {error(me):.1e}), "
          f"FMPy CS {cs_s * 1e3:7.1f} ms (x{cs_s / py_s:5.2f}, err {error(cs):.1e})",
          flush=True)


def main(argv: list[str]) -> int:
    levels = [a for a in argv if a in OPTIMIZATION_LEVELS]
    names = [a for a in argv if a not in OPTIMIZATION_LEVELS] or ["igv", "fcu", "engine"]
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            run(name, Path(tmp), levels[-1] if levels else DEFAULT_OPTIMIZATION)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
