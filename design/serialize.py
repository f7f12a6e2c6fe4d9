"""JSON-ready dictionaries of designs: state-space matrices with names and sample times.

Non-finite numbers (a gain margin with no phase crossover) are written as the strings
``"inf"``, ``"-inf"``, ``"nan"`` so the output is strict JSON; :func:`ss_from_dict` and
:func:`number` read them back.
"""

from __future__ import annotations

import math

import control
import numpy as np

__all__ = ["ss_to_dict", "ss_from_dict", "design_to_dict", "clean", "number"]


def clean(value):
    """Recursively turn numpy scalars/arrays into lists and floats, non-finite into
    strings."""
    if isinstance(value, dict):
        return {str(k): clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return clean(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isfinite(v):
            return v
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    return value


def number(value) -> float:
    """Inverse of :func:`clean` for one number."""
    if isinstance(value, str):
        return float(value)
    return float(value)


def ss_to_dict(sys: control.StateSpace) -> dict:
    """``A, B, C, D`` (lists of rows), ``dt`` (0 for continuous), state/input/output
    names."""
    dt = sys.dt if sys.dt not in (None, True) else 0
    return clean({"A": np.asarray(sys.A).reshape(sys.nstates, sys.nstates),
                  "B": np.asarray(sys.B).reshape(sys.nstates, sys.ninputs),
                  "C": np.asarray(sys.C).reshape(sys.noutputs, sys.nstates),
                  "D": np.asarray(sys.D).reshape(sys.noutputs, sys.ninputs),
                  "dt": float(dt or 0.0), "states": list(sys.state_labels),
                  "inputs": list(sys.input_labels), "outputs": list(sys.output_labels)})


def ss_from_dict(d: dict) -> control.StateSpace:
    """Rebuild a ``StateSpace`` from :func:`ss_to_dict`."""
    n, m, p = len(d["states"]), len(d["inputs"]), len(d["outputs"])
    a = np.array(d["A"], dtype=float).reshape(n, n)
    b = np.array(d["B"], dtype=float).reshape(n, m)
    c = np.array(d["C"], dtype=float).reshape(p, n)
    dd = np.array(d["D"], dtype=float).reshape(p, m)
    return control.ss(a, b, c, dd, d["dt"] or 0, inputs=d["inputs"], outputs=d["outputs"],
                      states=d["states"] or None)


def design_to_dict(design) -> dict:
    """Everything needed to recompute a design's margins (see ``docs/design.md``)."""
    loop = design.loop
    ctrl = design.controller
    out = {
        "loop": loop.name,
        "operating_point": loop.operating_point,
        "plant_sign": loop.sign,
        "bias_A": loop.bias,
        "signals": {"actuator": loop.actuator, "output": loop.output,
                    "disturbance": loop.disturbance, "measurement": loop.measurement,
                    "reference": loop.reference},
        "ecu": loop.ecu.to_dict(),
        "sensor": None if loop.unity_sensor else loop.sensor.to_dict(),
        "plant": ss_to_dict(loop.plant),
        "sensor_model": ss_to_dict(loop.sensor_model()),
        "plant_discrete": ss_to_dict(loop.discrete_plant()),
        "controller": {
            **ctrl.to_dict(),
            "discretization": loop.ecu.discretization,
            "continuous": ss_to_dict(design.controller_continuous()),
            "discrete": ss_to_dict(design.controller_discrete()),
        },
        "initial_controller": design.initial.to_dict(),
        "loop_transfer": {"continuous": ss_to_dict(loop.loop_transfer(False)),
                          "discrete": ss_to_dict(loop.loop_transfer(True))},
        "metrics": design.metrics,
        "continuous_metrics": design.continuous_metrics,
        "spec": design.spec.to_dict(),
        "spec_table": [row.to_dict() for row in design.table],
        "all_met": design.met,
        "structures_tried": design.tried,
        "optimizer": design.optimizer,
        "notes": [
            "metrics and spec_table: exactly sampled loop (ZOH plant+sensor, "
            f"{loop.ecu.delay_samples}-sample computation delay, controller by "
            f"control.sample_system method={loop.ecu.discretization!r})",
            "continuous_metrics: delay+ZOH as a Pade approximation of order "
            f"{loop.ecu.pade_order} of {loop.ecu.equivalent_delay:g} s",
            "loop_transfer: error [V] -> measurement [V]; closes with negative feedback",
            "margins: control.stability_margins on control.frd of the loop on a dense "
            "grid; gain_margin_db is the gain-increase margin",
        ],
    }
    return clean(out)
