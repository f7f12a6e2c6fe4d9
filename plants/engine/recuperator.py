"""The counter-flow recuperator (heat exchanger between compressor delivery and PT exhaust).

Quasi-static: no metal heat capacity (its time constant of tens of seconds is outside the
control bandwidths studied here; documented in docs/plants/engine.md).
"""

__all__ = ["recuperator_heat_flow", "recuperator_cold_outlet_temperature",
           "recuperator_hot_outlet_temperature"]


def recuperator_heat_flow(effectiveness, cold_flow, cp_cold, T_cold_in, T_hot_in):
    """Heat passed from hot to cold side [W]: ``Q = eps mdot_c c_p (T_hot,in - T_cold,in)``.

    Notes
    -----
    Effectiveness on the cold side as the minimum-capacity side: ``mdot_a c_p <
    mdot_g c_pg`` always holds here (more gas than air, and ``c_pg > c_p``).
    """
    return effectiveness * cold_flow * cp_cold * (T_hot_in - T_cold_in)


def recuperator_cold_outlet_temperature(effectiveness, T_cold_in, T_hot_in):
    """Cold-side exit (combustor inlet) temperature ``T_3 = T_2 + eps (T_8 - T_2)`` [K]."""
    return T_cold_in + effectiveness * (T_hot_in - T_cold_in)


def recuperator_hot_outlet_temperature(T_hot_in, heat_flow, hot_flow, cp_hot):
    """Hot-side exit (exhaust) temperature, seed eq 35:
    ``T_9 = T_8 - Q / (mdot_g c_pg)``, i.e. ``T_8 - (T_3 - T_2) mdot c_p /
    (mdot_g c_pg)`` [K]. ``hot_flow`` must be positive (the caller floors it)."""
    return T_hot_in - heat_flow / (hot_flow * cp_hot)
