"""Robustness of the shipped loops: Monte Carlo over parameter uncertainty, sensitivity,
worst case.

For a loop (``igv``, ``pts``, ``fcu``, ``governor``) and its plant's uncertainty file
(:mod:`plants.uncertainty`), each sample ``i`` of a run seeded ``s``:

1. draws its values from ``SeedSequence(s, spawn_key=(i,))`` (reproducible alone: see
   :func:`evaluate_sample`), giving the plant's parameters and the operating conditions;
2. trims the sampled plant at the sample's own scheduling point (its supply pressure,
   stroke, pump speed, fuel fraction...) and linearizes it exactly;
3. evaluates the designed controller as shipped (the gain schedule at that point;
   ``design/data/<loop>-full.schedule.json``; the governor: tuned at rated power to its
   default spec, as ``turboctl design --loop governor`` on the engine plant): PM, GM, disk
   margin, bandwidth, peak sensitivity ``Ms``, overshoot, settling time, steady-state and
   load errors on the exactly sampled loop (:class:`design.analysis.FastLoopEvaluator`);
4. runs a small closed-loop step on the sampled nonlinear plant under the sampled ECU
   (:func:`validation.closed_loop.simulate_sampled_loop`; the governor: a PT speed
   reference step on the sampled closed-loop engine,
   :func:`validation.engine_closed_loop.simulate_sampled_engine`);
5. checks the loop's spec (``design.tuning.spec_table``) and two nonlinear checks.

Samples run on :func:`linearize.executor.run_samples` (all cores, or a Dask cluster),
cached in the output folder. The run's summary (:class:`RobustResult`): yield per check
and overall with a 95 % Clopper-Pearson interval, the worst sample, the distributions,
a sensitivity ranking (central differences of the metrics at nominal, cross-checked by a
linear regression on the samples), and the worst case over the uncertainty box
(:func:`worst_case`). Nothing here knows a loop by name beyond :data:`LOOP_PLANTS`.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from linearize.executor import SampleCache, run_samples
from plants.parameters import data_path
from plants.uncertainty import (
    SIGNAL_SOURCES,
    OperatingVariable,
    UncertaintySet,
    load_uncertainty,
)

from .errors import DataError
from .files import atomic_write_text

__all__ = ["LOOP_PLANTS", "RobustContext", "RobustResult", "SampleTask", "evaluate_sample",
           "robust_run", "inputs_hash", "clopper_pearson", "sensitivity", "worst_case",
           "is_robust_folder", "write_marker", "ROBUST_FORMAT", "ROBUST_MARKER",
           "robust_context", "MAX_SAMPLES", "METRICS", "robust_tune", "spec_slack",
           "robust_section", "robust_sections", "check_resume", "marker_hash",
           "robust_design", "h2_discrete"]

#: the loops and the plant whose uncertainty file they read
LOOP_PLANTS = {"igv": "igv", "pts": "pts", "fcu": "fcu", "governor": "engine"}
ROBUST_FORMAT = "turboctl-robust/1"
ROBUST_MARKER = ".turboctl-robust"
#: the files a robust folder may hold (anything else: someone added it)
_OUTPUTS = ("samples.jsonl", "robust.json", "samples.csv", "sensitivity.csv",
            "histograms.png", "cdf.png", ROBUST_MARKER)
#: a sample count beyond which the cache alone outgrows the memory budget (1 kB a sample)
MAX_SAMPLES = 1_000_000
#: the metrics summarised (key, label, unit)
METRICS = (("phase_margin_deg", "phase margin", "deg"),
           ("gain_margin_db", "gain margin", "dB"),
           ("disk_margin", "disk margin", "-"),
           ("bandwidth_hz", "bandwidth", "Hz"),
           ("sensitivity_peak", "Ms", "-"),
           ("overshoot_pct", "overshoot", "%"),
           ("settling_time_s", "settling time", "s"),
           ("steady_state_error", "steady-state error", "-"),
           ("nonlinear_overshoot_pct", "nonlinear overshoot", "%"),
           ("noise_position_rms", "position noise (rms)", "m"),
           ("noise_current_rms", "current noise (rms)", "A"),
           ("phase_margin_with_jitter_deg", "PM with delay jitter", "deg"),
           ("nonlinear_steady_state_error_pct", "nonlinear steady error", "% of step"))
#: nonlinear step checks: overshoot within the report's 2 % pts of the spec's, and the
#: report's steady-state error bound (docs/validation.md)
NONLINEAR_OVERSHOOT_TOLERANCE = 2.0
NONLINEAR_STEADY_ERROR_PCT = 1.0
#: the nonlinear step's duration as a fraction of the loop's validation step duration
ROBUST_STEP_FRACTION = 0.5
#: the governor's nonlinear step: this fraction of the PT speed reference, recorded over
#: the spec's settling time (this long [s] when the spec has none); the sampled engine
#: runs at the ECU's 1 ms, so the step is most of a governor sample's cost
GOVERNOR_STEP = 0.01
GOVERNOR_STEP_DURATION = 4.0
#: the governor step's error bound at the end of its record [% of the step]: the
#: settling band (settled by the spec's settling time)
GOVERNOR_BAND_PCT = 2.0


# ----------------------------------------------------------------------- the context
@dataclass(frozen=True)
class RobustContext:
    """Everything a worker needs to evaluate a sample (picklable, hashable)."""

    loop: str
    uncertainty: str            # path of the uncertainty file
    seed: int
    artifact: str | None = None   # a schedule or design artifact (None: shipped/tuned)
    governor_design: str | None = None   # JSON of the governor's tuned design
    nonlinear: bool = True
    step_duration: float | None = None


def _operating_variables(definition, plant) -> dict:
    out = {}
    for var in definition.scheduling:
        lo, hi = var.interval
        low, high = (-math.inf if lo is None else lo), (math.inf if hi is None else hi)
        if var.signal is not None and var.signal in plant.input_names + plant.state_names:
            sig = plant.signal(var.signal)
            scale = var.scale(plant)
            if sig.low is not None:
                low = max(low, sig.low / scale)
            if sig.high is not None:
                high = min(high, sig.high / scale)
        nominal = var.default_value(plant)
        if nominal is None:
            nominal = 1.0 if var.name == "fuel_fraction" else 0.5 * (low + high)
        out[var.name] = OperatingVariable(var.name, var.unit, var.display_unit or var.unit,
                                          low, high, float(nominal))
    return out


def _check_loop(loop: str) -> None:
    if loop not in LOOP_PLANTS:
        from plants.suggest import did_you_mean

        raise DataError(f"robust: unknown loop {loop!r}{did_you_mean(loop, LOOP_PLANTS)}"
                              f"; one of {', '.join(LOOP_PLANTS)}")


def _governor_design():
    """The governor as designed: tuned at rated power to its default spec, PI, on the
    engine plant with the FCU loop as a lag (``turboctl design --loop governor`` on the
    engine)."""
    from design.governor import governor_loop_from_plant
    from design.registry import default_spec
    from design.tuning import tune

    return tune(governor_loop_from_plant({"fuel_fraction": 1.0}), default_spec("governor"), "pi")


def robust_context(loop: str, uncertainty: str | None = None, seed: int = 0,
                   artifact: str | None = None, nonlinear: bool = True,
                   step_duration: float | None = None) -> RobustContext:
    """Check the inputs (loop, uncertainty file, artifact) and build the context; the
    governor's design is tuned here, once."""
    _check_loop(loop)
    if not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise DataError(f"robust: seed {seed!r} must be an integer in [0, 2**63)")
    from design.artifacts import load_artifact
    from design.registry import loop_definition

    definition = loop_definition(loop)
    plant = definition.load_plant()
    # a user's file by its absolute path (a cluster's workers need it on a shared file
    # system); the shipped files as None, found by each worker in its own installation
    path = str(Path(uncertainty).resolve()) if uncertainty else None
    load_uncertainty(plant, path, operating=_operating_variables(definition, plant))
    gov = None
    if artifact is not None:
        load_artifact(artifact, loop=loop)
        artifact = str(Path(artifact).resolve())
    elif loop == "governor":
        from design.serialize import design_to_dict

        gov = json.dumps(design_to_dict(_governor_design()), sort_keys=True)
    return RobustContext(loop, path, int(seed), artifact, gov, bool(nonlinear), step_duration)


