"""Closed-loop validation on the nonlinear plant: sampled ECU, LVDT, saturation, anti-windup.

:func:`simulate_sampled_loop` runs the nonlinear plant with the ECU as it is built: the
LVDT demodulation filter acts continuously on the plant's LVDT signal; every sample the
ECU reads the filtered signal and runs the discrete ECU law
(:class:`design.ecu_law.EcuLaw`: the controller's difference equation, saturation,
anti-windup, the same law the discrete linear analysis uses), and the command is applied
through the ECU's computation delay (:meth:`design.ecu.Ecu.discrete_delay`) and held
(ZOH) over the next sample. Between samples only the plant and the sensor filter are
integrated (one CVODES call per sample on the stiff plant + filter ODE); the whole run is
one CasADi ``mapaccum`` over the samples.

:func:`compare_step` sets a small step of the nonlinear closed loop against the linear
closed-loop prediction of the same design (python-control's discrete loop) and checks rise
time, overshoot, settling time and steady-state error (:func:`step_metrics`, from
``control.step_info``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import casadi as ca
import control
import numpy as np

from design.ecu_law import EcuLaw, ScheduledEcuLaw
from design.registry import loop_definition
from plants.compiled import evaluate
from plants.compose import connect
from plants.errors import SimulationError
from plants.model import ModelBuilder
from plants.parameters import ParameterSet, parameter
from plants.simulation import check_domain, interval_integrator_of, outputs_at

from .results import Check, check_le

__all__ = ["SampledResponse", "simulate_sampled_loop", "step_metrics", "compare_step",
           "StepComparison"]


@dataclass
class SampledResponse:
    """Closed-loop response at the ECU's samples.

    Attributes
    ----------
    time : ndarray
        Sample times [s].
    outputs : dict
        Plant outputs by name (at the samples), plus ``<actuator>_command`` (the ECU's
        saturated output; ``current_command`` for the current-driven loops), the
        actuator (the applied, delayed value, ``current``), ``measurement`` (filtered
        LVDT signal) and ``reference``.
    states : ndarray
        Plant states at the samples (nstates x N).
    """

    time: np.ndarray
    outputs: dict
    states: np.ndarray


def _as_function(value) -> Callable[[float], float]:
    if callable(value):
        return value
    return lambda _t, v=float(value): v


def _law(controller, loop, anti_windup):
    """The ECU law to run: an EcuLaw as given, else the loop's controller (or the given
    Controller) on the loop's ECU; a ControllerBlock gives its anti-windup mode."""
    if isinstance(controller, (EcuLaw, ScheduledEcuLaw)):
        return controller
    mode = getattr(controller, "anti_windup", None) or anti_windup
    ctrl = controller if hasattr(controller, "tf_coefficients") else None
    return EcuLaw.for_loop(loop, ctrl, anti_windup=mode)


def _scheduling_signals(plant, loop, variables, x_phys, u) -> list:
    """The scheduling variables of a loop as expressions of the plant's state and inputs
    at the sample (the map of the loop's definition: signal / scale)."""
    definition = loop_definition(loop.name)
    out = []
    for name in variables:
        var = definition.variable(name)
        if var.kind == "input":
            expr = u[plant.input_index(var.signal)]
        else:
            expr = x_phys[plant.state_index(var.signal)]
        out.append(expr / var.scale(plant))
    return out


def run_samples(run, carry0, inputs, times, what: str):
    """Run a sampled loop's one-call ``mapaccum`` over its samples: the carries with the
    initial one prepended, and the per-sample records. A CVODES failure or a state that
    turns non-finite is a :class:`SimulationError` naming ``what`` and the time."""
    try:
        (carries, records), _stats = evaluate(run, [carry0, inputs])
    except RuntimeError as exc:
        raise SimulationError(f"{what}: CVODES failed "
                              f"({str(exc).splitlines()[-1][:160]})") from None
    carries = np.hstack([carry0[:, None], np.asarray(carries)])
    if not np.all(np.isfinite(carries)):
        k = int(np.argmax(~np.all(np.isfinite(carries), axis=0)))
        raise SimulationError(f"{what}: the state became non-finite at t = {times[k]:.4g} s")
    return carries, np.asarray(records)


