"""Engine performance figures (seed eqs 36-37)."""

from .thermo import smooth_floor

__all__ = ["shaft_power", "thermal_efficiency", "specific_fuel_consumption",
           "air_fuel_ratio"]


def shaft_power(output_torque, output_speed):
    """Output shaft power ``P = G_out omega_out`` [W] (seed eq 36 at the output shaft, net
    of the gearbox loss)."""
    return output_torque * output_speed


def thermal_efficiency(power, heat_added):
    """Seed eq 37: ``eta_th = P / Q_add`` with ``Q_add = mdot_f H_u`` (eq 16); the heat is
    floored smoothly at 1 W so that zero fuel gives zero, not NaN."""
    return power / smooth_floor(heat_added, 1.0, 0.1)


def specific_fuel_consumption(fuel_flow, power):
    """``SFC = mdot_f / P`` [kg/J], with the power floored smoothly at 1 kW (a flag, not a
    NaN, at zero power)."""
    return fuel_flow / smooth_floor(power, 1000.0, 100.0)


def air_fuel_ratio(air_flow, fuel_flow):
    """``AFR = mdot_a / mdot_f`` (the abscissa of seed Figs 2-3); fuel floored smoothly at
    1e-5 kg/s."""
    return air_flow / smooth_floor(fuel_flow, 1e-5, 1e-6)