def uncertainty_file(ctx: RobustContext) -> Path:
    """The uncertainty file a run reads (the plant's shipped one when none was given)."""
    return Path(ctx.uncertainty) if ctx.uncertainty else data_path(
        f"{LOOP_PLANTS[ctx.loop]}.uncertainty.toml")


def artifact_file(ctx: RobustContext) -> Path | None:
    """The design artifact a run evaluates (the shipped schedule when none was given;
    None for the governor's tuned design)."""
    if ctx.artifact:
        return Path(ctx.artifact)
    if ctx.governor_design is not None:
        return None
    from design.artifacts import default_artifact_path

    return default_artifact_path(ctx.loop, "schedule", "full")


def _sha(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def inputs_hash(ctx: RobustContext, n: int) -> str:
    """SHA-256 of what a run's samples depend on: the loop, the plant's shipped parameter
    files, the uncertainty file, the design artifact (or the governor's design), the
    seed, the sample count and the evaluation options."""
    plant = LOOP_PLANTS[ctx.loop]
    files = {"uncertainty": _sha(uncertainty_file(ctx)),
             "parameters": _sha(data_path(f"{plant}.toml"))}
    if artifact_file(ctx) is not None:
        files["artifact"] = _sha(artifact_file(ctx))
    doc = {"loop": ctx.loop, "files": files, "governor_design": ctx.governor_design,
           "seed": ctx.seed, "samples": int(n), "nonlinear": ctx.nonlinear,
           "step_duration": ctx.step_duration}
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


# ------------------------------------------------------------------------ evaluation
def _fast_evaluator(loop, load_step: float, load_time: float, n: int = 500):
    """:class:`design.analysis.FastLoopEvaluator` of ``loop`` with the discrete plant's
    frequency responses computed by one batched solve over the grid (the same
    ``C (zI - A)^-1 B + D``; python-control's ``horner`` solves frequency by frequency in
    Python, 100 ms a loop, which would be most of a sample's cost)."""
    from design.analysis import FastLoopEvaluator, frequency_grid

    fe = FastLoopEvaluator.__new__(FastLoopEvaluator)
    fe.loop, fe.load_step, fe.load_time = loop, load_step, load_time
    pd = loop.discrete_plant()
    fe.dt = pd.dt
    fe.a, fe.b, fe.c, fe.d = pd.A, pd.B, pd.C, pd.D
    fe.w = frequency_grid(loop, n, True)
    fe.z = np.exp(1j * fe.w * fe.dt)
    nx = fe.a.shape[0]
    resolvent = fe.z[:, None, None] * np.eye(nx) - fe.a[None, :, :]
    xb = np.linalg.solve(resolvent, np.broadcast_to(fe.b[:, :1], (len(fe.z), nx, 1)))
    col = np.einsum("ij,kjl->kil", fe.c, xb)[:, :, 0] + fe.d[:, 0]
    fe.p_pos, fe.p_meas = col[:, 0], col[:, 1]
    fe.k_ref = 1.0 if loop.unity_sensor else loop.sensor.gain
    fe.sign = loop.sign
    fe.method = loop.ecu.discretization
    return fe


def _definition_loop(definition, plant, op):
    """The loop of ``definition`` at the trimmed ``op`` (what
    :func:`design.plant_loops.definition_loop` builds, without trimming again)."""
    from design.loops import FeedbackLoop
    from design.plant_loops import loop_ecu, loop_sensor
    from linearize import linearize

    d = definition
    inputs = [d.actuator] + ([d.disturbance] if d.disturbance else [])
    sys = linearize(plant, op, inputs=inputs, outputs=[d.output])
    return FeedbackLoop(d.name, sys, actuator=d.actuator, output=d.output,
                        disturbance=d.disturbance, sensor=loop_sensor(d, plant),
                        ecu=loop_ecu(d, plant), bias=float(op.input(d.actuator)),
                        operating_point=d.point_values(plant, op), output_unit=d.output_unit,
                        actuator_unit=d.actuator_unit, disturbance_unit=d.disturbance_unit,
                        measurement=d.sensor.measurement)


class _Evaluator:
    """A loop's sample evaluation, built once per process (plant, schedule, spec)."""

    def __init__(self, ctx: RobustContext):
        from design.artifacts import design_from_dict, load_artifact
        from design.registry import loop_definition
        from design.scheduling import GainSchedule

        self.ctx = ctx
        self.definition = loop_definition(ctx.loop)
        self.plant = self.definition.load_plant()
        self.uncertainty: UncertaintySet = load_uncertainty(
            self.plant, uncertainty_file(ctx),
            operating=_operating_variables(self.definition, self.plant))
        self.schedule = self.fixed = None
        if ctx.governor_design is not None:
            design = design_from_dict(json.loads(ctx.governor_design), "governor design")
        else:
            design = load_artifact(artifact_file(ctx), loop=ctx.loop)
        if isinstance(design, GainSchedule):
            self.schedule = design
            self.spec = design.spec
        else:
            self.fixed = design.controller
            self.spec = design.spec

    def point(self, operating: dict) -> dict:
        out = {}
        for var in self.definition.scheduling:
            if var.name in operating:
                out[var.name] = operating[var.name]
        if self.ctx.loop == "governor":
            out = {"fuel_fraction": operating.get("fuel_fraction", 1.0)}
        return out

    def controller(self, point):
        if self.fixed is not None:
            return self.fixed
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return self.schedule.controller_at(point, warn=False)

    def loop_at(self, values, controller=None):
        """``(loop, plant, op, point)`` of the sample ``values`` with ``controller``
        (default: the design's at the sample's point); ``op`` is None for the governor."""
        overrides, operating = self.uncertainty.realize(values, self.plant.params)
        plant = self.plant.with_values(overrides)
        point = self.point(operating)
        ctrl = controller if controller is not None else self.controller(point)
        if self.ctx.loop == "governor":
            from design.governor import governor_loop_from_plant

            loop = governor_loop_from_plant(point, plant=plant)
            op = None
        else:
            from design.plant_loops import operating_point

            _plant, op = operating_point(self.definition, point, plant=plant)
            loop = _definition_loop(self.definition, plant, op)
        return loop.with_controller(ctrl), plant, op, point

    def linear_metrics(self, fe, ctrl) -> dict:
        """The fast evaluator's metrics of ``ctrl`` and the peak sensitivity ``Ms``."""
        m = fe.metrics(ctrl)
        numd, dend = fe.controller_discrete(ctrl)
        lz = np.polyval(numd, fe.z) / np.polyval(dend, fe.z) * fe.p_meas
        m["sensitivity_peak"] = float(np.max(np.abs(1.0 / (1.0 + lz))))
        return m

    def governor_step_applies(self, ctrl) -> bool:
        """The sampled closed-loop engine runs the shipped outer loop
        (:func:`validation.engine_closed_loop.engine_design`): its governor is the design
        evaluated when that was tuned the same way (the default); a governor from a
        design artifact with other gains has no nonlinear step."""
        from .engine_closed_loop import engine_design

        shipped = engine_design()[1]["designs"]["governor"].controller
        return (ctrl.structure == shipped.structure
                and all(math.isclose(ctrl.gains[k], v, rel_tol=1e-9)
                        for k, v in shipped.gains.items()))

    def governor_step_duration(self) -> float:
        """The governor step's record [s]: the spec's settling time (4 s), by which the
        step must be inside its 2 % band (``step_duration`` of the context: another)."""
        return float(self.ctx.step_duration or self.spec.settling_time
                     or GOVERNOR_STEP_DURATION)

    def governor_step(self, plant, loop) -> dict:
        """The governor's nonlinear step on the sampled engine: the closed-loop engine
        (:func:`validation.engine_closed_loop.closed_loop_engine`: the sampled engine, the
        FCU lag, the vane loops, the governor with its limiters and schedules, as
        shipped) trimmed at the sample's load (the load torque its own trim at the
        sample's fuel fraction found), then a step of :data:`GOVERNOR_STEP` of the PT
        speed reference run as the ECU runs it
        (:func:`validation.engine_closed_loop.simulate_sampled_engine`: the discrete
        law every sample, CVODES between) over :meth:`governor_step_duration`; the
        step's overshoot, settling time (2 % band) and the error left at the end
        (:func:`validation.closed_loop.step_metrics`)."""
        from .closed_loop import step_metrics
        from .engine_closed_loop import closed_loop_engine, engine_design, simulate_sampled_engine

        outer = engine_design()[1]
        cl = closed_loop_engine(plant, outer)
        op = cl.steady(float(loop.operating_point["load_torque"]))
        ref = float(op.input("pt_speed_reference"))
        dt = outer["designs"]["governor"].loop.ecu.sample_time
        duration = self.governor_step_duration()
        t = np.round(np.arange(0.0, duration + 0.5 * dt, dt), 9)
        y = simulate_sampled_engine(cl, t, op, {"pt_speed_reference": ref * (1 + GOVERNOR_STEP)})
        y0 = float(y["pt_speed"][0])
        nl = step_metrics(t, y["pt_speed"], y0, ref * (1 + GOVERNOR_STEP))
        return {"nonlinear_overshoot_pct": float(nl["overshoot_pct"]),
                "nonlinear_settling_time_s": float(nl["settling_time_s"]),
                "nonlinear_steady_state_error_pct": float(nl["steady_state_error_pct"])}

    def evaluate(self, values, nonlinear: bool | None = None, index: int | None = None) -> dict:
        """Metrics and checks of the loop at the sample ``values`` (SI, the uncertainty
        set's order); ``index``: the sample's, which seeds its sensor noise and delay
        jitter in the nonlinear step (:func:`_imperfections`)."""
        from design.tuning import spec_table

        loop, plant, op, point = self.loop_at(values)
        ctrl = loop.controller
        fe = _fast_evaluator(loop, self.spec.load_step, self.spec.load_time)
        m = self.linear_metrics(fe, ctrl)
        checks = {r.name: bool(r.met) for r in spec_table(self.spec, m, loop.output_unit)}
        _overrides, operating = self.uncertainty.realize(values, self.plant.params)
        signals = {k: operating[k] for k in SIGNAL_SOURCES if k in operating}
        if signals:
            m.update(_signal_metrics(fe, ctrl, m, signals))
            if "phase_margin_with_jitter_deg" in m and self.spec.phase_margin_deg is not None:
                checks["phase_margin_with_jitter"] = bool(
                    m["phase_margin_with_jitter_deg"] >= self.spec.phase_margin_deg)
        run_nl = self.ctx.nonlinear if nonlinear is None else nonlinear
        if run_nl and op is not None:
            from .closed_loop import simulate_sampled_loop, step_metrics

            cases = self.definition.validation
            size = cases.small_step(plant, point)
            # half the report's step: the step settles well within it (IGV: 0.11 of
            # 0.2 s; FCU 30 of 75 ms), and the nonlinear step is most of a sample's cost
            duration = self.ctx.step_duration or ROBUST_STEP_FRACTION * cases.step_duration
            # the step of validation.closed_loop.compare_step, without its linear overlay
            y_name = loop.output
            y0 = (float(op.output(y_name)) if y_name in plant.output_names
                  else float(op.state(y_name)))
            sim = simulate_sampled_loop(plant, None, loop, duration, lambda t: y0 + size, x0=op,
                                        **_imperfections(self.ctx.seed, index, signals,
                                                         duration, loop.ecu.sample_time))
            nl = step_metrics(sim.time, sim.outputs[y_name], y0, y0 + size)
            m["nonlinear_overshoot_pct"] = float(nl["overshoot_pct"])
            m["nonlinear_settling_time_s"] = float(nl["settling_time_s"])
            m["nonlinear_steady_state_error_pct"] = float(nl["steady_state_error_pct"])
        elif run_nl and self.ctx.loop == "governor" and self.governor_step_applies(ctrl):
            nl = self.governor_step(plant, loop)
            m.update(nl)
        if any(k.startswith("nonlinear_") for k in m):
            limit = (self.spec.overshoot_pct if self.spec.overshoot_pct is not None
                     else m["overshoot_pct"]) + NONLINEAR_OVERSHOOT_TOLERANCE
            checks["nonlinear_overshoot"] = bool(m["nonlinear_overshoot_pct"] <= limit)
            # the governor's record ends at the spec's settling time, where the engine's
            # slow thermal modes still creep inside the settling band: the bound is the band
            bound = (GOVERNOR_BAND_PCT if self.ctx.loop == "governor"
                     else NONLINEAR_STEADY_ERROR_PCT)
            checks["nonlinear_steady_state_error"] = bool(
                m["nonlinear_steady_state_error_pct"] <= bound)
        metrics = {k: (bool(v) if isinstance(v, (bool, np.bool_)) else float(v))
                   for k, v in m.items()}
        return {"values": self.uncertainty.as_dict(values), "metrics": metrics,
                "checks": checks, "passed": all(checks.values())}


#: the noise stream of an evaluation without a sample index (worst case, sensitivity)
_UNINDEXED_STREAM = 2**32 + 1


def _imperfections(seed: int, index: int | None, signals: dict, duration: float,
                   dt: float) -> dict:
    """The sample's sensor and ECU imperfections for the nonlinear step
    (:func:`validation.closed_loop.simulate_sampled_loop`'s ``read_noise``,
    ``quantisation`` and ``delay_jitter``): white Gaussian read noise of rms
    ``lvdt_noise`` at each ECU sample, the read rounded to ``lvdt_quantisation``, and
    each sample's extra delay drawn uniformly in ``[0, ecu_delay_jitter]``; drawn from
    ``SeedSequence(seed, spawn_key=(index, 1))`` (a stream of its own, beside the
    sample's values), so a sample's noise is the same on any backend and worker."""
    out: dict = {}
    if not signals:
        return out
    key = (index, 1) if index is not None else (_UNINDEXED_STREAM,)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))
    n = int(round(duration / dt))
    noise = rng.standard_normal(n)  # drawn whether used or not: fixed stream positions
    late = rng.random(n)
    if signals.get("lvdt_noise", 0.0) > 0:
        out["read_noise"] = signals["lvdt_noise"] * noise
    if signals.get("lvdt_quantisation", 0.0) > 0:
        out["quantisation"] = float(signals["lvdt_quantisation"])
    if signals.get("ecu_delay_jitter", 0.0) > 0:
        out["delay_jitter"] = signals["ecu_delay_jitter"] * late
    return out