def _imperfections(n: int, dt: float, read_noise, quantisation: float, delay_jitter) -> dict:
    """The per-sample rows of :func:`simulate_sampled_loop`'s sensor noise and delay
    jitter, checked (``{"noise": ..., "tau": ...}``, those given)."""
    out = {}
    for key, value in (("noise", read_noise), ("tau", delay_jitter)):
        if value is None:
            continue
        arr = np.asarray(value, dtype=float).ravel()
        name = "read_noise" if key == "noise" else "delay_jitter"
        if arr.shape != (n,) or not np.all(np.isfinite(arr)):
            raise SimulationError(f"closed loop: {name} needs {n} finite values (one per "
                                  f"ECU sample), got {arr.size}")
        if key == "tau" and (arr.min() < 0 or arr.max() >= dt):
            raise SimulationError(f"closed loop: delay_jitter values must lie in [0, {dt:g}) s")
        out[key] = arr
    if not (math.isfinite(quantisation) and quantisation >= 0):
        raise SimulationError(f"closed loop: quantisation {quantisation!r} must be >= 0")
    return out


#: plant + LVDT filter and its interval integrator, per shared graph (see _held_plant)
_HELD: dict = {}


def _held_plant(plant, measurement: str, wc: float, dt: float, rtol: float, atol: float):
    """The plant and the continuous LVDT filter connected into one plant, its inputs (the
    actuator's the ZOH-held command) held over the interval, the outputs the plant's
    domain bounds are kept (the domain is checked on the plant); its CVODES integrator
    over one ECU interval (on the compiled plant + filter where a C compiler is present,
    cached on disk); and its parameter vector.

    A plant on a shared graph (:meth:`plants.model.Plant.with_values`: a Monte Carlo
    sample) reuses the connection and the integrator of its graph, with its own
    parameter values (the plant's, then the filter's cutoff)."""
    template = getattr(plant, "_template", None)
    key = None
    if template is not None and template.shared:
        key = (id(template), measurement, float(wc), float(dt), float(rtol), float(atol))
        if key in _HELD and _HELD[key][0] is template:
            _t, held, integ = _HELD[key]
            return held, integ, np.concatenate([plant.parameter_vector, [float(wc)]])
    bounded = [f"plant.{b.name}" for b in plant.domain if b.name in plant.output_names]
    held = connect({"plant": plant, "lvdt": lvdt_filter(wc)},
                   {"lvdt.signal": f"plant.{measurement}"},
                   prefixes={"plant": "", "lvdt": "lvdt_"},
                   outputs=["lvdt.filtered", *dict.fromkeys(bounded)],
                   name=f"{plant.name}_with_lvdt")
    integ = interval_integrator_of(held, dt, rtol=rtol, atol=atol, max_steps=100000)
    p = held.parameter_vector
    if key is not None and np.array_equal(p, np.concatenate([plant.parameter_vector,
                                                             [float(wc)]])):
        _HELD[key] = (template, held, integ)
    return held, integ, p


