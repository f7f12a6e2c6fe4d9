"""Proportional solenoid (seed eqs 44-45 for the FCU; sec. 5 and [5] for the EHSA)."""

from .smooth import smooth_positive


def proportional_solenoid_force(current, force_gain, dead_current=0.0):
    """Magnetic force [N] of a stroke-controlled proportional solenoid.

    Notes
    -----
    A proportional solenoid is built so that over its working stroke the force does not
    depend on the armature position (the flat part of its force-stroke curve), only on
    the current: :math:`F_M(i) = k_i\\,(i - i_0)` for :math:`i > i_0`. The seed writes
    :math:`F_c(i)` (eq 44) without giving it; the measured current-displacement relation
    of [5] is not public, so the gain is a parameter (see the plant's parameter page).
    Below the dead current the force is zero; the smooth transition keeps the graph
    differentiable.

    Parameters
    ----------
    current : float or SX
        Coil current [A].
    force_gain : float
        [N/A].
    dead_current : float
        Current below which the solenoid gives no force [A].
    """
    return force_gain * smooth_positive(current - dead_current, 1e-3)


def first_order_lag_rate(target, value, time_constant):
    """``d(value)/dt = (target - value) / tau``: the lag of the magnetic force behind the
    current (eddy currents, coil inductance against the driver), [unit of value / s]."""
    return (target - value) / time_constant
