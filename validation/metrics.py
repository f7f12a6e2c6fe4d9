"""Time-response metrics shared by the seed reproduction, the closed-loop checks and the
comparison with measured data."""

from __future__ import annotations

import numpy as np

__all__ = ["overshoot_duration", "travel_time", "peak_speed"]


def overshoot_duration(t, y, final: float | None = None) -> float:
    """Duration [s] of the first overshoot of a rising step response: from the first
    instant ``y`` exceeds its final value to the first instant after that at which it is
    back below it (seed Fig 10's "overshoot of about 2 ms duration"); 0 when it never
    exceeds it. ``final`` defaults to the last sample."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    final = float(y[-1]) if final is None else float(final)
    above = y > final
    if not above.any():
        return 0.0
    up = int(np.argmax(above))
    down = np.flatnonzero(~above[up:])
    if down.size == 0:
        return float(t[-1] - t[up])
    return float(t[up + down[0]] - t[up])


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
