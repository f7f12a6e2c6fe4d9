"""Spool dynamics (seed eqs 26-29)."""

__all__ = ["spool_acceleration", "friction_torque"]


def friction_torque(friction, omega):
    """Bearing and windage loss ``f omega`` [N m] (the ``f omega`` of eqs 26, 28)."""
    return friction * omega


def spool_acceleration(inertia, driving_torque, load_torque, friction, omega):
    """Angular acceleration of a spool [rad/s^2], seed eqs 26 and 28:

    .. math:: J \\dot\\omega = G_{turbine} - G_{load} - f \\omega

    With the turbines' own torques (``plants.engine.turbine``) instead of eqs 27, 29,
    which equate turbine and compressor work and so leave ``J dw/dt = -f w`` only.
    """
    return (driving_torque - load_torque - friction_torque(friction, omega)) / inertia
