"""Fixed-displacement pump with internal leakage (seed eq 38)."""

import casadi as ca

from .leakage import laminar_leakage


def fixed_displacement_pump_flow(displacement, speed, leakage_conductance, pressure_rise):
    """Delivered flow [m^3/s] of a fixed-displacement (gear) pump.

    Notes
    -----
    Seed eq 38, :math:`Q_1 = V_g n - p_1/R_L`, with the speed in rad/s and the
    displacement per revolution:

    .. math:: Q_1 = V_g\\,\\frac{\\omega}{2\\pi} - \\frac{1}{R_L}\\,(p_1 - p_o)

    The leakage (slip) is laminar, :func:`~plants.elements.leakage.laminar_leakage` with
    :math:`G = 1/R_L`, and driven by the pressure rise across the pump (outlet minus
    inlet): the seed's :math:`p_1` is read as a gauge pressure over the pump inlet.

    Parameters
    ----------
    displacement : float or SX
        Geometric displacement per revolution :math:`V_g` [m^3] (per rev).
    speed : float or SX
        Shaft speed :math:`\\omega` [rad/s].
    leakage_conductance : float or SX
        :math:`1/R_L` [m^3/(s Pa)].
    pressure_rise : float or SX
        Outlet minus inlet pressure [Pa].
    """
    return (displacement * speed / (2.0 * ca.pi)
            - laminar_leakage(leakage_conductance, pressure_rise))