def h2_discrete(h, theta) -> float:
    """``sqrt((1/pi) int_0^pi |H(e^jtheta)|^2 dtheta)``: the rms output of ``H`` per unit
    rms of white noise at the sample rate (the discrete H2 norm), by the trapezoidal rule
    on the loop's frequency grid (below its first point the band is under 1e-5 of it)."""
    from scipy.integrate import trapezoid

    return float(math.sqrt(trapezoid(np.abs(h) ** 2, theta) / math.pi))


def _signal_metrics(fe, ctrl, m: dict, signals: dict) -> dict:
    """Sensor and ECU imperfections on the sampled linear loop:

    - ``noise_position_rms`` [m], ``noise_current_rms`` [A]: LVDT noise ``sigma_n`` and
      quantisation ``q`` as white measurement noise of variance ``sigma_n^2 + q^2/12``
      (Widrow's model of a quantiser), through ``C P / (1 + L)`` and ``C / (1 + L)``;
    - ``phase_margin_with_jitter_deg``: the phase margin less the lag of the worst extra
      delay ``tau`` at the crossover, ``PM - 360 f_c tau``.
    """
    out = {}
    if "lvdt_noise" in signals or "lvdt_quantisation" in signals:
        sigma = math.sqrt(signals.get("lvdt_noise", 0.0) ** 2
                          + signals.get("lvdt_quantisation", 0.0) ** 2 / 12.0)
        numd, dend = fe.controller_discrete(ctrl)
        cz = np.polyval(numd, fe.z) / np.polyval(dend, fe.z)
        s_resp = 1.0 / (1.0 + cz * fe.p_meas)
        theta = fe.w * fe.dt
        out["noise_position_rms"] = sigma * h2_discrete(cz * fe.p_pos * s_resp, theta)
        out["noise_current_rms"] = sigma * h2_discrete(cz * s_resp, theta)
    if "ecu_delay_jitter" in signals and math.isfinite(m.get("crossover_hz", math.nan)):
        out["phase_margin_with_jitter_deg"] = (m["phase_margin_deg"] - 360.0 * m["crossover_hz"]
                                               * signals["ecu_delay_jitter"])
    return out


