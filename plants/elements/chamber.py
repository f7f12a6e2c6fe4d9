"""Compressible hydraulic chamber (seed eqs 42, 50, 55, 56, 65, 66)."""


def chamber_volume(dead_volume, area, displacement):
    """Chamber volume with a moving boundary [m^3]: ``V = V0 + A * x``.

    ``area`` is signed: positive when the displacement enlarges the chamber.
    """
    return dead_volume + area * displacement


def chamber_pressure_rate(bulk_modulus, volume, net_inflow, volume_rate=0.0):
    """Pressure rate of a chamber [Pa/s].

    Notes
    -----
    Continuity with a constant bulk modulus (seed eqs 42, 50, 55, 56, 65, 66 in the form
    :math:`\\sum Q - A\\,\\dot x = (V/B)\\,\\dot p`):

    .. math:: \\dot p = \\frac{B}{V}\\left(\\sum Q_{in} - \\sum Q_{out} - \\dot V\\right)

    Parameters
    ----------
    bulk_modulus : float
        Effective bulk modulus [Pa].
    volume : float or SX
        Current volume [m^3] (> 0).
    net_inflow : float or SX
        Sum of inflows minus outflows [m^3/s].
    volume_rate : float or SX
        dV/dt from moving boundaries [m^3/s].
    """
    return bulk_modulus / volume * (net_inflow - volume_rate)
