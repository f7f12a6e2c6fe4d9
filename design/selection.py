"""Min/max selection of the engine governor and its limiters: the law written once.

Every loop ``k`` (the PT-speed governor first, then the limiters: TIT, HP speed, PT top
speed) proposes a fuel demand ``w_k = w_0 + kp_k e_k + q_k (+ d_k e_k)``, with
``e_k = sense_k (target_k - measured_k)``; the lowest proposal wins (each limiter may only
take fuel away); then the highest of that and the minimum loops ``j`` (the HP-speed
minimum, the ground-idle governor: it may only add fuel), bounded by the acceleration and
deceleration schedules and clamped to the fuel limits::

    w = clamp(max(w_dec, min(w_acc, max(min_k w_k, max_j w_j))), w_min, w_max)
    w_acc = (Wf/P3)_acc(N_c) P3 sqrt(theta),   w_dec = (Wf/P3)_dec(N_c) P3 / sqrt(theta),
    N_c = N_HP / sqrt(theta),   theta = T1 / 288.15 K

The integrators move at ``dq_k/dt = ki_k e_k + (w - w_k) / T_t`` on the selected loop
(back-calculation: its proposal is the demand) and ``ki_k e_k + (w - w_0 - q_k) / T_t`` on
the others, which track the delivered demand so that each stands above it by its own
proportional headroom and takes over bumplessly; when the acceleration schedule bounds
the demand, the selected loop tracks it too (it then stands ``kp e`` above the schedule,
so the schedule governs an acceleration until the error is small; back-calculating it
against the schedule would pull its integral down by ``kp e``). Against the deceleration
schedule and the fuel limits the selected loop back-calculates.

The governor's gains may be scheduled (:class:`GovernorGainSchedule`, the shipped
governor): ``kp_0, ki_0`` interpolated linearly in the sensed corrected HP speed ``N_c``
(clamped at the table's ends, as :class:`design.scheduling.GainSchedule` does) and
multiplied by :func:`corrected_gain_factor` ``1 / sqrt(theta)``, i.e. the table's gains
act on the corrected PT-speed error ``(N_ref - N) / sqrt(theta)``
(:func:`design.governor.corrected_schedule_controller`). The integrator state ``q`` is the
integral's fuel contribution [kg/s] (``dq/dt = ki e``, not ``ki`` times an integrated
error), so a gain change moves only the rates, never ``q``: the transfer between gains
is bumpless, and since the interpolation is continuous in ``N_c`` so is the proportional
term (the demand does not jump when ``N_c`` crosses a breakpoint).

The limiters see sensors, not the engine: each measured signal may pass a first-order
lag (:func:`sensor_lag_rate`; discrete: :func:`sensor_lag_update`, the exact sampled lag),
and, where its time constant is known (the TIT thermocouple), be compensated by a
lead-lag (:func:`compensated_sensor`), the ECU's thermocouple compensation; their states
belong to the selection. :func:`selection_graph` wires sensors, schedules
and the selection for both forms: the continuous block
(:class:`design.governor.LimiterSelection`) uses its rates as its right-hand side; the
discrete ECU law (:class:`design.ecu_law.LimiterSelectionLaw`) steps ``q + T dq/dt`` each
sample, with the Tustin direct term ``d_k = ki_k T / 2``, and the sensors by their exact
update.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from plants.engine.corrected import REFERENCE_TEMPERATURE, temperature_ratio

__all__ = ["min_max_selection", "selection_graph", "sensor_lag_rate", "sensor_lag_update",
           "compensated_sensor", "compensator_update", "GovernorGainSchedule",
           "corrected_gain_factor",
           "SELECTED_LABELS", "STANDARD_LOOPS", "STANDARD_TEMPERATURE"]

STANDARD_TEMPERATURE = REFERENCE_TEMPERATURE


def corrected_gain_factor(inlet_temperature):
    """``1 / sqrt(theta)``, ``theta = T_1 / 288.15 K`` (``T_1`` [K]; a number or a CasADi
    expression): the factor that turns the PT-speed error into the corrected error
    ``(N_ref - N) / sqrt(theta)`` the scheduled governor's table gains act on
    (:func:`design.governor.corrected_gain_factor`, where the choice is argued)."""
    theta = temperature_ratio(inlet_temperature)
    if isinstance(theta, (ca.SX, ca.MX)):
        return 1.0 / ca.sqrt(theta)
    return 1.0 / math.sqrt(float(theta))


@dataclass(frozen=True)
class GovernorGainSchedule:
    """The governor's PI gains against corrected HP speed (the shipped governor).

    Attributes
    ----------
    speeds : tuple of float
        Increasing corrected HP speed breakpoints ``N_c = N_HP / sqrt(theta)`` [rad/s].
    kp, ki : tuple of float
        The table's gains there [kg/s per rad/s, kg/s per rad] (ISA-day values: they act
        on the corrected PT-speed error, :func:`corrected_gain_factor`).
    source : str
        Where the table came from (an artifact's path, a design function).

    Notes
    -----
    The gains at ``N_c`` and ``T_1`` are ``k(clamp(N_c)) / sqrt(theta)``: linear between
    breakpoints, held at the end values outside them (the interpolation and clamping of
    :class:`design.scheduling.GainSchedule`: scipy ``RegularGridInterpolator`` on the
    clamped point, CasADi ``interpolant('linear')``), as
    :func:`design.governor.corrected_schedule_controller` reads the design's schedule.
    """

    speeds: tuple
    kp: tuple
    ki: tuple
    source: str = ""

    def __post_init__(self):
        n = np.asarray(self.speeds, dtype=float)
        if n.ndim != 1 or n.size < 2 or not np.all(np.diff(n) > 0):
            raise ValueError("governor gain schedule: two or more increasing corrected "
                             "HP speeds are needed")
        for name in ("kp", "ki"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != n.shape or not np.all(np.isfinite(v)):
                raise ValueError(f"governor gain schedule: {name} needs one finite value "
                                 f"per breakpoint ({n.size})")
        object.__setattr__(self, "speeds", tuple(float(v) for v in n))
        object.__setattr__(self, "kp", tuple(float(v) for v in self.kp))
        object.__setattr__(self, "ki", tuple(float(v) for v in self.ki))

    @classmethod
    def from_gain_schedule(cls, gs, source: str = "") -> GovernorGainSchedule:
        """The table of a :class:`design.scheduling.GainSchedule` over
        ``corrected_hp_speed`` (:func:`design.governor.corrected_governor_schedule`)."""
        if list(gs.variables) != ["corrected_hp_speed"] or gs.structure != "pi":
            raise ValueError("governor gain schedule: a PI schedule over "
                             "corrected_hp_speed is needed (got "
                             f"{gs.structure} over {', '.join(gs.variables)})")
        return cls(tuple(gs.axes[0]), tuple(gs.gains["kp"]), tuple(gs.gains["ki"]),
                   source or f"schedule of loop {gs.loop!r}")

    def table_gains(self, corrected_speed):
        """``(kp, ki)`` of the table at the (clamped) corrected HP speed [rad/s]: floats
        for a number, CasADi expressions for a symbol."""
        lo, hi = self.speeds[0], self.speeds[-1]
        if isinstance(corrected_speed, (ca.SX, ca.MX)):
            nc = ca.fmin(ca.fmax(corrected_speed, lo), hi)
            grid = [list(self.speeds)]
            return tuple(ca.interpolant(f"governor_{k}", "linear", grid,
                                        list(getattr(self, k)))(nc) for k in ("kp", "ki"))
        nc = min(max(float(corrected_speed), lo), hi)
        return tuple(float(np.interp(nc, self.speeds, getattr(self, k))) for k in ("kp", "ki"))

    def gains(self, corrected_speed, inlet_temperature):
        """``(kp, ki)`` acting on the PT-speed error at corrected HP speed [rad/s] and
        engine-face temperature ``T_1`` [K]: the table's times
        :func:`corrected_gain_factor`."""
        f = corrected_gain_factor(inlet_temperature)
        kp, ki = self.table_gains(corrected_speed)
        return kp * f, ki * f

    def clamped(self, corrected_speed) -> bool:
        """Whether a corrected HP speed lies outside the table (its gains held)."""
        return not self.speeds[0] <= float(corrected_speed) <= self.speeds[-1]

    def to_dict(self) -> dict:
        return {"variable": "corrected_hp_speed", "unit": "rad/s",
                "speeds": list(self.speeds), "kp": list(self.kp), "ki": list(self.ki),
                "acts_on": "corrected PT-speed error (N_ref - N) / sqrt(T1 / 288.15 K)",
                "interpolation": "linear, clamped at the end breakpoints",
                "source": self.source}

    @classmethod
    def from_dict(cls, d: dict) -> GovernorGainSchedule:
        return cls(tuple(d["speeds"]), tuple(d["kp"]), tuple(d["ki"]),
                   str(d.get("source", "")))


def sensor_lag_rate(filtered, measured, time_constant: float):
    """First-order sensor ``d y_s / dt = (y - y_s) / tau`` (``tau`` [s] > 0)."""
    return (measured - filtered) / time_constant


def sensor_lag_update(filtered, measured, time_constant: float, sample_time: float):
    """The same lag sampled exactly with the measurement held over the sample:
    ``y_s+ = y_s + (1 - exp(-T / tau)) (y - y_s)``."""
    return filtered + (1.0 - math.exp(-sample_time / time_constant)) * (measured - filtered)


def compensated_sensor(sensed, lagged, time_constant: float, compensated_time_constant: float):
    """Sensor lag compensation, the lead-lag ``(tau s + 1) / (tau_c s + 1)`` on the sensor's
    output ``y_s``: ``z = r y_s + (1 - r) v`` with ``r = tau / tau_c`` and ``v`` the lag of
    ``y_s`` at ``tau_c`` (the sensor ``1 / (tau s + 1)`` becomes ``1 / (tau_c s + 1)``
    when ``tau`` is the sensor's)."""
    r = time_constant / compensated_time_constant
    return r * sensed + (1.0 - r) * lagged


def compensator_update(lagged, sensed, measured, time_constant: float,
                       compensated_time_constant: float, sample_time: float):
    """The compensator's lag ``v`` (``dv/dt = (y_s - v) / tau_c``) one sample on, exactly,
    with the sensor ``y_s`` (at ``sensed`` before the sample) itself relaxing towards the
    held ``measured``: with ``e_y = y_s - y``, ``e_v = v - y``,
    ``e_v+ = e_v exp(-T/tau_c) + e_y tau / (tau - tau_c) (exp(-T/tau) - exp(-T/tau_c))``
    (``tau != tau_c``), so that sensor and compensator sample the lag ``1 / (tau_c s + 1)``
    exactly (a plain update of ``v`` errs by ``O(T / tau_c)``, which the lead's gain
    ``tau / tau_c`` multiplies)."""
    tau, tau_c, dt = time_constant, compensated_time_constant, sample_time
    if abs(tau - tau_c) < 1e-9 * tau:
        raise ValueError("compensator: the compensated time constant equals the sensor's")
    a, a_c = math.exp(-dt / tau), math.exp(-dt / tau_c)
    return measured + (lagged - measured) * a_c + (sensed - measured) * tau / (tau - tau_c) \
        * (a - a_c)


def min_max_selection(gains, ref, meas, limits, q, *, bias, fuel_min, fuel_max,
                      tracking_time, direct=None, accel=None, decel=None, raising=None):
    """The selection's delivered demand, selected loop and integrator rates.

    Parameters
    ----------
    gains : sequence of (kp, ki, sense[, kind])
        Per loop, the governor first (``kind``: see ``raising``).
    ref : SX
        PT-speed reference [rad/s] (the governor's target).
    meas, limits : sequence of SX
        Measured signal of every loop; the limit of every limiter (loops 1...).
    q : SX
        Integrator states, one per loop [kg/s].
    bias, fuel_min, fuel_max : float
        ``w_0`` and the fuel limits [kg/s].
    tracking_time : float
        ``T_t`` [s].
    direct : sequence of float, optional
        Extra proportional gain on each loop's error (the discrete law's Tustin term).
    accel, decel : SX, optional
        The acceleration schedule's maximum and the deceleration schedule's minimum fuel
        flow [kg/s] (none: unbounded).
    raising : sequence of bool, optional
        Per loop: True for a minimum loop (max-selected: it may only add fuel; the
        governor, loop 0, may not be one).

    Returns
    -------
    w_out, index, rates : SX
        Delivered fuel demand [kg/s], the selected loop (0 the governor, ``n`` the
        acceleration schedule, ``n + 1`` the deceleration schedule, for ``n`` loops),
        ``dq/dt``.
    """
    n = len(gains)
    direct = [0.0] * n if direct is None else list(direct)
    errors, demands = [], []
    for k, g in enumerate(gains):
        kp, sense = g[0], g[2]
        target = ref if k == 0 else limits[k - 1]
        e = sense * (target - meas[k])
        errors.append(e)
        demands.append(bias + kp * e + q[k] + direct[k] * e)
    raising = [False] * n if raising is None else [bool(r) for r in raising]
    if raising[0]:
        raise ValueError("min_max_selection: the governor (loop 0) cannot be a minimum loop")
    lowest = demands[0]
    for k in range(1, n):
        if not raising[k]:
            lowest = ca.fmin(lowest, demands[k])
    chosen = lowest
    for k in range(1, n):
        if raising[k]:
            chosen = ca.fmax(chosen, demands[k])
    bounded = chosen
    if accel is not None:
        bounded = ca.fmin(bounded, accel)
    if decel is not None:
        bounded = ca.fmax(bounded, decel)
    w_out = ca.fmin(ca.fmax(bounded, fuel_min), fuel_max)
    loop = ca.SX(0)
    for k in range(1, n):
        if not raising[k]:
            loop = ca.if_else(demands[k] <= lowest + 1e-12, ca.SX(k), loop)
    for k in range(1, n):
        if raising[k]:
            wins = ca.logic_and(demands[k] > lowest + 1e-12, demands[k] >= chosen - 1e-12)
            loop = ca.if_else(wins, ca.SX(k), loop)
    index = loop
    if accel is not None:
        index = ca.if_else(chosen > accel + 1e-12, ca.SX(n), index)
    if decel is not None:
        index = ca.if_else(decel > ca.fmin(chosen, accel) + 1e-12 if accel is not None
                           else decel > chosen + 1e-12, ca.SX(n + 1), index)
    # the acceleration schedule bounds the demand: every integrator tracks it (the
    # selected loop too: back-calculating it against the bound would pull its integral
    # down by its proportional term, and after the bound releases the loop would crawl
    # back at ki e; tracking keeps it standing above the bound by kp e, so that the
    # schedule governs the acceleration until the error is small)
    bounded = (ca.logic_and(chosen > accel + 1e-12, ca.fabs(w_out - accel) < 1e-12)
               if accel is not None else ca.SX(0))
    rates = ca.vertcat(*[gains[k][1] * errors[k] + ca.if_else(
        ca.logic_and(loop == k, ca.logic_not(bounded)), (w_out - demands[k]) / tracking_time,
        (w_out - bias - q[k]) / tracking_time) for k in range(n)])
    return w_out, index, rates


#: the standard loops of design.engine_outer_loop, in the selection's order
STANDARD_LOOPS = ("governor", "tit_limiter", "hp_speed_limiter", "pt_speed_limiter",
                  "hp_speed_minimum")
#: the ``selected`` output's values for the standard loops (:data:`STANDARD_LOOPS`), then
#: the acceleration and deceleration schedules
SELECTED_LABELS = ("governor", "TIT limiter", "HP-speed limiter", "PT-speed limiter",
                   "HP-speed minimum (idle governor)",
                   "acceleration schedule", "deceleration schedule")


def selection_graph(sel, x, u, *, sample_time: float | None = None, direct=None,
                    direct_per_ki: float | None = None):
    """Sensors, schedules and the min/max selection of ``sel`` as one CasADi graph.

    Parameters
    ----------
    sel : design.governor.LimiterSelection
        Its ``names``, ``loops``, ``loop_signals``, ``signal_names``, ``sensors``
        (signal -> time constant), ``schedules`` (or None), ``bias``, ``fuel_limits``,
        ``tracking_time``.
    x : SX
        States: the integrators (one per loop), then the sensor outputs (one per lagged
        signal, in ``signal_names`` order), then the compensators' lags (one per
        compensated signal, ``sel.compensation``: signal -> ``tau_c``).
    u : SX
        Inputs in ``sel.input_names`` order: reference, raw signals, limits.
    sample_time : float, optional
        None: the continuous form (returns ``dx/dt``); else the discrete form (returns
        ``x`` at the next sample; the sensors updated first, the law on their new value).
    direct : sequence of float, optional
        The discrete law's direct terms (:func:`min_max_selection`).
    direct_per_ki : float, optional
        Instead of ``direct``: each loop's direct term is this times its (possibly
        scheduled) ``ki`` (the Tustin ``T / 2``).

    Returns
    -------
    dx_or_next, w_out, index : SX
    """
    names, sigs = list(sel.names), list(sel.signal_names)
    nq = len(names)
    ref = u[0]
    raw = {s: u[1 + k] for k, s in enumerate(sigs)}
    limits = [u[1 + len(sigs) + k] for k in range(nq - 1)]
    q = x[:nq]
    lagged = [s for s in sigs if sel.sensors.get(s)]
    compensated = [s for s in lagged if sel.compensation.get(s)]
    seen, before, sensor_next, comp_next = {}, {}, [], []
    for k, s in enumerate(lagged):
        ys = before[s] = x[nq + k]
        tau = float(sel.sensors[s])
        if sample_time is None:
            seen[s] = ys
            sensor_next.append(sensor_lag_rate(ys, raw[s], tau))
        else:
            seen[s] = sensor_lag_update(ys, raw[s], tau, sample_time)
            sensor_next.append(seen[s])
    for k, s in enumerate(compensated):
        # lead-lag (tau s + 1) / (tau_c s + 1) on the sensor: z = r ys + (1 - r) v,
        # r = tau / tau_c, v a lag of ys at tau_c
        v = x[nq + len(lagged) + k]
        tau, tau_c = float(sel.sensors[s]), float(sel.compensation[s])
        if sample_time is None:
            comp_next.append(sensor_lag_rate(v, seen[s], tau_c))
        else:
            v = compensator_update(v, before[s], raw[s], tau, tau_c, sample_time)
            comp_next.append(v)
        seen[s] = compensated_sensor(seen[s], v, tau, tau_c)
    for s in sigs:
        seen.setdefault(s, raw[s])
    accel = decel = None
    gov_schedule = getattr(sel, "governor_schedule", None)
    if sel.schedules is not None or gov_schedule is not None:
        n_c = seen["hp_speed"] / ca.sqrt(seen["T1"] / STANDARD_TEMPERATURE)
    if sel.schedules is not None:
        accel = sel.schedules.fuel_limit("accel", n_c, seen["p3"], seen["T1"])
        decel = sel.schedules.fuel_limit("decel", n_c, seen["p3"], seen["T1"])
    gains = [tuple(sel.loops[n]) for n in names]
    if gov_schedule is not None:
        kp_0, ki_0 = gov_schedule.gains(n_c, seen["T1"])
        gains[0] = (kp_0, ki_0, *gains[0][2:])
    if direct_per_ki is not None:
        direct = [float(direct_per_ki) * g[1] for g in gains]
    w_min, w_max = sel.fuel_limits
    w_out, index, rates = min_max_selection(
        gains, ref, [seen[sel.loop_signals[n]] for n in names],
        limits, q, bias=sel.bias, fuel_min=w_min, fuel_max=w_max,
        tracking_time=sel.tracking_time, direct=direct, accel=accel, decel=decel,
        raising=[sel.loop_kind(n) == "max" for n in names])
    if sample_time is None:
        out = ca.vertcat(rates, *sensor_next, *comp_next)
    else:
        out = ca.vertcat(q + sample_time * rates, *sensor_next, *comp_next)
    return out, w_out, index
