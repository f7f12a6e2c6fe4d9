"""Translational mechanics: spring with preload and the mass-spring-damper
(seed eqs 43, 44, 57, 67, 72)."""


def spring_force(stiffness, preload, compression):
    """Spring force [N] ``F = F0 + k * x``, ``x`` the compression beyond the preload state."""
    return preload + stiffness * compression


def mass_spring_damper_acceleration(mass, applied_force, damping, velocity, stiffness=0.0,
                                    preload=0.0, compression=0.0):
    """Acceleration [m/s^2] of a body on a spring and viscous friction.

    Notes
    -----
    .. math:: m\\ddot x = F - f\\,\\dot x - (F_0 + k\\,x_k)

    (seed eqs 43, 44, 57, 67, 72), with ``applied_force`` the sum of pressure, solenoid,
    load and contact forces in the direction of positive ``velocity``, and ``compression``
    the spring's compression measured so that it opposes positive motion.

    Parameters
    ----------
    mass : float
        [kg] (> 0).
    applied_force : float or SX
        [N].
    damping : float
        Viscous friction coefficient [N s/m].
    velocity : float or SX
        [m/s].
    stiffness, preload : float
        Spring [N/m] and its force at zero compression [N], positive when it opposes
        positive motion (a spring that pushes the body forward has a negative preload).
    compression : float or SX
        [m].
    """
    return (applied_force - damping * velocity
            - spring_force(stiffness, preload, compression)) / mass