_EVALUATORS: dict = {}


def _evaluator(ctx: RobustContext) -> _Evaluator:
    ev = _EVALUATORS.get(ctx)
    if ev is None:
        ev = _EVALUATORS[ctx] = _Evaluator(ctx)
    return ev


def evaluate_sample(ctx: RobustContext, index: int) -> dict:
    """Sample ``index`` of the run ``ctx``, alone: the same result whether computed in
    a run of any size on any backend, or here (how a worst sample is reproduced)."""
    ev = _evaluator(ctx)
    return ev.evaluate(ev.uncertainty.sample(ctx.seed, index), index=index)


@dataclass(frozen=True)
class SampleTask:
    """``task(index)`` for the executor (picklable: the context only)."""

    ctx: RobustContext

    def __call__(self, index: int) -> dict:
        return evaluate_sample(self.ctx, index)


# ------------------------------------------------------------------------- statistics
def clopper_pearson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Exact (Clopper-Pearson) interval of a binomial proportion ``k/n``: the beta
    quantiles ``B(a/2; k, n-k+1)`` and ``B(1-a/2; k+1, n-k)``; conservative (coverage at
    least ``confidence`` for every true yield)."""
    from scipy.stats import beta

    if n <= 0:
        return 0.0, 1.0
    a = 1.0 - confidence
    lo = 0.0 if k == 0 else float(beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi


def _finite(v) -> float | None:
    return float(v) if v is not None and math.isfinite(v) else None


@dataclass
class RobustResult:
    """The summary of a run (see the module notes); :meth:`to_dict` is ``robust.json``."""

    loop: str
    seed: int
    samples: int
    uncertainty: UncertaintySet
    outcomes: list
    spec: dict
    yield_target: float
    yields: dict = field(default_factory=dict)
    sensitivity: list = field(default_factory=list)
    worst_case: dict | None = None
    robust_tuning: dict | None = None

    @property
    def failed(self) -> list:
        return [o for o in self.outcomes if not o.ok]

    @property
    def overall_yield(self) -> float:
        return self.yields["overall"]["yield"]

    @property
    def passed(self) -> bool:
        return self.overall_yield >= self.yield_target

    def metric_values(self, key: str) -> np.ndarray:
        return np.array([o.result["metrics"].get(key, math.nan) for o in self.outcomes if o.ok],
                        dtype=float)

    def worst_sample(self, key: str = "disk_margin"):
        ok = [o for o in self.outcomes if o.ok and key in o.result["metrics"]]
        if not ok:
            return None
        return min(ok, key=lambda o: (o.result["metrics"][key], o.index))

    def distributions(self) -> dict:
        out = {}
        for key, label, unit in METRICS:
            v = self.metric_values(key)
            v = v[np.isfinite(v)]
            if v.size == 0:
                continue
            out[key] = {"label": label, "unit": unit, "min": float(v.min()),
                        "p05": float(np.percentile(v, 5)), "median": float(np.median(v)),
                        "p95": float(np.percentile(v, 95)), "max": float(v.max())}
        return out

    def to_dict(self) -> dict:
        worst = {}
        for key in ("disk_margin", "phase_margin_deg", "gain_margin_db"):
            w = self.worst_sample(key)
            if w is not None:
                worst[key] = {"index": w.index, "seed": self.seed,
                              "value": w.result["metrics"][key],
                              "parameters": self.uncertainty.display(
                                  [w.result["values"][n] for n in self.uncertainty.names]),
                              "passed": w.result["passed"]}
        return {
            "format": ROBUST_FORMAT, "loop": self.loop, "seed": self.seed,
            "samples": self.samples, "uncertainty_file": self.uncertainty.source,
            "uncertainty": self.uncertainty.table(), "spec": self.spec,
            "yield_target": self.yield_target, "passed": self.passed,
            "yields": self.yields,
            "failed_samples": {"count": len(self.failed),
                               "samples": [{"index": o.index, "reason": o.reason}
                                           for o in self.failed[:100]]},
            "distributions": self.distributions(), "worst_samples": worst,
            "sensitivity": self.sensitivity, "worst_case": self.worst_case,
            "robust_tuning": self.robust_tuning,
            "reproduce": "validation.robust.evaluate_sample(ctx, index) with the run's "
                         "loop, uncertainty file and seed",
        }

    def samples_csv(self) -> str:
        """One row per sample: index, values (display units), metrics, checks, reason."""
        names = self.uncertainty.names
        units = {e.name: e.display_unit for e in self.uncertainty.entries}
        mkeys = sorted({k for o in self.outcomes if o.ok for k in o.result["metrics"]
                        if not isinstance(o.result["metrics"][k], bool)})
        ckeys = sorted({k for o in self.outcomes if o.ok for k in o.result["checks"]})
        buf = io.StringIO()
        head = (["index"] + [f"{n} [{units[n]}]" if units[n] else n for n in names] + mkeys
                + [f"check_{c}" for c in ckeys] + ["passed", "reason"])
        buf.write(",".join(head) + "\n")
        for o in self.outcomes:
            vals = self.uncertainty.display(self.uncertainty.sample(self.seed, o.index))
            row = [str(o.index)] + [repr(float(vals[n])) for n in names]
            if o.ok:
                row += [repr(float(o.result["metrics"].get(k, math.nan))) for k in mkeys]
                row += [str(int(o.result["checks"].get(c, False))) for c in ckeys]
                row += [str(int(o.result["passed"])), ""]
            else:
                row += [""] * (len(mkeys) + len(ckeys)) + ["0", '"' + o.reason.replace(
                    '"', "'") + '"']
            buf.write(",".join(row) + "\n")
        return buf.getvalue()

    def sensitivity_csv(self) -> str:
        buf = io.StringIO()
        buf.write("rank,parameter,metric,unit,effect_finite_difference,effect_regression\n")
        for r in self.sensitivity:
            fd = "" if r["finite_difference"] is None else repr(r["finite_difference"])
            rg = "" if r["regression"] is None else repr(r["regression"])
            buf.write(f"{r['rank']},{r['parameter']},{r['metric']},{r['unit']},{fd},{rg}\n")
        return buf.getvalue()

    def figures(self) -> dict:
        """``{"histograms": fig, "cdf": fig}`` (matplotlib, not yet saved)."""
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib.figure import Figure

        keys = [k for k in METRICS if np.isfinite(self.metric_values(k[0])).any()]
        figs = {}
        for kind in ("histograms", "cdf"):
            fig = Figure(figsize=(12, 2.6 * math.ceil(len(keys) / 4)))
            for j, (key, label, unit) in enumerate(keys):
                ax = fig.add_subplot(math.ceil(len(keys) / 4), 4, j + 1)
                v = self.metric_values(key)
                v = np.sort(v[np.isfinite(v)])
                if kind == "histograms":
                    ax.hist(v, bins=min(40, max(5, v.size // 10)), color="C0")
                else:
                    ax.step(v, np.arange(1, v.size + 1) / v.size, where="post")
                    ax.set_ylim(0, 1)
                lim = _spec_limit(self.spec, key)
                if lim is not None:
                    ax.axvline(lim, color="C3", ls="--", lw=1)
                ax.set_title(f"{label} [{unit}]", fontsize=9)
                ax.tick_params(labelsize=8)
            fig.suptitle(f"{self.loop}: {self.samples} samples, seed {self.seed} "
                         f"(red: spec limit)", fontsize=10)
            fig.tight_layout()
            figs[kind] = fig
        return figs


def _spec_limit(spec: dict, key: str):
    mapping = {"phase_margin_deg": ("phase_margin_deg", 1.0),
               "gain_margin_db": ("gain_margin_db", 1.0), "disk_margin": ("disk_margin", 1.0),
               "bandwidth_hz": ("bandwidth", 1 / (2 * math.pi)),
               "overshoot_pct": ("overshoot_pct", 1.0), "settling_time_s": ("settling_time", 1.0),
               "steady_state_error": ("steady_state_error", 1.0)}
    if key not in mapping or spec.get(mapping[key][0]) is None:
        return None
    return spec[mapping[key][0]] * mapping[key][1]


def _yields(outcomes, confidence: float = 0.95) -> dict:
    n = len(outcomes)
    names = sorted({c for o in outcomes if o.ok for c in o.result["checks"]})
    out = {}
    for c in names:
        k = sum(1 for o in outcomes if o.ok and o.result["checks"].get(c, False))
        lo, hi = clopper_pearson(k, n, confidence)
        out[c] = {"passed": k, "samples": n, "yield": k / n if n else 0.0,
                  "interval": [lo, hi]}
    k = sum(1 for o in outcomes if o.ok and o.result["passed"])
    lo, hi = clopper_pearson(k, n, confidence)
    out["overall"] = {"passed": k, "samples": n, "yield": k / n if n else 0.0,
                      "interval": [lo, hi], "failed_samples": sum(not o.ok for o in outcomes),
                      "confidence": confidence, "method": "Clopper-Pearson"}
    return out


# ------------------------------------------------------------------------ sensitivity
SENSITIVITY_METRICS = ("disk_margin", "phase_margin_deg", "gain_margin_db", "bandwidth_hz",
                       "load_error")


def sensitivity(ctx: RobustContext, outcomes=(), metrics=SENSITIVITY_METRICS,
                step: float = 0.05) -> list[dict]:
    """Which uncertain quantities cost the most margin.

    For each metric and each quantity: the change of the metric across the quantity's
    half box, ``dm/dx * (hi - lo)/2``, by central differences at nominal (step ``step``
    of the half box, linear evaluation), and the same effect from a least-squares fit of
    the metric on the samples' values scaled to the half box (the cross-check: the two
    agree where the metric is close to linear over the box). Ranked per metric by the
    finite-difference effect's magnitude."""
    ev = _evaluator(ctx)
    u = ev.uncertainty
    nominal = u.nominal()
    lo, hi = u.box()
    half = 0.5 * (hi - lo)
    base = ev.evaluate(nominal, nonlinear=False)["metrics"]
    fd = {m: np.full(len(u), math.nan) for m in metrics}
    for j in range(len(u)):
        if half[j] <= 0:
            continue
        h = step * half[j]
        xp, xm = nominal.copy(), nominal.copy()
        xp[j] = min(nominal[j] + h, hi[j])
        xm[j] = max(nominal[j] - h, lo[j])
        try:
            mp = ev.evaluate(xp, nonlinear=False)["metrics"]
            mm = ev.evaluate(xm, nonlinear=False)["metrics"]
        except Exception:  # a quantity whose step fails to trim: no derivative
            continue
        for m in metrics:
            if m in mp and m in mm:
                fd[m][j] = (mp[m] - mm[m]) / (xp[j] - xm[j]) * half[j]
    ok = [o for o in outcomes if o.ok]
    reg = {m: [None] * len(u) for m in metrics}
    if len(ok) > len(u) + 2:
        scale = np.where(half > 0, half, 1.0)
        x = np.array([[o.result["values"][n] for n in u.names] for o in ok])
        x = (x - nominal) / scale
        a = np.column_stack([np.ones(len(ok)), x])
        for m in metrics:
            y = np.array([o.result["metrics"].get(m, math.nan) for o in ok], dtype=float)
            keep = np.isfinite(y)
            if keep.sum() > len(u) + 2:
                coef = np.linalg.lstsq(a[keep], y[keep], rcond=None)[0]
                reg[m] = [float(c) for c in coef[1:]]
    units = dict((k, unit) for k, _l, unit in METRICS)
    units["load_error"] = ev.definition.output_unit
    rows = []
    for m in metrics:
        if m not in base:
            continue
        order = sorted(range(len(u)), key=lambda j: -abs(fd[m][j]) if math.isfinite(fd[m][j])
                       else 0.0)
        for rank, j in enumerate(order, 1):
            rows.append({"metric": m, "unit": units.get(m, ""), "rank": rank,
                         "parameter": u.names[j], "nominal_metric": _finite(base[m]),
                         "finite_difference": _finite(fd[m][j]),
                         "regression": None if reg[m][j] is None else _finite(reg[m][j])})
    return rows