def simulate_sampled_loop(plant, controller, loop, duration: float, reference, *, x0=None,
                          inputs: Mapping | None = None, anti_windup: str = "back_calculation",
                          rtol: float = 1e-6, atol: float = 1e-8, read_noise=None,
                          quantisation: float = 0.0, delay_jitter=None) -> SampledResponse:
    """Simulate the nonlinear plant under the sampled ECU.

    Parameters
    ----------
    plant : plants.model.Plant
    controller : EcuLaw, ScheduledEcuLaw, Controller or None
        The ECU law (:mod:`design.ecu_law`; a scheduled law reads its scheduling
        variables from the plant at each sample, as the loop's definition maps them);
        None, or a legacy :class:`design.blocks.ControllerBlock` (whose anti-windup
        mode is used): the loop's controller on the loop's ECU.
    loop : design.loops.FeedbackLoop
        Gives the actuator and measured signal names, the LVDT filter and the ECU timing.
    duration : float
        [s].
    reference : float or callable
        Position reference [m] (absolute), sampled by the ECU.
    x0 : array or operating point, optional
        Initial plant state; the operating point's inputs are the defaults of the other
        inputs.
    inputs : mapping, optional
        Other plant inputs: constants or callables of time (sampled, held).
    anti_windup : str
        When the law is built here: ``"back_calculation"``, ``"conditional"``, ``"none"``.
    read_noise : array, optional
        One value per ECU sample [the measurement's unit, V]: added to the filtered
        LVDT signal the ECU reads at that sample (sensor noise).
    quantisation : float
        The ADC step [V]: the (noisy) read is rounded to a multiple of it (0: none).
    delay_jitter : array, optional
        One extra delay per ECU sample [s], in ``[0, T)``: that sample's command reaches
        the plant that much later in its interval, the previous one held until then;
        the plant sees the interval's average input (exact to first order in the
        jitter over the sample time, one integrator call per sample as without).
    """
    law = _law(controller, loop, anti_windup)
    dt = loop.ecu.sample_time
    if not math.isclose(law.sample_time, dt, rel_tol=1e-12):
        raise SimulationError(f"closed loop: the law's sample time {law.sample_time:g} s is "
                              f"not the ECU's {dt:g} s")
    n = int(round(duration / dt))
    if n < 2:
        raise SimulationError(f"closed loop: duration {duration} s is under two samples")
    times = np.arange(n + 1) * dt
    from_op = x0 is not None and hasattr(x0, "states") and hasattr(x0, "inputs")
    xp0 = plant.state_vector(x0)
    base = np.asarray(x0.inputs, float) if from_op else plant.nominal_inputs()
    ia = plant.input_index(loop.actuator)
    im = plant.output_index(loop.measurement)
    wc = loop.sensor.filter_cutoff

    # between samples: the plant and the continuous LVDT filter connected into one plant,
    # its inputs (the actuator's the ZOH-held command) held over the interval; the
    # outputs the plant's domain bounds are kept (the domain is checked on the plant)
    held, integ, held_p = _held_plant(plant, loop.measurement, wc, dt, rtol, atol)
    scale = plant.state_scales()
    u = held.u  # the plant's inputs, in its order
    z = ca.SX.sym("z", held.nstates)  # the scaled states of plant + filter
    x_phys = z[:plant.nstates] * ca.DM(scale)
    yf = z[plant.nstates]
    state = z
    held_p = ca.DM(held_p)

    # one ECU sample: read, run the law, queue through the delay, integrate
    delay = loop.ecu.discrete_delay()
    nd = delay.nstates
    ad, bd, cd, dd = (np.asarray(m_, dtype=float) for m_ in (delay.A, delay.B, delay.C,
                                                             delay.D))
    xc = ca.SX.sym("xc", law.nstates)
    queue = ca.SX.sym("queue", nd)
    r = ca.SX.sym("r")
    # sensor and ECU imperfections, per sample: extra rows of the sample's inputs
    extra = _imperfections(n, dt, read_noise, quantisation, delay_jitter)
    noise = ca.SX.sym("noise") if "noise" in extra else 0
    tau = ca.SX.sym("tau") if "tau" in extra else None
    y_read = yf + noise if read_noise is not None else yf
    if quantisation:
        y_read = quantisation * ca.floor(y_read / quantisation + 0.5)
    if hasattr(law, "variables"):  # a scheduled law: its inputs read from the plant
        sched = ca.vertcat(*_scheduling_signals(plant, loop, law.variables, x_phys, u))
        xc_next, i_cmd, _clamped = law.function()(xc, r, y_read, sched)
    else:
        xc_next, i_cmd = law.function()(xc, r, y_read)
    applied = (ca.mtimes(ca.DM(cd.reshape(1, nd)), queue) if nd else 0) \
        + float(dd.reshape(-1)[0]) * i_cmd
    queue_next = (ca.mtimes(ca.DM(ad.reshape(nd, nd)), queue)
                  + ca.DM(bd.reshape(nd, 1)) * i_cmd) if nd else queue
    previous = ca.SX.sym("previous") if tau is not None else None
    # a late command: the previous one held for tau, this one for the rest (the average)
    effective = applied if tau is None else applied + (tau / dt) * (previous - applied)
    u_now = ca.vertcat(*[effective if k == ia else u[k] for k in range(plant.ninputs)])
    nxt = integ(x0=state, p=ca.vertcat(u_now, held_p))["xf"]
    carry = ca.vertcat(state, xc, queue, *([previous] if tau is not None else []))
    carry_next = ca.vertcat(nxt, xc_next, queue_next, *([applied] if tau is not None else []))
    record = ca.vertcat(i_cmd, applied)
    rows = [s_ for s_ in (noise, tau) if isinstance(s_, ca.SX)]
    step = ca.Function("ecu_step", [carry, ca.vertcat(u, r, *rows)], [carry_next, record])
    run = step.mapaccum("ecu_run", n)

    ufun = {name: _as_function(v) for name, v in (inputs or {}).items()}
    for name in ufun:
        plant.input_index(name)
    rfun = _as_function(reference)
    w = np.zeros((plant.ninputs + 1, n))
    for k in range(n):
        tk = times[k]
        uk = base.copy()
        for name, fn in ufun.items():
            uk[plant.input_index(name)] = fn(tk)
        w[:plant.ninputs, k] = uk
        w[-1, k] = rfun(tk)
    if not np.all(np.isfinite(w)):
        raise SimulationError("closed loop: a reference or input value is not finite")

    y0 = float(plant.output(xp0, base)[im])
    i0 = float(base[ia])
    if hasattr(law, "variables"):  # a scheduled law starts at the operating point's current
        sched0 = ca.Function("scheduling0", [z, u], [sched])(
            np.concatenate([xp0 / scale, [y0]]), base)
        xl0 = law.initial_state(i0, np.asarray(sched0, dtype=float).ravel())
    else:
        xl0 = law.initial_state()
    carry0 = np.concatenate([xp0 / scale, [y0], xl0, np.full(nd, i0),
                             [i0] if tau is not None else []])
    w_step = np.vstack([w, *[extra[k][None, :] for k in ("noise", "tau") if k in extra]])
    carries, records = run_samples(run, carry0, w_step, times,
                                   f"closed loop on {plant.name!r}")
    xs = carries[:plant.nstates] * scale[:, None]
    u_samples = np.hstack([w[:plant.ninputs], w[:plant.ninputs, -1:]])
    u_samples[ia, :-1] = records[1]
    u_samples[ia, -1] = records[1, -1]
    check_domain(plant, times, xs, u_samples)  # nothing non-physical is returned
    ys = outputs_at(plant, xs, u_samples)
    outputs = {name: ys[k] for k, name in enumerate(plant.output_names)}
    outputs["measurement"] = carries[plant.nstates]
    outputs[f"{loop.actuator}_command"] = np.append(records[0], records[0, -1])
    outputs[loop.actuator] = u_samples[ia]
    outputs["reference"] = np.append(w[-1], w[-1, -1])
    return SampledResponse(times, outputs, xs)


