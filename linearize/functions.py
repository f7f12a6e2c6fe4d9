"""The compiled CasADi functions of a plant, cached per plant, and its Jacobians.

The base that trim, linearization and operating points share: each plant's functions are
built once (``f`` and ``h`` together, the symbolic Jacobians, the trim residuals) and kept
as long as the plant lives.
"""

from __future__ import annotations

import weakref

import casadi as ca
import numpy as np

from .errors import LinearizationError

__all__ = ["plant_functions", "evaluate", "jacobians_at", "scaled_system"]

_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def plant_functions(plant) -> dict:
    """The cache of compiled functions of ``plant`` (a dict kept while the plant lives;
    an empty throw-away dict for a plant that cannot be weakly referenced)."""
    template = getattr(plant, "_template", None)
    if template is not None and template.shared:
        # a plant on a shared graph (plants.model.Plant.with_values): one cache for all
        return template.functions
    try:
        return _CACHE.setdefault(plant, {})
    except TypeError:  # not weak-referenceable: no caching
        return {}


def evaluate(plant, x, u) -> tuple[np.ndarray, np.ndarray]:
    """``f`` and ``h`` of ``plant`` at ``(x, u)`` in one call of a cached CasADi function."""
    cache = plant_functions(plant)
    fh = cache.get("fh")
    if fh is None:
        fh = cache["fh"] = ca.Function("fh", [plant.x, plant.u, plant.p], [plant.f, plant.h])
    dx, y = fh(x, u, plant.parameter_vector)
    return np.asarray(dx).ravel(), np.asarray(y).ravel()


def _jacobian_function(plant) -> ca.Function:
    cache = plant_functions(plant)
    fn = cache.get("jacobians")
    if fn is None:
        x, u, p = plant.x, plant.u, plant.p
        fn = ca.Function("abcd", [x, u, p],
                         [ca.jacobian(plant.f, x), ca.jacobian(plant.f, u),
                          ca.jacobian(plant.h, x), ca.jacobian(plant.h, u)],
                         ["x", "u", "p"], ["A", "B", "C", "D"])
        cache["jacobians"] = fn
    return fn


def jacobians_at(plant, x, u, p=None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Dense ``A, B, C, D`` of ``plant`` at the state ``x`` and inputs ``u`` (SI arrays,
    plant order), checked against the declared ranges and for finiteness."""
    plant.check_state(x)  # declared ranges (plants.ranges), as every entry
    plant.check_inputs(None, base=u)
    p = plant.parameter_vector if p is None else p
    out = _jacobian_function(plant)(x, u, p)
    mats = tuple(np.array(m.full()) for m in out)
    for name, m in zip("ABCD", mats):
        if not np.all(np.isfinite(m)):
            raise LinearizationError(f"plant {plant.name!r}: the Jacobian {name} is not finite "
                                     f"at this operating point")
    return mats


def scaled_system(sys, scales, input_scales=None, output_scales=None):
    """The model in scaled coordinates ``z = x / scale`` (and scaled inputs/outputs)."""
    s = np.asarray(scales, dtype=float)
    su = np.ones(sys.ninputs) if input_scales is None else np.asarray(input_scales, float)
    sy = np.ones(sys.noutputs) if output_scales is None else np.asarray(output_scales, float)
    A = np.asarray(sys.A) * s[None, :] / s[:, None]
    B = np.asarray(sys.B) * su[None, :] / s[:, None]
    C = np.asarray(sys.C) * s[None, :] / sy[:, None]
    D = np.asarray(sys.D) * su[None, :] / sy[:, None]
    return A, B, C, D
