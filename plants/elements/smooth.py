"""Smooth replacements for ``abs`` and ``max(., 0)``.

Trim and linearization need derivatives everywhere; a kink at a closed land or a
centred spool makes Newton stall and the Jacobian meaningless there. These keep the
graph C-infinity with an error bounded by ``eps``.
"""

import casadi as ca


def smooth_abs(x, eps):
    """``sqrt(x**2 + eps**2)``: equals ``|x|`` to within ``eps``, smooth at 0.

    Parameters
    ----------
    x : float or casadi.SX
    eps : float
        Smoothing width, same unit as ``x`` (> 0).
    """
    return ca.sqrt(x * x + eps * eps)


def smooth_positive(x, eps):
    """``(x + sqrt(x**2 + eps**2)) / 2``: a smooth ``max(x, 0)``.

    Equals ``max(x, 0)`` to within ``eps/2`` (the largest error is at ``x = 0``) and is
    strictly positive, so an opening computed with it never closes exactly: the residual
    ``eps/2`` acts as a tiny underlap, documented wherever it is used.
    """
    return 0.5 * (x + ca.sqrt(x * x + eps * eps))
