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
    u = np.repeat(plant.nominal_inputs()[:, None], t.size, axis=1)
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
