"""Time-response metrics shared by the seed reproduction, the closed-loop checks and the
comparison with measured data."""

from __future__ import annotations

import numpy as np

__all__ = ["overshoot_duration", "travel_time", "peak_speed"]


def overshoot_duration(t, y, final: float | None = None, band: float = 0.0) -> float:
    """Total time [s] a response spends above its final value (plus ``band``, a fraction
    of the step size) after first crossing it; 0 when it never overshoots.

    ``final`` defaults to the last sample. The step size is ``final - y[0]``.
    """
    t, y = np.asarray(t, float), np.asarray(y, float)
    final = float(y[-1]) if final is None else float(final)
    step = final - float(y[0])
    if step == 0:
        return 0.0
    above = (y - final) * np.sign(step) > abs(step) * band
    if not np.any(above):
        return 0.0
    dt = np.diff(t)
    # count each interval by the fraction of its ends that are above (trapezoid of the mask)
    return float(np.sum(dt * 0.5 * (above[1:].astype(float) + above[:-1].astype(float))))


def travel_time(t, y, target: float) -> float:
    """First time [s] ``y`` reaches ``target`` from its initial side; ``inf`` if never."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    side = np.sign(target - y[0])
    reached = (y - target) * side >= 0
    if not np.any(reached):
        return float("inf")
    k = int(np.argmax(reached))
    if k == 0:
        return float(t[0])
    # linear interpolation within the crossing interval
    y0, y1 = y[k - 1], y[k]
    frac = (target - y0) / (y1 - y0) if y1 != y0 else 1.0
    return float(t[k - 1] + frac * (t[k] - t[k - 1]))


def peak_speed(t, y) -> float:
    """Largest |dy/dt| by finite differences [unit of y / s]."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    return float(np.max(np.abs(np.diff(y) / np.diff(t))))
