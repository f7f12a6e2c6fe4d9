"""Gas volumes (the plenums between components, and the combustor): mass, energy and
composition of a well-stirred volume.

Not in the seed (which connects components algebraically); the volumes are what make the
engine an explicit ODE with a torque imbalance during transients. Each volume carries its
pressure, its temperature and, where it holds combustion products, its fuel-air ratio;
the gas leaves at the volume's own state.
"""

from .thermo import burnt_mass_fraction, internal_energy_composition_slopes, smooth_floor

__all__ = ["gas_volume_rates", "plenum_mass"]


#: [K] the temperature the stored mass ``p V / (R T)`` divides by is floored smoothly here
#: (width 1 K), far below the modelled range, only to keep a run-down's division finite
MASS_TEMPERATURE_FLOOR = 50.0

def gas_volume_rates(p, T, volume, gas, inflows, outflow, heat=0.0, far=None):
    r"""Pressure, temperature and composition rates of a well-stirred gas volume
    ``(dp/dt [Pa/s], dT/dt [K/s], df/dt [1/s])``.

    Notes
    -----
    Mass, burnt-fuel mass and energy of the gas in the volume ``V`` (``m = p V / (R T)``,
    internal energy ``U = m e(T, f)``, ``e = h - R T``, sensible enthalpies from 298.15 K
    with the NASA-polynomial gas model; ``y = f / (1 + f)`` the burnt-fuel mass fraction)::

        dm/dt      = sum_i mdot_i - mdot_out
        d(m y)/dt  = sum_i mdot_i y_i - mdot_out y
        d(m e)/dt  = sum_i mdot_i h_i + Q - mdot_out h(T, f)

    solved for the states: ``m dy/dt = sum_i mdot_i (y_i - y)``, ``df/dt = (1 + f)^2
    dy/dt``, ``dT/dt = (dU/dt - e dm/dt - m (de/df) df/dt) / (m c_v)``, ``dp/dt = (R T
    dm/dt + m T (dR/df) df/dt + m R dT/dt) / V`` (``c_v = c_p - R``; ``de/df``, ``dR/df``
    from :func:`~plants.engine.thermo.internal_energy_composition_slopes`). At steady
    state the gas is at the mixing state of its inflows (one inflow: its temperature and
    composition), so the volume does not move an operating point; in a transient it
    stores ``m e`` exactly as the flows deliver it (the first law of the engine closes in
    transients too). The temperature in the mass is floored smoothly at 50 K (it
    divides; no effect at steady state, < 1e-5 K inside the modelled range).

    Parameters
    ----------
    p, T : SX
        Pressure [Pa] and temperature [K] of the gas (the volume's states).
    volume : float or SX
        [m^3].
    gas : SemiPerfectGas or PerfectGas
        The gas in the volume (at the composition ``far``).
    inflows : sequence of tuple
        ``(mdot [kg/s], h [J/kg], y [-])`` per inflow: mass flow, specific sensible
        enthalpy and burnt-fuel mass fraction (``y`` ignored when ``far`` is None).
    outflow : SX
        Mass flow leaving at the volume's state [kg/s].
    heat : SX
        Heat released in the volume [W] (the combustor's).
    far : SX or None
        The volume's fuel-air ratio state; None: a gas of fixed composition (air), no
        composition rate (returned as 0).
    """
    R = gas.R
    e = gas.enthalpy(T) - R * T
    cv = gas.specific_heat(T) - R
    T_mass = smooth_floor(T, MASS_TEMPERATURE_FLOOR, 1.0)
    mass = p * volume / (R * T_mass)
    dmdt = sum(m for m, _, _ in inflows) - outflow
    dUdt = sum(m * h for m, h, _ in inflows) + heat - outflow * (e + R * T)
    if far is None:
        dfdt, de_df, dR_df = 0.0, 0.0, 0.0
    else:
        y = burnt_mass_fraction(far)
        dfdt = (1.0 + far) ** 2 * sum(m * (yi - y) for m, _, yi in inflows) / mass
        de_df, dR_df = internal_energy_composition_slopes(T, far)
    dTdt = (dUdt - e * dmdt - mass * de_df * dfdt) / (mass * cv)
    dpdt = (R * T_mass * dmdt + mass * T_mass * dR_df * dfdt + mass * R * dTdt) / volume
    return dpdt, dTdt, dfdt


def plenum_mass(p, T, volume, R):
    """Gas mass in a plenum, ``m = p V / (R T)`` [kg]."""
    return p * volume / (R * T)