@dataclass(frozen=True, kw_only=True)
class LvdtFilterParameters(ParameterSet):
    """The LVDT demodulation filter's one parameter."""

    cutoff: float = parameter("rad/s", "first-order demodulation filter cutoff",
                              positive=True)


def lvdt_filter(cutoff: float):
    """The LVDT demodulation filter as a plant: ``dy_f/dt = w_c (y - y_f)``.

    Input ``signal`` [V] (the demodulated LVDT voltage), state and output ``filtered``
    [V] (what the ECU samples). Built with :class:`plants.model.ModelBuilder` so that
    :func:`plants.compose.connect` wires it to the plant.
    """

    def build(params):
        b = ModelBuilder("lvdt_filter", params, "LVDT demodulation filter (first order)")
        y = b.input("signal", "V", "LVDT signal", nominal=0.0, scale=1.0)
        yf = b.state("filtered", "V", "filtered LVDT signal", scale=1.0)
        b.set_rhs("filtered", b.p.cutoff * (y - yf))
        b.output("filtered", "V", "filtered LVDT signal", yf)
        return b.build(rebuild=build)

    return build(LvdtFilterParameters.from_mapping({"cutoff": float(cutoff)}))


def step_metrics(t, y, y0: float, y_final_target: float, settling_band: float = 0.02) -> dict:
    """Rise time (10-90 %), overshoot [%], settling time (band of the step) and the
    steady-state error [% of the step] of a step response from ``y0`` toward
    ``y_final_target``, by ``control.step_info`` on the normalized response
    ``(y - y0)/(target - y0)`` with its last sample as the final value (so the record
    must be long enough to settle); not settled or not risen: inf."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    step = y_final_target - y0
    if step == 0:
        raise ValueError("step_metrics: zero step")
    s = (y - y0) / step
    final = float(s[-1])
    out = {"steady_state_error_pct": abs(1.0 - final) * 100.0}
    if not (final > 0 and np.isfinite(final)):
        return {"rise_time_s": math.inf, "overshoot_pct": 0.0, "settling_time_s": math.inf,
                **out}
    info = control.step_info(s, t - t[0], yfinal=final, SettlingTimeThreshold=settling_band)
    settling = info["SettlingTime"]
    return {"rise_time_s": float(info["RiseTime"]), "overshoot_pct": float(info["Overshoot"]),
            "settling_time_s": float(settling) if np.isfinite(settling) else math.inf,
            **out}


@dataclass
class StepComparison:
    linear: dict
    nonlinear: dict
    time: np.ndarray
    linear_response: np.ndarray
    nonlinear_response: np.ndarray
    checks: list


def compare_step(plant, op, design, block, step: float, duration: float, *,
                 time_tolerance: float = 0.10, overshoot_tolerance_pct: float = 2.0,
                 steady_error_pct: float = 1.0, label: str = "") -> StepComparison:
    """Small reference step on the nonlinear closed loop against the linear prediction.

    ``step`` is in the loop's output unit (m). Tolerances: rise and settling time within
    ``time_tolerance`` (relative) of the linear prediction; overshoot within
    ``overshoot_tolerance_pct`` percentage points (or ``time_tolerance`` relative,
    whichever is larger); steady-state error under ``steady_error_pct`` of the step.
    """
    loop = design.loop
    y_name = loop.output
    y0 = float(op.output(y_name)) if y_name in plant.output_names else float(op.state(y_name))
    sim = simulate_sampled_loop(plant, block, loop, duration, lambda t: y0 + step, x0=op)
    t = sim.time
    y_nl = sim.outputs[y_name]
    cl = loop.closed_loop(discrete=True)
    # the loop's closed loop: inputs (reference, disturbance), outputs (position, ...)
    lin = control.forced_response(cl[0, 0], T=t, U=np.full(t.size, step))
    y_lin = y0 + np.asarray(lin.outputs).ravel()
    m_lin = step_metrics(t, y_lin, y0, y0 + step)
    m_nl = step_metrics(t, y_nl, y0, y0 + step)
    name = f"{label}: " if label else ""
    checks: list[Check] = []
    for key in ("rise_time_s", "settling_time_s"):
        ref = m_lin[key]
        dev = abs(m_nl[key] / ref - 1.0) * 100 if ref > 0 and np.isfinite(ref) else float("inf")
        checks.append(check_le(f"{name}{key.replace('_s', '')} nonlinear vs linear", dev,
                               time_tolerance * 100, "%",
                               f"linear {ref * 1e3:.2f} ms, nonlinear {m_nl[key] * 1e3:.2f} ms"))
    tol = max(overshoot_tolerance_pct, time_tolerance * m_lin["overshoot_pct"])
    checks.append(check_le(f"{name}overshoot nonlinear - linear",
                           abs(m_nl["overshoot_pct"] - m_lin["overshoot_pct"]), tol, "% pts",
                           f"linear {m_lin['overshoot_pct']:.2f} %, nonlinear "
                           f"{m_nl['overshoot_pct']:.2f} %"))
    checks.append(check_le(f"{name}steady-state error (nonlinear)",
                           m_nl["steady_state_error_pct"], steady_error_pct, "% of step"))
    return StepComparison(m_lin, m_nl, t, y_lin, y_nl, checks)
