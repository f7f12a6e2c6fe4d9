"""The ECU's control law as it runs: one difference equation per sample, the single source.

:class:`EcuLaw` is the discrete controller of a :class:`~design.controllers.Controller`
on an :class:`~design.ecu.Ecu`: the structure's law ``C(s)`` (written once in
:mod:`design.structures`) split as ``r0/s + R(s)``, ``R`` discretized with scipy
(``scipy.signal.cont2discrete``, ``method="bilinear"`` for the ECU's ``"tustin"``, or
``"zoh"``) and the integral as its own state, so that saturation and anti-windup act on
it. Every sample ``k``::

    e_k   = k_ref (r_k - x_null) - y_k                     (LVDT volts)
    v_k   = C_r x_k + D_r e_k + q_k + c_q e_k              (c_q = r0 T/2 bilinear, 0 zoh)
    i_k   = sat(i_0 + s v_k, i_low, i_high),  v_sat = s (i_k - i_0)
    x_k+1 = A_r x_k + B_r e_k
    q_k+1 = q_k + r0 T e_k + (T/T_t)(v_sat - v_k)           back-calculation
            q_k + (0 if saturated and e_k pushes further else r0 T e_k)   conditional
            q_k + r0 T e_k                                 none

The linear part is exactly the discretization of ``C`` (the bilinear and ZOH maps are
linear in the system, so discretizing the split is discretizing the sum):
:meth:`EcuLaw.state_space` is the discrete controller the linear analysis uses
(:meth:`design.controllers.Controller.discrete`), and :meth:`EcuLaw.function` is the
same law, with the limits, as a CasADi function for the sampled nonlinear loop
(:func:`validation.closed_loop.simulate_sampled_loop`). The computation delay is the
ECU's (:meth:`design.ecu.Ecu.discrete_delay`), written once.

:class:`ScheduledEcuLaw` is the law of a gain schedule: the coefficient tables of every
grid point's law, interpolated linearly in the scheduling inputs, clamped at the grid's
edges (and flagged).

:class:`LimiterSelectionLaw` is the governor's limiter selection as it runs on the ECU:
the PT-speed governor and the TIT, HP-speed and PT-speed limiters (PI laws) behind their
sensors, min/max selection of their fuel demands bounded by the acceleration and
deceleration schedules, back-calculation of the selected integrator against the fuel limits
and the non-selected integrators tracking the delivered demand, one sample at a time
(the discrete form of :class:`design.governor.LimiterSelection`).
"""

from __future__ import annotations

import itertools
import warnings

import casadi as ca
import control
import numpy as np
from scipy import signal as sps

from .blocks import ANTI_WINDUP_MODES
from .errors import DesignError
from .selection import selection_graph
from .structures import split_integrator

__all__ = ["EcuLaw", "ScheduledEcuLaw", "LimiterSelectionLaw", "discretize", "SCIPY_METHOD"]

#: ECU discretization name -> scipy.signal.cont2discrete method
SCIPY_METHOD = {"tustin": "bilinear", "zoh": "zoh"}


def discretize(num, den, sample_time: float, method: str = "tustin"):
    """``num(s)/den(s)`` -> ``(numd, dend)`` in ``z`` (highest power first, ``dend[0] = 1``)
    by ``scipy.signal.cont2discrete``; a static gain stays a static gain."""
    num = np.atleast_1d(np.asarray(num, dtype=float))
    den = np.atleast_1d(np.asarray(den, dtype=float))
    if len(den) == 1:  # a static gain: no state (scipy would add a cancelling pole)
        return num / den, np.array([1.0])
    if method not in SCIPY_METHOD:
        raise DesignError(f"discretization {method!r}: tustin or zoh")
    with warnings.catch_warnings():  # a tiny leading numerator term is harmless here
        warnings.simplefilter("ignore", sps.BadCoefficients)
        numd, dend, _ = sps.cont2discrete((num, den), sample_time,
                                          method=SCIPY_METHOD[method])
    numd = np.atleast_1d(np.squeeze(numd))
    dend = np.atleast_1d(np.squeeze(dend))
    return numd / dend[0], dend / dend[0]


