"""Combustion chamber: heat release and the energy and mass of its gas (seed eqs 16-19).

The seed's eq 17 is the steady energy balance. Here the chamber is a volume with
pressure, temperature and composition states (mass, energy and burnt-fuel conservation),
whose steady state is eq 17 and whose temperature (TIT) follows a fuel step within its
residence time of a few milliseconds.
"""

import casadi as ca

from .thermo import smooth_ceiling
from .volume import gas_volume_rates

__all__ = ["heat_release", "burnt_fuel_flow", "combustor_rates", "burning_fraction",
           "dissociation_fraction", "DISSOCIATION_LAW"]

#: Constants ``(A, Theta [K], k, m, p_ref [Pa])`` of :func:`dissociation_fraction`, fitted
#: (least squares, 90 points) to Cantera's HP equilibrium of n-dodecane / air
#: (nDodecane_Reitz mechanism) at combustor inlet 700-1450 K, 5-25 bar, fuel-air ratio
#: 0.01-0.068, flame temperatures above 1900 K (tests/test_flame_temperature.py).
DISSOCIATION_LAW = (496.3, 22425.0, 0.995, 0.339, 13.7e5)


def dissociation_fraction(T, equivalence_ratio, p):
    r"""Fraction of the fuel heat held back by dissociation of the products [-].

    Notes
    -----
    .. math:: \delta = A\, e^{-\Theta/T}\, \phi^k \,(p / p_{ref})^{-m}

    ``T`` the gas temperature [K], ``phi`` the equivalence ratio (fuel-air ratio over
    stoichiometric), ``p`` [Pa]; constants :data:`DISSOCIATION_LAW`. An equilibrium-limited
    heat release written as one correlation: at chemical equilibrium part of the CO2 and
    H2O stays dissociated (CO, H2, OH, O, H), more so hotter, richer and at lower
    pressure, and the flame temperature stays below that of complete combustion. Not in
    the seed. ``delta`` is 3e-5 at the design point (1463 K), 0.3 % at 2000 K, 4 % at
    2450 K (phi 0.6) and 19 % at 2800 K (stoichiometric); the fit is within 0.015 of the
    equilibrium deficit (0.03 above 2500 K). The heat it holds back is counted with the
    combustion loss (the model has no recombination in the turbines).
    """
    a, theta, k, m, p_ref = DISSOCIATION_LAW
    return a * ca.exp(-theta / T) * equivalence_ratio**k * (p / p_ref) ** (-m)


def heat_release(fuel_flow, heating_value, efficiency):
    """Heat released in the chamber, seed eq 16 times ``eta_cc``: ``Q = eta_cc mdot_f H_u``
    [W]."""
    return efficiency * fuel_flow * heating_value


def burnt_fuel_flow(fuel_flow, air_flow, stoichiometric_ratio, smoothing=1e-4):
    """Fuel that can burn with the air available [kg/s]: a smooth
    ``min(mdot_f, mdot_air / AFR_st)``.

    Not in the seed, whose eq 16 burns all the fuel: without this limit a combustor
    that loses its air (compressor stall) would heat its gas without bound. The
    smoothing (kg/s) is far below any lean-side fuel flow, so eq 16 holds exactly at
    every operating point with excess air (AFR > AFR_st).
    """
    return smooth_ceiling(fuel_flow, air_flow / stoichiometric_ratio, smoothing)


def combustor_rates(p, T, volume, gas, air_flow, air_enthalpy, fuel_flow, heat,
                    gas_flow_out, far=None, products_fraction=1.0):
    """Pressure, temperature and composition rates of the combustor gas [Pa/s, K/s, 1/s].

    Notes
    -----
    The combustor is a well-stirred gas volume
    (:func:`~plants.engine.volume.gas_volume_rates`) of combustion gas ``gas`` at fuel-air
    ratio ``far``, fed by the liner air (``y = 0``) and the fuel, of which the fraction
    ``products_fraction`` (the burning flame) forms products::

        dm/dt     = mdot_3 + mdot_f - mdot_4
        d(m y)/dt = products_fraction mdot_f - mdot_4 y
        dE/dt     = mdot_3 h_a(T_3) + eta_cc mdot_f H_u - mdot_4 h(T_4)       (E = m e(T, f))

    the fuel entering at the reference temperature of the sensible enthalpies (298.15 K,
    where the lower heating value ``H_u`` is defined). At steady state ``(mdot_3 +
    mdot_f) h(T_4) = mdot_3 h_a(T_3) + eta_cc mdot_f H_u``: the seed's eq 17 with the
    enthalpies of air and products, and ``f = mdot_f / mdot_3`` while the flame burns.

    Parameters
    ----------
    air_enthalpy : SX
        ``h_a(T_3)`` [J/kg], the sensible enthalpy of the liner air.
    far : SX or None
        The gas's fuel-air ratio state (None: fixed composition, no composition rate).

    Returns
    -------
    tuple
        ``(dp/dt, dT/dt, df/dt)``.
    """
    return gas_volume_rates(p, T, volume, gas,
                            [(air_flow, air_enthalpy, 0.0), (fuel_flow, 0.0, products_fraction)],
                            gas_flow_out, heat=heat, far=far)


def burning_fraction(fuel_flow, air_flow, flameout_fuel_air_ratio, band):
    """Fraction of the flame alive [-]: a smooth step from 0 (flamed out) to 1 (burning)
    over ``band`` in fuel-air ratio around the lean extinction limit,
    ``(1 + tanh((FAR - FAR_lean) / band)) / 2``, ``FAR = mdot_f / mdot_air``.

    Not in the seed. Below the weak-extinction fuel-air ratio the flame cannot hold and
    the heat release (eq 16) stops; the gate is a function of the present mixture only
    (no relight hysteresis, no igniter: combustion resumes as soon as the mixture is rich
    enough again). ``air_flow`` must be floored by the caller (it divides).
    """
    far = fuel_flow / air_flow
    return 0.5 * (1.0 + ca.tanh((far - flameout_fuel_air_ratio) / band))