# ------------------------------------------------------------------------- worst case
def worst_case(ctx: RobustContext, outcomes=(), objective: str = "disk_margin",
               starts_from_samples: int = 3, random_starts: int = 2,
               budget: int = 400) -> dict:
    """The smallest ``objective`` over the uncertainty box (the tolerance boxes and
    +-3 sigma ranges, :attr:`plants.uncertainty.Uncertain.box`).

    L-BFGS-B (scipy, forward differences) in the box scaled to the unit cube, started
    from the ``starts_from_samples`` worst Monte Carlo samples and ``random_starts``
    points drawn from ``ctx.seed``, with at most ``budget`` linear evaluations in all; the
    best point seen (a start included, so never worse than the worst sample) is then
    checked with the nonlinear step. Returns its values, metrics and checks, and the
    Monte Carlo minimum for comparison."""
    from scipy.optimize import minimize

    ev = _evaluator(ctx)
    u = ev.uncertainty
    lo, hi = u.box()
    width = hi - lo  # a fixed quantity (zero width) stays at its value
    span = np.where(width > 0, width, 1.0)
    best = {"value": math.inf, "x": None}
    count = [0]

    class _Budget(Exception):
        pass

    def f(z):
        if count[0] >= budget:
            raise _Budget
        count[0] += 1
        x = lo + np.clip(z, 0.0, 1.0) * width
        try:
            v = float(ev.evaluate(x, nonlinear=False)["metrics"][objective])
        except Exception:
            return 1e6  # a point that does not trim is not a margin
        if not math.isfinite(v):
            v = 1e6
        if v < best["value"]:
            best.update(value=v, x=x.copy())
        return v

    ok = sorted((o for o in outcomes if o.ok and objective in o.result["metrics"]),
                key=lambda o: (o.result["metrics"][objective], o.index))
    mc_min = ok[0].result["metrics"][objective] if ok else None
    starts = [np.array([o.result["values"][n] for n in u.names]) for o in
              ok[:starts_from_samples]]
    rng = np.random.default_rng(np.random.SeedSequence(ctx.seed, spawn_key=(2**32,)))
    starts += [lo + rng.random(len(u)) * width for _ in range(random_starts)]
    if not starts:
        starts = [u.nominal()]
    runs = []
    per_start = max(2 * (len(u) + 1), budget // len(starts))
    for x0 in starts:
        if count[0] >= budget:
            break
        z0 = (np.asarray(x0) - lo) / span
        before = count[0]
        try:
            minimize(f, z0, method="L-BFGS-B", bounds=[(0.0, 1.0)] * len(u),
                     options={"maxfun": per_start, "eps": 1e-4, "maxiter": 50})
        except _Budget:
            pass
        runs.append({"start": u.display(x0), "evaluations": count[0] - before})
    if best["x"] is None:
        return {"objective": objective, "found": False, "evaluations": count[0],
                "monte_carlo_minimum": mc_min}
    try:
        check = ev.evaluate(best["x"], nonlinear=ctx.nonlinear)
        reason = None
    except Exception as exc:
        check, reason = None, f"{type(exc).__name__}: {exc}"
    return {"objective": objective, "found": True, "value": best["value"],
            "parameters": u.display(best["x"]), "values_si": u.as_dict(best["x"]),
            "evaluations": count[0], "starts": runs, "monte_carlo_minimum": mc_min,
            "at_most_monte_carlo_minimum": mc_min is None or best["value"] <= mc_min,
            "metrics": None if check is None else check["metrics"],
            "checks": None if check is None else check["checks"],
            "passed": None if check is None else check["passed"],
            "nonlinear_check_error": reason}


# ---------------------------------------------------------------------- robust tuning
def spec_slack(spec, metrics: dict, output_unit: str = "m") -> float:
    """The smallest relative slack of a loop's spec rows (``design.tuning.spec_table``):
    ``achieved/required - 1`` for a minimum, ``1 - achieved/required`` for a maximum,
    the tolerance left for a target; -10 when the loop is unstable. Positive: every
    requirement met with that relative margin."""
    from design.tuning import spec_table

    if not metrics.get("stable", False):
        return -10.0
    worst = math.inf
    for r in spec_table(spec, metrics, output_unit)[1:]:
        req, ach = float(r.required), float(r.achieved)
        if not math.isfinite(ach):
            return -10.0
        if r.kind == "min":
            slack = ach / req - 1.0
        elif r.kind == "max":
            slack = 1.0 - ach / req if req > 0 else -ach
        else:
            slack = spec.crossover_tolerance - abs(ach / req - 1.0)
        worst = min(worst, slack)
    return max(worst, -10.0)


def robust_tune(ctx: RobustContext, models: int = 12, budget: int = 150,
                validation: int = 40, worst_values=None) -> dict:
    """A fixed-structure controller tuned over a model set (multi-model tuning, like
    MATLAB's ``systune`` on a model array), next to the nominal design.

    The nominal design is the loop's shipped fixed design (``design/data/<loop>-full.
    design.json``, tuned at the default point; the governor's: tuned at rated power). The
    model set: the nominal plant, the first ``models`` samples of the run and, when given,
    the worst-case point ``worst_values`` (SI, the uncertainty set's order). The robust
    gains (same structure) maximize the smallest spec slack (:func:`spec_slack`) over the
    set, by Nelder-Mead in log-gains from the nominal gains, within ``budget``
    evaluations of the whole set. Both are then checked on ``validation`` fresh samples
    (indices from 10**9, not used in the tuning): the fraction meeting every linear spec
    row."""
    from scipy.optimize import minimize

    from design.artifacts import default_artifact
    from design.controllers import Controller

    ev = _evaluator(ctx)
    u = ev.uncertainty
    if ctx.governor_design is not None:
        from design.artifacts import design_from_dict

        nominal = design_from_dict(json.loads(ctx.governor_design), "governor design")
    else:
        nominal = default_artifact(ctx.loop, "design", "full")
    ctrl0 = nominal.controller
    spec = nominal.spec
    names = sorted(ctrl0.gains)

    def controller(logg):
        return Controller(ctrl0.structure, {k: float(math.exp(g)) for k, g in zip(names, logg)},
                          sign=ctrl0.sign, bias=ctrl0.bias, error_unit=ctrl0.error_unit,
                          output_name=ctrl0.output_name)

    def evaluators(value_sets):
        out = []
        for values in value_sets:
            try:
                loop, _p, _op, _pt = ev.loop_at(values, ctrl0)
            except Exception:  # a sample that does not trim is not a model
                continue
            out.append((_fast_evaluator(loop, spec.load_step, spec.load_time), loop.output_unit))
        return out

    sets = [u.nominal()] + [u.sample(ctx.seed, i) for i in range(models)]
    if worst_values is not None:
        sets.append(np.asarray(worst_values, dtype=float))
    tuning = evaluators(sets)

    def worst_slack(ctrl, fes):
        return min(spec_slack(spec, ev.linear_metrics(fe, ctrl), unit) for fe, unit in fes)

    def cost(logg):
        return -worst_slack(controller(logg), tuning)

    x0 = np.log([ctrl0.gains[k] for k in names])
    res = minimize(cost, x0, method="Nelder-Mead",
                   options={"maxfev": budget, "xatol": 1e-4, "fatol": 1e-6,
                            "initial_simplex": np.vstack([x0] + [x0 + 0.3 * e for e in
                                                                 np.eye(len(x0))])})
    robust = controller(res.x) if -res.fun >= -cost(x0) else ctrl0
    check = evaluators([u.sample(ctx.seed, 10**9 + i) for i in range(validation)])

    def summary(ctrl):
        slacks = [spec_slack(spec, ev.linear_metrics(fe, ctrl), unit) for fe, unit in check]
        return {"gains": dict(ctrl.gains), "worst_slack_tuning_set": worst_slack(ctrl, tuning),
                "worst_slack_validation": min(slacks) if slacks else None,
                "validation_yield": (sum(s >= 0 for s in slacks) / len(slacks)) if slacks
                else None}

    return {"structure": ctrl0.structure, "models": len(tuning), "validation_samples": len(check),
            "evaluations": int(res.nfev), "nominal": summary(ctrl0), "robust": summary(robust),
            "spec": spec.to_dict()}


def robust_design(loop: str, models: int = 12, *, seed: int = 0, worst_budget: int = 100,
                  uncertainty: str | None = None, jobs: int | None = 1) -> dict:
    """``turboctl design --robust``: the loop's fixed-structure controller tuned over
    ``models`` samples and the worst case of the shipped fixed design over the box
    (:func:`worst_case` on those samples), next to the nominal design
    (:func:`robust_tune`; linear evaluations)."""
    ctx = robust_context(loop, uncertainty, seed, nonlinear=False)
    outcomes = run_samples(SampleTask(ctx), models, jobs=jobs)
    wc = worst_case(ctx, outcomes, budget=worst_budget) if worst_budget > 0 else {}
    values = ([wc["values_si"][n] for n in _evaluator(ctx).uncertainty.names]
              if wc.get("found") else None)
    out = robust_tune(ctx, models, worst_values=values)
    out.update(loop=loop, seed=seed, uncertainty_file=str(uncertainty_file(ctx)),
               worst_case=None if not wc else {k: wc.get(k) for k in
                                               ("objective", "value", "parameters",
                                                "monte_carlo_minimum", "evaluations")})
    return out


# ------------------------------------------------------------------- report section
def robust_section(loop: str, n: int, *, seed: int = 0, jobs: int | None = None,
                   yield_target: float = 0.95, worst_budget: int = 100):
    """The report's robustness section of one loop (``turboctl report --robust N``):
    ``n`` samples with the nonlinear step, the yields as checks (the overall yield
    against ``yield_target``), the distributions, the worst sample and the worst case."""
    from .results import Check, FigureSpec, Section, Table, check_ge

    ctx = robust_context(loop, seed=seed)
    r = robust_run(ctx, n, jobs=jobs, yield_target=yield_target, worst_budget=worst_budget,
                   sensitivities=False)
    y = r.yields
    checks = [check_ge(f"{loop}: overall yield over {n} samples (95 % CI "
                       f"{100 * y['overall']['interval'][0]:.1f}.."
                       f"{100 * y['overall']['interval'][1]:.1f} %)",
                       100 * y["overall"]["yield"], 100 * yield_target, "%")]
    wc = r.worst_case or {}
    if wc.get("found"):
        # the search starts from the worst samples, so its minimum is at most theirs by
        # construction (reported in the detail); what can fail, and counts, is whether
        # the design still meets every spec at the worst point found (its nonlinear check)
        mc = wc["monte_carlo_minimum"]
        detail = (f"{wc['objective']} {wc['value']:.4g} at the worst case"
                  + ("" if mc is None else f", Monte Carlo minimum {mc:.4g}")
                  + (f"; the check failed: {wc['nonlinear_check_error']}"
                     if wc.get("nonlinear_check_error") else ""))
        checks.append(Check(f"{loop}: worst case over the box meets every spec",
                            wc.get("passed") is True, None, None, "", "is true", detail,
                            reason="a yes/no check: the specs at the worst case found"))
    rows = [{"check": k, "passed": v["passed"], "samples": v["samples"],
             "yield_pct": 100 * v["yield"], "ci_low_pct": 100 * v["interval"][0],
             "ci_high_pct": 100 * v["interval"][1]} for k, v in y.items()]
    dist = [{"metric": d["label"], "unit": d["unit"], **{k: d[k] for k in
             ("min", "p05", "median", "p95", "max")}} for d in r.distributions().values()]
    figs = r.figures()
    return Section(f"robust_{loop}", f"Robustness: {loop.upper()} over its uncertainty",
                   f"{n} samples of {r.uncertainty.source.rsplit('/', 1)[-1]} (seed {seed}), "
                   f"each trimmed, linearized and evaluated with the shipped design at its "
                   f"own operating point, with a nonlinear step (docs/robustness.md). "
                   f"{len(r.failed)} samples failed.",
                   checks=checks,
                   tables=[Table("Yield per check", list(rows[0]), rows),
                           Table("Distributions", list(dist[0]) if dist else [], dist)],
                   figures=[FigureSpec(f"robust_{loop}_{k}", f"{loop}: {k}", figure=f)
                            for k, f in figs.items()])


def robust_sections(n: int, loops=("igv", "pts", "fcu"), **kw) -> list:
    """The report's robustness sections (one per loop; a loop that cannot be evaluated
    is a failed check, not an abort)."""
    from .results import guarded

    out = []
    for loop in loops:
        out += guarded(f"robust_{loop}", f"Robustness: {loop.upper()}",
                       lambda loop=loop: robust_section(loop, n, **kw))
    return out


# ------------------------------------------------------------------------ the folder
def is_robust_folder(folder) -> bool:
    """A folder turboctl's ``robust`` wrote (its marker, and no file it does not write)."""
    folder = Path(folder)
    try:
        marker = json.loads((folder / ROBUST_MARKER).read_text())
    except (OSError, ValueError):
        return False
    if not isinstance(marker, dict) or marker.get("format") != ROBUST_FORMAT:
        return False
    return all(p.name in _OUTPUTS for p in folder.iterdir())


def marker_hash(folder) -> str | None:
    try:
        return json.loads((Path(folder) / ROBUST_MARKER).read_text()).get("inputs")
    except (OSError, ValueError, AttributeError):
        return None


def write_marker(folder, digest: str) -> None:
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    # atomically: a half-written marker would make the folder look foreign next time
    atomic_write_text(folder / ROBUST_MARKER,
                      json.dumps({"format": ROBUST_FORMAT, "inputs": digest}) + "\n", "--out")


def check_resume(folder, digest: str) -> None:
    """Refuse a folder whose samples belong to other inputs (before computing)."""
    folder = Path(folder)
    if folder.is_dir() and (folder / ROBUST_MARKER).exists() and marker_hash(folder) != digest:
        raise DataError(f"--out {folder}: holds a robust run of other inputs (loop, "
                              f"plant, parameter or uncertainty file, design, seed or sample "
                              f"count differ); give a new folder, or remove this one")


# ----------------------------------------------------------------------------- a run
def robust_run(ctx: RobustContext, n: int, *, out=None, jobs: int | None = None,
               scheduler: str | None = None, progress=None, yield_target: float = 0.95,
               worst: bool = True, worst_budget: int = 400, sensitivities: bool = True,
               batch: int | None = None, tune: bool = False,
               tune_models: int = 12) -> RobustResult:
    """Run ``n`` samples (cached in ``out/samples.jsonl`` when ``out`` is given; a rerun
    resumes), then the yields, the sensitivity ranking and the worst case."""
    if not isinstance(n, int) or not 1 <= n <= MAX_SAMPLES:
        raise DataError(f"robust: --samples {n!r}: give 1 .. {MAX_SAMPLES}")
    if not 0.0 <= yield_target <= 1.0:
        raise DataError(f"robust: yield target {yield_target!r} must lie in [0, 1]")
    cache = None
    if out is not None:
        digest = inputs_hash(ctx, n)
        check_resume(out, digest)
        write_marker(out, digest)
        cache = SampleCache(Path(out) / "samples.jsonl", digest)
    outcomes = run_samples(SampleTask(ctx), n, jobs=jobs, scheduler=scheduler, batch=batch,
                           cache=cache, progress=progress)
    ev = _evaluator(ctx)
    result = RobustResult(ctx.loop, ctx.seed, n, ev.uncertainty, outcomes,
                          ev.spec.to_dict(), yield_target)
    result.yields = _yields(outcomes)
    if sensitivities:
        result.sensitivity = sensitivity(ctx, outcomes)
    if worst:
        result.worst_case = worst_case(ctx, outcomes, budget=worst_budget)
    if tune:
        wc = result.worst_case or {}
        values = ([wc["values_si"][n] for n in ev.uncertainty.names] if wc.get("found")
                  else None)
        result.robust_tuning = robust_tune(ctx, tune_models, worst_values=values)
    return result