class EcuLaw:
    """The discrete ECU law of one controller (see the module notes).

    Parameters
    ----------
    controller : design.controllers.Controller
    sample_time : float
        [s].
    method : str
        ``"tustin"`` (bilinear) or ``"zoh"``.
    limits : (float, float)
        Actuator limits (the ECU's current range).
    bias : float
        Actuator value at the operating point.
    reference_gain, reference_null : float
        ``e = k_ref (r - x_null) - y`` (the LVDT gain and null position; 1 and 0 for a
        loop without a sensor).
    anti_windup : str
        ``"back_calculation"`` (default, tracking time ``Ti/2``), ``"conditional"`` or
        ``"none"``.
    tracking_time : float, optional
        [s].
    """

    def __init__(self, controller, sample_time: float, *, method: str = "tustin",
                 limits: tuple[float, float] = (-np.inf, np.inf), bias: float = 0.0,
                 reference_gain: float = 1.0, reference_null: float = 0.0,
                 anti_windup: str = "back_calculation", tracking_time: float | None = None):
        if anti_windup not in ANTI_WINDUP_MODES:
            raise DesignError(f"anti_windup={anti_windup!r}; known: "
                              f"{', '.join(ANTI_WINDUP_MODES)}")
        lo, hi = (float(v) for v in limits)
        if not hi > lo:
            raise DesignError(f"actuator limits {limits}: high must exceed low")
        self.controller = controller
        self.sample_time = dt = float(sample_time)
        self.method = method
        self.limits = (lo, hi)
        self.bias = float(bias)
        self.sign = int(controller.sign)
        self.reference_gain, self.reference_null = float(reference_gain), float(reference_null)
        self.anti_windup = anti_windup
        sdef = controller.definition
        num, den = controller.tf_coefficients()
        self.integrator = bool(sdef.integrator)
        if self.integrator:
            r0, num, den = split_integrator(num, den)
            ti = sdef.integral_time(controller.gains)
            self.tracking_time = 0.5 * ti if tracking_time is None else float(tracking_time)
        else:
            r0, self.tracking_time = 0.0, None
        self.r0 = float(r0)
        numd, dend = discretize(num, den, dt, method)
        if len(dend) == 1:
            a = np.zeros((0, 0))
            b = np.zeros((0, 1))
            c = np.zeros((1, 0))
            d = np.array([[float(numd[-1])]])
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", sps.BadCoefficients)
                a, b, c, d = sps.tf2ss(numd, dend)
        #: the remainder R(z): x+ = A x + B e, v_R = C x + D e
        self.a, self.b, self.c, self.d = (np.atleast_2d(m).astype(float) for m in (a, b, c, d))
        #: integral: q+ = q + r0 T e, v_q = q + c_q e
        self.c_q = 0.5 * self.r0 * dt if (self.integrator and method == "tustin") else 0.0
        self._fun = self._build()

    # ------------------------------------------------------------ linear form
    @property
    def nstates(self) -> int:
        return self.a.shape[0] + (1 if self.integrator else 0)

    def matrices(self) -> tuple[np.ndarray, ...]:
        """Unsigned linear law ``e -> v`` as ``(A, B, C, D)``: states ``[x_R, q]``."""
        n = self.a.shape[0]
        if not self.integrator:
            return self.a, self.b, self.c, self.d
        a = np.zeros((n + 1, n + 1))
        a[:n, :n] = self.a
        a[n, n] = 1.0
        b = np.vstack([self.b, [[self.r0 * self.sample_time]]])
        c = np.hstack([self.c, [[1.0]]])
        d = self.d + self.c_q
        return a, b, c, d

    def state_space(self, input_name: str = "error", output_name: str = "current_command",
                    name: str = "controller_discrete") -> control.StateSpace:
        """The signed linear law as a discrete ``StateSpace`` (no limits): what the
        linear analysis uses."""
        a, b, c, d = self.matrices()
        return control.ss(a, b, self.sign * c, self.sign * d, self.sample_time,
                          inputs=[input_name], outputs=[output_name], name=name)

    # ------------------------------------------------------------ the law
    def _build(self) -> ca.Function:
        n = self.a.shape[0]
        x = ca.SX.sym("x", self.nstates)
        r = ca.SX.sym("r")
        y = ca.SX.sym("y")
        e = self.reference_gain * (r - self.reference_null) - y
        xr = x[:n]
        v = ca.mtimes(ca.DM(self.c), xr) + float(self.d[0, 0]) * e if n else \
            float(self.d[0, 0]) * e
        xr_next = ca.mtimes(ca.DM(self.a), xr) + ca.DM(self.b) * e if n else ca.SX(0, 1)
        if self.integrator:
            q = x[n]
            v = v + q + self.c_q * e
        lo, hi = self.limits
        i_unsat = self.bias + self.sign * v
        i_cmd = ca.fmin(ca.fmax(i_unsat, lo), hi)
        if self.integrator:
            v_sat = self.sign * (i_cmd - self.bias)
            step = self.r0 * self.sample_time * e
            if self.anti_windup == "back_calculation":
                q_next = q + step + self.sample_time / self.tracking_time * (v_sat - v)
            elif self.anti_windup == "conditional":
                pushing = ca.logic_or(ca.logic_and(v > v_sat, e > 0),
                                      ca.logic_and(v < v_sat, e < 0))
                q_next = q + ca.if_else(pushing, 0.0, step)
            else:
                q_next = q + step
            x_next = ca.vertcat(xr_next, q_next)
        else:
            x_next = xr_next
        return ca.Function("ecu_law", [x, r, y], [x_next, i_cmd],
                           ["x", "reference", "measurement"], ["x_next", "command"])

    def function(self) -> ca.Function:
        """``(x, reference, measurement) -> (x_next, command)``: one sample of the law,
        with saturation and anti-windup."""
        return self._fun

    def initial_state(self) -> np.ndarray:
        """At rest at the operating point: every state zero (the command is the bias)."""
        return np.zeros(self.nstates)

    def step(self, x, reference: float, measurement: float) -> tuple[np.ndarray, float]:
        """One sample, numerically: ``(x_next, command)``."""
        xn, u = self._fun(np.asarray(x, float), float(reference), float(measurement))
        return np.asarray(xn, dtype=float).ravel(), float(u)

    def run(self, reference, measurement, x0=None) -> tuple[np.ndarray, np.ndarray]:
        """The law over sequences of references and measurements (open loop): the
        commands and the states (before each sample)."""
        r = np.broadcast_to(np.asarray(reference, dtype=float), np.shape(measurement))
        x = self.initial_state() if x0 is None else np.asarray(x0, float)
        xs, us = [], []
        for rk, yk in zip(r, np.asarray(measurement, dtype=float)):
            xs.append(x)
            x, u = self.step(x, rk, yk)
            us.append(u)
        return np.asarray(us), np.asarray(xs)

    @classmethod
    def for_loop(cls, loop, controller=None, *, anti_windup: str = "back_calculation",
                 tracking_time: float | None = None) -> EcuLaw:
        """The law of a :class:`~design.loops.FeedbackLoop` (its controller, ECU, sensor
        and bias)."""
        ctrl = controller or loop.controller
        if ctrl is None:
            raise DesignError(f"loop {loop.name!r} has no controller yet: tune it first")
        unity = loop.unity_sensor
        return cls(ctrl, loop.ecu.sample_time, method=loop.ecu.discretization,
                   limits=(loop.ecu.current_low, loop.ecu.current_high), bias=loop.bias,
                   reference_gain=1.0 if unity else loop.sensor.gain,
                   reference_null=0.0 if unity else loop.sensor.null_position,
                   anti_windup=anti_windup, tracking_time=tracking_time)


