"""Small synthetic plants with the structure of the real ones, for tests and examples.

They stand in when a plant is not available and let a test check the design machinery
against known answers (an integrator's crossover, a first-order lag's bandwidth). The
numbers are of the order of the shipped plants' linearizations, not fitted to them.
"""

from __future__ import annotations

import math

import control
import numpy as np

__all__ = ["ehsa_like", "fcu_like", "engine_like"]


def ehsa_like(velocity_gain: float = 0.5, resonance: float = 4000.0, damping: float = 0.3,
              solenoid_lag: float = 2e-3, compliance: float = 2e-7) -> control.StateSpace:
    """Integrating actuator: ``current`` [A] and ``load_force`` [N] -> ``piston_position``
    [m]. ``x = -Kv/s * w^2/(s^2 + 2 z w s + w^2) * 1/(tau s + 1) * i + c/s * F``: more current
    retracts (negative gain), the load force acts through a velocity compliance ``c``
    [m/(s N)] (a leaky valve lets the piston creep under load)."""
    w, z, tau = resonance, damping, solenoid_lag
    a = np.array([[0.0, 1.0, 0.0, 0.0],
                  [0.0, 0.0, 1.0, 0.0],
                  [0.0, -w**2, -2 * z * w, w**2],
                  [0.0, 0.0, 0.0, -1.0 / tau]])
    # states: position, velocity, acceleration, solenoid force (normalized)
    b = np.array([[0.0, 0.0], [0.0, compliance], [0.0, 0.0],
                  [-velocity_gain / tau, 0.0]])
    # velocity' = acceleration + c F; acceleration' = w^2 (u_f - v) - 2 z w a
    a[2, 1] = -w**2
    c = np.array([[1.0, 0.0, 0.0, 0.0]])
    return control.ss(a, b, c, np.zeros((1, 2)), inputs=["current", "load_force"],
                      outputs=["piston_position"],
                      states=["piston_position", "piston_velocity", "piston_acceleration",
                              "solenoid_state"], name="ehsa_like")


def fcu_like(static_gain: float = 1.5e-3, resonance: float = 2 * math.pi * 250.0,
             damping: float = 0.25, lag: float = 1.0 / 2000.0) -> control.StateSpace:
    """Spring-positioned valve: ``current`` [A] -> ``metering_valve_position`` [m], a
    static gain with a lightly damped second-order mode and a lag (type 0: a P
    controller leaves a steady error)."""
    w, z = resonance, damping
    g = control.tf([static_gain * w**2], [1.0, 2 * z * w, w**2]) * control.tf([1.0],
                                                                               [lag, 1.0])
    return control.ss(g, inputs=["current"], outputs=["metering_valve_position"],
                      name="fcu_like")


def engine_like(speed_gain: float = 3.7e4, spool_pole: float = 0.6,
                fast_pole: float = 26.0, torque_gain: float = 0.3) -> control.StateSpace:
    """Gas generator and free power turbine: ``fuel_flow`` [kg/s] and ``load_torque``
    [N m] -> ``pt_speed`` [rad/s], ``K/((s/p1 + 1)(s/p2 + 1))`` from fuel, a first-order
    droop from load torque."""
    p1, p2 = spool_pole, fast_pole
    a = np.array([[-p1, p1], [0.0, -p2]])
    b = np.array([[0.0, -torque_gain * 1e-3], [speed_gain * p2, 0.0]])
    c = np.array([[1.0, 0.0]])
    return control.ss(a, b, c, np.zeros((1, 2)), inputs=["fuel_flow", "load_torque"],
                      outputs=["pt_speed"], states=["pt_speed", "gas_generator_torque"],
                      name="engine_like")
