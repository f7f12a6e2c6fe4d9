"""Conical poppet seat: the projected flow area (seed eqs 52-53)."""

import casadi as ca

from .smooth import smooth_positive


def conical_poppet_area(lift, seat_diameter, half_angle, smoothing):
    """Flow area [m^2] of a conical poppet lifted off a sharp seat.

    Notes
    -----
    Seed eqs 52-53 (garbled in the source): the gap normal to the cone is
    :math:`h = x\\sin\\theta`, the inner edge of the gap lies on the diameter
    :math:`d_{pp} = d_{pr} - 2x\\sin\\theta\\cos\\theta`, and the flow area is the
    lateral area of the frustum between the two edges,

    .. math:: A_{pr}(x) = \\pi\\,x\\sin\\theta\\,(d_{pr} - x\\sin\\theta\\cos\\theta),
              \\qquad A_{pr} = 0 \\text{ for } x \\le 0

    i.e. :math:`\\pi h (d_{pr} + d_{pp})/2`. The lift is made smoothly positive with
    :func:`~plants.elements.smooth.smooth_positive`, so a seated poppet keeps the
    area of a lift ``smoothing / 2``: a documented micro-leak.

    Parameters
    ----------
    lift : float or SX
        Poppet lift off the seat [m] (<= 0 seated).
    seat_diameter : float or SX
        Seat (sharp edge) diameter :math:`d_{pr}` [m].
    half_angle : float or SX
        Cone half angle :math:`\\theta` [rad].
    smoothing : float
        [m].
    """
    x = smooth_positive(lift, smoothing)
    h = x * ca.sin(half_angle)
    return ca.pi * h * (seat_diameter - h * ca.cos(half_angle))
