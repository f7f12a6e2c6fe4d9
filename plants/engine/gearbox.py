"""Reduction gearbox between the power turbine and the output shaft (RGB)."""

__all__ = ["output_speed", "turbine_side_torque", "gearbox_loss"]


def output_speed(pt_speed, ratio):
    """Output shaft speed ``omega_out = omega_PT / i`` [rad/s]."""
    return pt_speed / ratio


def turbine_side_torque(output_torque, ratio, efficiency):
    """Torque the output load puts on the PT: ``G_out / (i eta_RGB)`` [N m]."""
    return output_torque / (ratio * efficiency)


def gearbox_loss(output_torque, pt_speed, ratio, efficiency):
    """Power lost in the gearbox ``G_out omega_out (1/eta_RGB - 1)`` [W]."""
    return output_torque * output_speed(pt_speed, ratio) * (1.0 / efficiency - 1.0)
