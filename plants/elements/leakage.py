"""Laminar leakage through clearances (the seed neglects it; see docs/plants/elements.md)."""

import casadi as ca


def annular_leakage(diameter, radial_clearance, length, dynamic_viscosity, pressure_drop,
                    eccentricity=0.0):
    """Laminar flow through a concentric (or eccentric) annular clearance [m^3/s].

    Notes
    -----
    .. math:: Q = \\frac{\\pi d c^3}{12 \\mu L}(1 + 1.5\\,\\varepsilon^2)\\,\\Delta p

    Not in the seed, which neglects clearance losses (sec. 4); needed because a
    critically centred spool without leakage leaves the null chamber pressures
    undetermined (a singular trim).

    Parameters
    ----------
    diameter : float
        Spool or piston diameter [m].
    radial_clearance : float
        [m].
    length : float
        Sealing length [m].
    dynamic_viscosity : float
        [Pa s].
    pressure_drop : float or SX
        [Pa], positive gives positive flow.
    eccentricity : float
        Relative eccentricity 0..1 (-).
    """
    return (ca.pi * diameter * radial_clearance**3 / (12.0 * dynamic_viscosity * length)
            * (1.0 + 1.5 * eccentricity**2) * pressure_drop)


def laminar_leakage(coefficient, pressure_drop):
    """Lumped laminar leakage ``Q = G * dp`` [m^3/s], ``G`` in m^3/(s Pa) (e.g. a pump's
    internal leakage ``1/R_L`` of seed eq 38, or a piston seal)."""
    return coefficient * pressure_drop
