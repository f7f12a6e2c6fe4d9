"""Direct-acting pressure relief valve, quasi-static (the seed lists it, Fig 4, eq 42)."""

from .smooth import smooth_positive


def relief_valve_area(pressure_drop, cracking_pressure, area_gradient, smoothing):
    """Flow area [m^2] of a direct-acting relief valve whose poppet is massless.

    Notes
    -----
    The seed names a relief flow :math:`Q_{rv}` (eq 42) without giving its law. A
    direct-acting poppet lifts in proportion to the overpressure beyond its cracking
    pressure (spring rate over poppet area), so its flow area is

    .. math:: A_{rv} = \\frac{\\partial A}{\\partial p}\\,
              \\max(0,\\ \\Delta p - \\Delta p_{crack})

    with the smooth ``max`` of :func:`~plants.elements.smooth.smooth_positive` (a closed
    valve keeps the area ``area_gradient * smoothing / 2``). Its flow is the orifice law,
    :func:`~plants.elements.orifice.orifice_flow`. The poppet's own dynamics are far
    faster than the circuit's and are not modelled.

    Parameters
    ----------
    pressure_drop : float or SX
        Inlet minus outlet pressure [Pa].
    cracking_pressure : float or SX
        Pressure drop at which the valve starts to open [Pa].
    area_gradient : float or SX
        Opening area per pascal of overpressure [m^2/Pa].
    smoothing : float
        Smoothing width of the opening [Pa].
    """
    return area_gradient * smooth_positive(pressure_drop - cracking_pressure, smoothing)