class ScheduledEcuLaw:
    """The ECU law of a gain schedule: the coefficient tables of :class:`EcuLaw` at every
    grid point, interpolated linearly in the (clamped) scheduling inputs, as an ECU
    looks them up.

    At a grid point it is that point's :class:`EcuLaw` exactly; between points the
    discrete coefficients are interpolated (for P and PI they are linear in the gains,
    so this is the law of the interpolated gains). A scheduling input outside the grid is
    clamped to its edge and flagged (output ``clamped`` = 1). The integral state and the
    remainder's states carry over when the coefficients change (bumpless).

    Parameters
    ----------
    schedule : design.scheduling.GainSchedule
    loop : design.loops.FeedbackLoop
        Gives the ECU (sample time, method, limits) and the sensor.
    anti_windup, tracking_time
        As for :class:`EcuLaw` (the tracking time: each point's ``Ti/2`` unless given).
    fixed_bias : float, optional
        Hold the operating-point command at this value instead of interpolating it
        (the gains are still scheduled): the incremental form, in which the integral
        carries the operating point. A bias scheduled on the controlled position is a
        feedback path of its own (``d i_0 / d x``) that the design at frozen points does
        not see; on the FCU valve, whose null current moves by 0.33 A over the grid, it
        turned a 1 % step into a 39 % overshoot at the cell midpoint.
    """

    def __init__(self, schedule, loop, *, anti_windup: str = "back_calculation",
                 tracking_time: float | None = None, fixed_bias: float | None = None):
        self.schedule, self.loop = schedule, loop
        self.fixed_bias = None if fixed_bias is None else float(fixed_bias)
        self.variables = list(schedule.variables)
        self.axes = [np.asarray(a, dtype=float) for a in schedule.axes]
        self.sample_time = loop.ecu.sample_time
        self.anti_windup = anti_windup
        shape = tuple(len(a) for a in self.axes)
        laws = np.empty(shape, dtype=object)
        for idx in itertools.product(*[range(n) for n in shape]):
            point = {v: float(self.axes[i][idx[i]]) for i, v in enumerate(self.variables)}
            ctrl = schedule.controller_at(point, warn=False)
            laws[idx] = EcuLaw(ctrl, self.sample_time, method=loop.ecu.discretization,
                               limits=(loop.ecu.current_low, loop.ecu.current_high),
                               bias=float(schedule.bias[idx]),
                               reference_gain=1.0 if loop.unity_sensor else loop.sensor.gain,
                               reference_null=0.0 if loop.unity_sensor
                               else loop.sensor.null_position,
                               anti_windup=anti_windup, tracking_time=tracking_time)
        self.laws = laws
        first = laws.flat[0]
        self.integrator, self.sign, self.limits = first.integrator, first.sign, first.limits
        self.reference_gain, self.reference_null = first.reference_gain, first.reference_null
        self.nstates = first.nstates
        self._fun = self._build()

    def _table(self, get) -> list[list[float]]:
        """``get(law)`` (a flat list of numbers) at every grid point, as interpolant data
        (one list per coefficient, Fortran order of the grid)."""
        values = np.array([[float(v) for v in get(law)] for law in
                           self.laws.ravel(order="F")])
        return values.T.tolist()

    def _build(self) -> ca.Function:
        first = self.laws.flat[0]
        n = first.a.shape[0]
        s = ca.SX.sym("s", len(self.variables))
        lo = [float(a[0]) for a in self.axes]
        hi = [float(a[-1]) for a in self.axes]
        sc = ca.vertcat(*[ca.fmin(ca.fmax(s[i], lo[i]), hi[i]) for i in range(len(lo))])
        outside = sum(ca.logic_or(s[i] < lo[i], s[i] > hi[i]) for i in range(len(lo)))
        grid = [a.tolist() for a in self.axes]

        def lookup(name, get):
            rows = self._table(get)
            return [ca.interpolant(f"{name}_{k}", "linear", grid, row)(sc)
                    for k, row in enumerate(rows)]

        a = lookup("a", lambda law: law.a.ravel())
        b = lookup("b", lambda law: law.b.ravel())
        c = lookup("c", lambda law: law.c.ravel())
        d = lookup("d", lambda law: law.d.ravel())[0]
        extra = lookup("q", lambda law: [law.r0 * law.sample_time, law.c_q, law.bias,
                                         law.sample_time / law.tracking_time
                                         if law.integrator else 0.0])
        rt, c_q, bias, kt = extra
        if self.fixed_bias is not None:
            bias = ca.SX(self.fixed_bias)
        x = ca.SX.sym("x", self.nstates)
        r = ca.SX.sym("r")
        y = ca.SX.sym("y")
        e = self.reference_gain * (r - self.reference_null) - y
        xr = x[:n]
        am = ca.reshape(ca.vertcat(*a), n, n).T if n else None
        v = d * e
        if n:
            v = v + ca.dot(ca.vertcat(*c), xr)
            xr_next = ca.mtimes(am, xr) + ca.vertcat(*b) * e
        else:
            xr_next = ca.SX(0, 1)
        if self.integrator:
            q = x[n]
            v = v + q + c_q * e
        lo_i, hi_i = self.limits
        cmd = ca.fmin(ca.fmax(bias + self.sign * v, lo_i), hi_i)
        if self.integrator:
            v_sat = self.sign * (cmd - bias)
            if self.anti_windup == "back_calculation":
                q_next = q + rt * e + kt * (v_sat - v)
            elif self.anti_windup == "conditional":
                pushing = ca.logic_or(ca.logic_and(v > v_sat, e > 0),
                                      ca.logic_and(v < v_sat, e < 0))
                q_next = q + ca.if_else(pushing, 0.0, rt * e)
            else:
                q_next = q + rt * e
            x_next = ca.vertcat(xr_next, q_next)
        else:
            x_next = xr_next
        return ca.Function("scheduled_ecu_law", [x, r, y, s],
                           [x_next, cmd, ca.if_else(outside > 0, 1.0, 0.0)],
                           ["x", "reference", "measurement", "scheduling"],
                           ["x_next", "command", "clamped"])

    def function(self) -> ca.Function:
        """``(x, reference, measurement, scheduling) -> (x_next, command, clamped)``."""
        return self._fun

    def initial_state(self, command: float | None = None, scheduling=None) -> np.ndarray:
        """At rest. Default every state zero (the command is the interpolated bias);
        with ``command`` and ``scheduling``: the integral set so that at zero error the
        command is ``command`` (a loop started at an operating point between grid
        points, whose current is not the interpolated bias, starts bumpless)."""
        x0 = np.zeros(self.nstates)
        if command is not None and self.integrator:
            x0[-1] = self.sign * (float(command) - self.bias_at(scheduling))
        return x0

    def bias_at(self, scheduling) -> float:
        """The interpolated (clamped) operating-point command at ``scheduling`` (the
        fixed bias when one is given)."""
        if self.fixed_bias is not None:
            return self.fixed_bias
        s = np.clip(np.asarray(scheduling, dtype=float).reshape(-1),
                    [a[0] for a in self.axes], [a[-1] for a in self.axes])
        values = np.array([law.bias for law in self.laws.ravel(order="F")])
        f = ca.interpolant("bias", "linear", [a.tolist() for a in self.axes],
                           values.tolist())
        return float(f(s))

    def step(self, x, reference: float, measurement: float, scheduling
             ) -> tuple[np.ndarray, float, bool]:
        xn, u, clamped = self._fun(np.asarray(x, float), float(reference),
                                   float(measurement), np.asarray(scheduling, float))
        return np.asarray(xn, dtype=float).ravel(), float(u), bool(float(clamped))


