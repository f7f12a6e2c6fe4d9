"""Spool dynamics (seed eqs 26-29)."""

from ..elements.smooth import smooth_positive
from .load import one_way_factor

__all__ = ["spool_acceleration", "friction_torque", "SPOOL_STANDSTILL_SPEED"]

#: [rad/s] below about this speed a decelerating net torque fades (static friction holds
#: a spool at rest); 1 rad/s is 0.04 % of the slowest rated spool speed, so the factor is
#: 1 to machine precision at any running speed (above 20 rad/s)
SPOOL_STANDSTILL_SPEED = 1.0
#: [N m] width of the smooth split of the net torque into its driving and braking parts
TORQUE_SPLIT_WIDTH = 1e-3


def friction_torque(friction, omega):
    """Bearing and windage loss ``f omega`` [N m] (the ``f omega`` of eqs 26, 28)."""
    return friction * omega


def spool_acceleration(inertia, driving_torque, load_torque, friction, omega,
                       standstill_speed=SPOOL_STANDSTILL_SPEED):
    """Angular acceleration of a spool [rad/s^2], seed eqs 26 and 28:

    .. math:: J \\dot\\omega = (G)^+ - (-G)^+ \\tanh(\\omega / \\omega_0), \\quad
              G = G_{turbine} - G_{load} - f \\omega

    With the turbines' own torques (``plants.engine.turbine``) instead of eqs 27, 29,
    which equate turbine and compressor work and so leave ``J dw/dt = -f w`` only.
    The braking part of the net torque fades near standstill
    (:func:`~plants.engine.load.one_way_factor` at ``omega_0 = standstill_speed``): a
    spool at rest is held by its bearings' static friction against the small reverse
    torque of a forward-flow gas path model whose flow has collapsed, so a run-down
    comes to rest instead of being turned backwards. ``(x)^+`` is
    :func:`~plants.elements.smooth.smooth_positive` (width 1e-3 N m); the two parts sum
    to ``G`` exactly whenever the factor is 1, i.e. at any running speed.
    """
    net = driving_torque - load_torque - friction_torque(friction, omega)
    braking = smooth_positive(-net, TORQUE_SPLIT_WIDTH)
    return (net + braking - braking * one_way_factor(omega, standstill_speed)) / inertia
