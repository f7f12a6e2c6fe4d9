"""Shared timing helpers of the benchmarks (run by hand, never by the tests)."""

from __future__ import annotations

import multiprocessing as mp
import time

import numpy as np


def best_of(fn, repeat: int = 3):
    """Best wall time of ``repeat`` calls and the last result."""
    best, result = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def control_response(plant, t, inputs: dict, x0, method: str, rtol: float, atol: float):
    """python-control's generic path on ``plant.nlsys()`` with the same tolerances:
    ``atol`` is scaled per state as :meth:`plants.model.Plant.simulate` scales it."""
    import control

    sys = plant.nlsys()
    base = plant.nominal_inputs()
    if hasattr(x0, "states") and hasattr(x0, "inputs"):  # an operating point, as simulate
        base, x0 = np.asarray(x0.inputs, dtype=float), np.asarray(x0.states, dtype=float)
    u = np.repeat(base[:, None], t.size, axis=1)
    for k, v in inputs.items():
        u[plant.input_index(k)] = v
    return control.input_output_response(
        sys, t, u, x0, solve_ivp_method=method,
        solve_ivp_kwargs={"rtol": rtol, "atol": atol * plant.state_scales()})


def _worker(queue, plant_name, t, inputs, x0, method, rtol, atol):
    import plants

    plant = plants.load(plant_name)
    t0 = time.perf_counter()
    r = control_response(plant, t, inputs, x0, method, rtol, atol)
    queue.put((time.perf_counter() - t0, np.asarray(r.outputs)))


def control_response_capped(plant_name, t, inputs, x0, method, rtol, atol, cap_s: float):
    """Like :func:`control_response` in a child process killed after ``cap_s`` seconds.
    Returns ``(seconds, outputs)`` or ``(None, None)`` when the cap was hit."""
    queue: mp.Queue = mp.Queue()
    proc = mp.Process(target=_worker, args=(queue, plant_name, t, inputs, x0, method, rtol,
                                            atol))
    proc.start()
    # read before joining: a child with a large result blocks until the queue is drained
    try:
        result = queue.get(timeout=cap_s)
    except Exception:  # queue.Empty: the cap was hit
        result = (None, None)
    if proc.is_alive():
        proc.terminate()
    proc.join()
    return result


# ------------------------------------------------------------ simulation benchmarks
def first_call(script: str, points: int, cache: str, extra=()) -> tuple[float, float]:
    """Seconds of the first ``plant.simulate`` in a new process whose compile cache is
    ``cache`` (an empty folder: cold, gcc included; a filled one: warm, the libraries
    loaded), without and with reading all its outputs (evaluated when first read).
    ``script`` is a bench that answers ``--first-call POINTS`` with them."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, TURBOCTL_CACHE=str(cache))
    out = subprocess.run([sys.executable, script, "--first-call", str(points), *extra],
                         env=env,
                         capture_output=True, text=True, check=True)
    words = out.stdout.split()
    return float(words[-2]), float(words[-1])


def first_call_main(scenario, argv) -> bool:
    """The ``--first-call POINTS`` child of :func:`first_call`: time one simulate of
    ``scenario(points)`` (the modules imported before: the call's own work, the compiled
    libraries built or loaded, the integrator set up) and print the seconds. False when
    not asked to."""
    if len(argv) < 3 or argv[1] != "--first-call":
        return False
    import plants.simulation  # noqa: F401  (its imports, python-control's: not the call's)

    plant, t, inputs, x0, tol = scenario(int(argv[2]))
    t0 = time.perf_counter()
    r = plant.simulate(t, inputs=inputs, x0=x0, **tol)
    t1 = time.perf_counter()
    r.outputs  # noqa: B018  (evaluated when first read)
    print(f"{t1 - t0:.6f} {time.perf_counter() - t0:.6f}")
    return True


def simulation_bench(script: str, label: str, scenario, compare, points=(501, 6001),
                     extra=()):
    """Time ``plant.simulate`` of ``scenario(points)`` against python-control's LSODA on
    ``plant.nlsys()`` (same tolerances; it evaluates every output at every point) on each
    output grid: cold (new process, empty compile cache), warm (new process, filled
    cache) and repeated (best of 3 in one process; ``extra``: more arguments of the
    child), each without and with reading all outputs (``+out``: ``simulate`` evaluates
    them when first read). ``compare(plant, ours, lsoda)`` prints the agreement. Returns
    rows ``(points, lsoda_s, cold_s, warm_s, repeat_s, warm_out_s, repeat_out_s)``."""
    import tempfile

    def ours_with_outputs(plant, t, inputs, x0, tol):
        r = plant.simulate(t, inputs=inputs, x0=x0, **tol)
        r.outputs  # noqa: B018
        return r

    rows = []
    with tempfile.TemporaryDirectory(prefix="turboctl-bench-cache-") as cache:
        for n in points:
            plant, t, inputs, x0, tol = scenario(n)
            cold, _cold_out = first_call(script, n, cache, extra)
            warm, warm_out = first_call(script, n, cache, extra)
            rep, ours = best_of(lambda a=(plant, t, inputs, x0, tol): a[0].simulate(
                a[1], inputs=a[2], x0=a[3], **a[4]))
            rep_out, _r = best_of(lambda a=(plant, t, inputs, x0, tol): ours_with_outputs(*a))
            lsoda_s, lsoda = best_of(lambda a=(plant, t, inputs, x0, tol): control_response(
                *a[:4], "LSODA", a[4]["rtol"], a[4]["atol"]), repeat=1)
            print(f"{label}, {n} output points: LSODA {lsoda_s * 1e3:8.1f} ms | "
                  f"plant.simulate cold {cold * 1e3:8.1f} ms ({lsoda_s / cold:6.1f}x), "
                  f"warm {warm * 1e3:7.1f} ms ({lsoda_s / warm:6.1f}x; +out "
                  f"{lsoda_s / warm_out:6.1f}x), repeated {rep * 1e3:7.2f} ms "
                  f"({lsoda_s / rep:6.1f}x; +out {rep_out * 1e3:7.2f} ms, "
                  f"{lsoda_s / rep_out:6.1f}x)")
            compare(plant, ours, lsoda)
            rows.append((n, lsoda_s, cold, warm, rep, warm_out, rep_out))
    return rows