class LimiterSelectionLaw:
    """The governor and limiters by min/max selection as a discrete ECU law.

    The discrete form of :class:`design.governor.LimiterSelection` (same gains, limits,
    schedules, sensors, bias, tracking time, inputs and states). Every sample ``k`` of
    length ``T``: each lagged sensor ``y_s+ = y_s + (1 - exp(-T/tau)) (y - y_s)`` (the
    exact sampled lag), then on the sensed signals, for each loop ``j`` (governor first)
    with PI gains ``kp_j, ki_j`` and sense ``s_j``::

        e_j   = s_j (target_j - y_j)              target: reference or the limit
        w_j   = w_0 + kp_j e_j + q_j + c_j e_j     (c_j = ki_j T/2 bilinear, 0 zoh)
        w     = clamp(max(w_dec, min(w_acc, min_j w_j)), w_min, w_max)
        q_j+  = q_j + ki_j T e_j + (T/T_t)(w - w_j)          the selected loop
                q_j + ki_j T e_j + (T/T_t)(w - w_0 - q_j)    the others (tracking)

    with ``w_acc, w_dec`` the schedules' ``Wf/P3`` at the sensed corrected HP speed
    times the sensed P3 (:func:`design.selection.selection_graph`, the same graph as the
    continuous block). The selected loop is the last of the loops whose demand equals
    the minimum (as in the continuous block). ``T/T_t`` must be below 1 (a tracking time
    of at least one sample) so that the tracking is a stable first-order difference
    equation.

    Parameters
    ----------
    selection : design.governor.LimiterSelection
    sample_time : float
        [s].
    method : str
        ``"tustin"`` (bilinear integral) or ``"zoh"`` (forward difference).
    """

    def __init__(self, selection, sample_time: float, *, method: str = "tustin"):
        if method not in SCIPY_METHOD:
            raise DesignError(f"discretization {method!r}: tustin or zoh")
        dt = float(sample_time)
        if not dt > 0:
            raise DesignError(f"sample time {sample_time!r} s must be positive")
        if not selection.tracking_time >= dt:
            raise DesignError(f"limiter selection: tracking time {selection.tracking_time:g}"
                              f" s is under the sample time {dt:g} s")
        self.selection = selection
        self.sample_time, self.method = dt, method
        self.names = list(selection.names)
        self.input_names = list(selection.input_names)
        self.state_names = list(selection.state_names)
        self.output_names = ["fuel_demand", "selected"]
        self.nstates = len(self.state_names)
        self._fun = self._build()

    def _build(self) -> ca.Function:
        sel, dt = self.selection, self.sample_time
        u = ca.SX.sym("u", len(self.input_names))
        x = ca.SX.sym("x", self.nstates)
        # Tustin: the integral's half-sample term acts directly on this sample's error
        # (ki T / 2, with the governor's scheduled ki when its gains are scheduled)
        x_next, w_out, index = selection_graph(
            sel, x, u, sample_time=dt,
            direct_per_ki=0.5 * dt if self.method == "tustin" else 0.0)
        return ca.Function("limiter_selection_law", [x, u], [x_next, w_out, index],
                           ["x", "u"], ["x_next", "fuel_demand", "selected"])

    def function(self) -> ca.Function:
        """``(x, u) -> (x_next, fuel_demand, selected)``: one sample; ``u`` in the order
        of :attr:`input_names` (reference, measured signals, limits)."""
        return self._fun

    def initial_state(self, demand: float | None = None, measurements=None) -> np.ndarray:
        """At rest: every integrator at ``demand - w_0`` (default the bias: zero), the
        delivered demand then ``demand`` with every error zero; every sensor at its
        ``measurements`` value (signal name -> value; needed when there are sensors)."""
        return self.selection.initial_state(demand, measurements)

    def step(self, x, u) -> tuple[np.ndarray, float, int]:
        """One sample, numerically: ``(x_next, fuel_demand, selected)``."""
        xn, w, k = self._fun(np.asarray(x, float), np.asarray(u, float))
        return np.asarray(xn, dtype=float).ravel(), float(w), int(round(float(k)))

    def run(self, inputs, x0=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The law over a sequence of input vectors (``n x len(input_names)``), open
        loop: demands, selected indices and the states before each sample (default
        start: at rest, the sensors at the first sample's measurements)."""
        inputs = np.atleast_2d(np.asarray(inputs, dtype=float))
        if x0 is None:
            first = dict(zip(self.input_names, inputs[0]))
            x = self.initial_state(measurements=first)
        else:
            x = np.asarray(x0, float)
        xs, ws, ks = [], [], []
        for uk in inputs:
            xs.append(x)
            x, w, k = self.step(x, uk)
            ws.append(w)
            ks.append(k)
        return np.asarray(ws), np.asarray(ks), np.asarray(xs)
