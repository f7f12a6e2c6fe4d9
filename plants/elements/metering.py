"""Contoured metering valve: orifice area against stroke (seed eq 59)."""

import casadi as ca

from .smooth import smooth_positive


def contoured_metering_area(position, bore_radius, quadratic, linear, max_position,
                            smoothing, minimum_area=0.0):
    """Flow area [m^2] of the contoured metering valve of the seed's Fig 9.

    Notes
    -----
    Seed eq 59: a contoured plug of radius :math:`r_{mv}(x)` withdraws from a bore of
    radius :math:`R`; the area is the annulus between them, constant once the contour
    ends at :math:`x_{mv,max}`:

    .. math:: A_{mv} = \\pi\\,(R^2 - r_{mv}^2),\\qquad
              r_{mv} = R - \\delta(\\xi),\\qquad
              \\delta(\\xi) = a\\,\\xi^2 + b\\,\\xi,\\qquad
              \\xi = \\min(\\max(x, 0),\\ x_{mv,max})

    so :math:`A_{mv} = \\pi\\,\\delta\\,(2R - \\delta)`. The seed gives
    :math:`r_{mv} = R - (0.0029\\,x^2 + 0.39\\,x)` without units; it is read in
    millimetres (:math:`r, R, x` in mm), i.e. in SI :math:`a = 2.9\\ \\mathrm{m^{-1}}`,
    :math:`b = 0.39`: a cone of about 21 deg half angle, slightly curved. The clamp is
    smooth (:func:`~plants.elements.smooth.smooth_positive` at both ends), so the area
    is differentiable everywhere and a seated valve passes the area of a
    ``smoothing / 2`` opening. ``minimum_area`` is a fixed bypass (a minimum-flow
    stop) added to the contoured area; it is not in the seed.

    Parameters
    ----------
    position : float or SX
        Metering valve stroke :math:`x_{mv}` [m] (0 = seated).
    bore_radius : float or SX
        :math:`R` [m].
    quadratic : float or SX
        :math:`a` [1/m] (0.0029 1/mm in the seed = 2.9 1/m).
    linear : float or SX
        :math:`b` (-) (0.39 in the seed).
    max_position : float or SX
        :math:`x_{mv,max}`, end of the contour [m].
    smoothing : float
        Smoothing width of the clamp [m].
    minimum_area : float or SX
        Minimum-flow bypass area [m^2].
    """
    xi = smooth_positive(position, smoothing) - smooth_positive(position - max_position,
                                                                smoothing)
    delta = quadratic * xi**2 + linear * xi
    return ca.pi * delta * (2.0 * bore_radius - delta) + minimum_area
