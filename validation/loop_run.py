"""One designed loop run in the sampled closed loop on its nonlinear plant, with the
linear prediction beside it (``turboctl validate``).

:func:`run_loop` is the recipe the report's loop sections use
(:mod:`validation.loop_validation`), for one loop at one point and one case: the designed
controller (the shipped design artifact, the shipped gain schedule's controller at
another point, or a given :class:`design.tuning.Design`, e.g. a saved ``design --json``)
runs as the ECU law (:class:`design.ecu_law.EcuLaw`) in
:func:`validation.closed_loop.simulate_sampled_loop` on the nonlinear plant trimmed at
the point; the linear prediction is the same design's discrete closed loop
(python-control). A case is a reference step (default: the loop definition's small step)
or a step of a plant input (a disturbance); both start at ``t = 0`` from the trimmed
point. The checks are the design's specs: its spec table (linear, as designed) and the
specs a step response shows (overshoot, settling time, steady-state error; for a
disturbance on the loop's disturbance channel the load-error spec), measured on the
nonlinear run.

The governor is run on the engine plant with the FCU loop as the lag it was designed on
(:func:`design.fuel_actuator`), its speed measured directly (a unity sensor), the
governor's PI law in the ECU; the limiters and schedules are not in this loop (they are
the engine studies', :mod:`validation.engine_closed_loop`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np

from design.artifacts import default_artifact
from design.ecu_law import EcuLaw
from design.errors import DesignError
from design.plant_loops import build_loop, operating_point
from design.registry import loop_definition

from .closed_loop import simulate_sampled_loop, step_metrics
from .results import Check, check_le

__all__ = ["LoopRun", "run_loop", "loop_design", "check_governor_point"]

#: the governor's reference step when none is given, as a fraction of the PT speed
GOVERNOR_STEP_FRACTION = 0.01
#: the governor's run length when none is given [s]: twice its settling spec (4 s), so
#: that the PI's slow tail has ended (at 5 s a 1 % step is still 1.4 % of itself off)
GOVERNOR_DURATION = 8.0
#: the governor's scheduling point when none is given (rated fuel flow)
GOVERNOR_POINT = {"fuel_fraction": 1.0}


@dataclass
class LoopRun:
    """One closed-loop run: nonlinear and linear, their metrics and the spec checks.

    Attributes
    ----------
    loop : str
    point : dict
        The scheduling point (SI).
    source : str
        Where the controller came from (``shipped design``, ``shipped schedule at the
        point``, ``design FILE``...).
    case : str
        ``"step"`` or ``"disturbance"``.
    signal : str
        The stepped signal: ``reference`` or the plant input.
    size : float
        The step: of the reference [output SI unit] or of the input (new value minus
        the operating point's) [input SI unit].
    output, output_unit, actuator, actuator_unit : str
    time : ndarray
        [s], the ECU's samples.
    nonlinear : ndarray
        The controlled output on the nonlinear plant [output SI unit].
    linear : ndarray or None
        The linear prediction (None where the linear loop has no such input: a
        disturbance on another input than the loop's disturbance channel).
    actuator_values : ndarray
        The applied actuator signal of the nonlinear run.
    reference : ndarray
    metrics : dict
        ``{"nonlinear": {...}, "linear": {...}}``: step metrics (rise, settling time,
        overshoot, steady-state error) or disturbance metrics (peak and final deviation,
        the error at the spec's load time).
    checks : list of validation.results.Check
    design : design.tuning.Design
        The design whose controller ran (its loop at the point).
    """

    loop: str
    point: dict
    source: str
    case: str
    signal: str
    size: float
    output: str
    output_unit: str
    actuator: str
    actuator_unit: str
    time: np.ndarray
    nonlinear: np.ndarray
    linear: np.ndarray | None
    actuator_values: np.ndarray
    reference: np.ndarray
    metrics: dict
    checks: list = field(default_factory=list)
    design: object = None

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    @property
    def failed(self) -> list:
        return [c for c in self.checks if not c.passed]

    def to_dict(self) -> dict:
        """The run as plain data (SI; the arrays as lists)."""
        return {"loop": self.loop, "point": dict(self.point), "source": self.source,
                "case": self.case, "signal": self.signal, "size": self.size,
                "output": self.output, "output_unit": self.output_unit,
                "actuator": self.actuator, "actuator_unit": self.actuator_unit,
                "metrics": self.metrics, "passed": self.passed,
                "checks": [c.as_dict() for c in self.checks],
                "time_s": self.time, "nonlinear": self.nonlinear,
                "linear": self.linear, "actuator_values": self.actuator_values}


class _DesignAt:
    """The pieces of a design a run reads (loop, controller, spec, metrics, spec table)
    for a controller on the loop at another point: the metrics and the spec table of
    the linear discrete loop there, against the spec of the design it came from."""

    def __init__(self, loop, controller, spec):
        from design.analysis import loop_metrics
        from design.tuning import spec_table

        self.loop, self.controller, self.spec = loop, controller, spec
        self.metrics = loop_metrics(loop, True, load_step=spec.load_step,
                                    load_time=spec.load_time)
        self.table = spec_table(spec, self.metrics, loop.output_unit)


def loop_design(name: str, point: dict | None = None, design=None):
    """The design a run uses, and where it came from: ``(design, point, source)``.

    ``point`` may give some of the variables: the others are the design's. ``design``
    given (a :class:`design.tuning.Design` of loop ``name``): its controller, at its own
    point or, with another ``point``, on the loop rebuilt there. Not given: the
    shipped design (``design/data/<loop>-full.design.json``) at its point; with another
    ``point`` the shipped gain schedule's controller there; the governor, which ships
    none, is tuned at the point to its default spec.
    """
    definition = loop_definition(name)
    if name == "governor":
        check_governor_point(point, design)
    if design is not None:
        if design.loop.name != name:
            raise DesignError(f"validate --loop {name}: the design is of loop "
                              f"{design.loop.name!r}")
        own = _design_point(name, design)
        point = None if point is None else {**own, **point}  # the rest: the design's
        if point is None or _same_point(point, own):
            return design, own, "given design"
        loop = build_loop(name, point).with_controller(design.controller)
        return (_DesignAt(loop, design.controller, design.spec), point,
                "given design, its controller at this point")
    if name == "governor":
        from design.plant_loops import design_named_loop

        pt = dict(point or GOVERNOR_POINT)
        return design_named_loop(name, None, "pi", pt), pt, "tuned at the point (default spec)"
    shipped = default_artifact(name, "design", "full")
    if shipped is None:
        raise DesignError(f"validate --loop {name}: no shipped design; give --design FILE "
                          f"(turboctl design --loop {name} --json > FILE)")
    own = _design_point(name, shipped)
    point = None if point is None else {**own, **point}
    if point is None or _same_point(point, own):
        return shipped, own, "shipped design"
    gs = default_artifact(name, "schedule", "full")
    if gs is None:
        raise DesignError(f"validate --loop {name}: no shipped schedule for --at")
    definition.check_point(point)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a point off the grid is clamped: said below
        ctrl = gs.controller_at(point, warn=False)
    loop = build_loop(name, point).with_controller(ctrl)
    return (_DesignAt(loop, ctrl, shipped.spec), point,
            "shipped gain schedule's controller at the point")


def check_governor_point(point, design) -> None:
    """The governor runs on the engine plant with the FCU lag: a point and a design at a
    ``fuel_fraction`` only (the coupled plant's ``fuel_current`` and the corrected-speed
    loop are other plants)."""
    other = sorted(set(point or {}) - {"fuel_fraction"})
    if other:
        raise DesignError(f"validate --loop governor: --at {other[0]}: the governor runs "
                          f"on the engine plant with the FCU loop as a lag; give --at "
                          f"fuel_fraction=...")
    if design is not None and "fuel_fraction" not in design.loop.operating_point:
        raise DesignError("validate --loop governor --design: a design at fuel_fraction=... "
                          "is needed (turboctl design --loop governor --at "
                          "fuel_fraction=0.8 --json); this one is on another plant")


def _same_point(a: dict, b: dict) -> bool:
    return set(a) <= set(b) and all(math.isclose(float(a[k]), float(b[k]), rel_tol=1e-9)
                                    for k in a)


def _design_point(name: str, design) -> dict:
    """The scheduling point a design was made at (its loop's operating point, the
    definition's variables only)."""
    definition = loop_definition(name)
    op = design.loop.operating_point
    return {k: float(op[k]) for k in definition.variable_names if k in op}


def _governor_plant(engine, loop):
    """The engine with the FCU loop as the governor sees it (``fuel_demand`` in), its
    steady state at the loop's operating point."""
    from design.governor import fuel_actuator
    from linearize import trim
    from plants.compose import connect

    from .engine_closed_loop import fuel_lag_plant  # the same lag the studies use

    lag = fuel_lag_plant(fuel_actuator())
    plant = connect({"engine": engine, "fcu": lag}, {"engine.fuel_flow": "fcu.fuel_flow"},
                    prefixes={"engine": "", "fcu": ""}, name="engine_with_fcu_lag")
    info = loop.operating_point
    fix = {"pt_speed": float(info["pt_speed"])}
    # the engine alone first (the governor's own trim), then the pair from it: from the
    # design point the 21-state engine's trim at part load does not converge
    alone = trim(engine, fix={**fix, "fuel_flow": float(info["fuel_flow"])},
                 free=["load_torque"])
    x0 = [float(alone.state(n)) if n in engine.state_names else float(info["fuel_flow"])
          for n in plant.state_names]
    u0 = [float(alone.input(n)) if n in engine.input_names else float(info["fuel_flow"])
          for n in plant.input_names]
    op = trim(plant, fix={**fix, "fuel_demand": float(info["fuel_flow"])},
              free=["load_torque"], initial=(x0, u0))
    return plant, op


#: cutoff [rad/s] of the filter a unity sensor is run with in the sampled loop: the
#: highest the filter block admits; its 10 us time constant is 1 % of an ECU sample
UNITY_FILTER_CUTOFF = 1e5


class _MeasuredDirectly:
    """A unity-sensor loop seen by the sampled-loop simulation: the measurement is the
    plant's own output, read through a filter fast against the ECU sample
    (:data:`UNITY_FILTER_CUTOFF`)."""

    def __init__(self, loop):
        self._loop = loop

    def __getattr__(self, name):
        return getattr(self._loop, name)

    @property
    def measurement(self):
        return self._loop.output

    @property
    def sensor(self):
        from types import SimpleNamespace

        return SimpleNamespace(filter_cutoff=UNITY_FILTER_CUTOFF)


def run_loop(name: str, *, point: dict | None = None, design=None, step: float | None = None,
             disturbance: tuple[str, float] | None = None, duration: float | None = None,
             anti_windup: str = "back_calculation") -> LoopRun:
    """Run loop ``name``'s designed controller on its nonlinear plant (see the module
    notes).

    Parameters
    ----------
    name : str
        A registered loop (``igv``, ``pts``, ``fcu``, ``governor``).
    point : dict, optional
        Scheduling point (SI), e.g. ``{"supply_pressure": 15e5, "stroke_fraction": 0.3}``.
    design : design.tuning.Design, optional
        The controller to run (default: :func:`loop_design`).
    step : float, optional
        Reference step [output SI unit]; default the definition's small step (the
        governor: 1 % of its PT speed). Not with ``disturbance``.
    disturbance : (str, float), optional
        A plant input and the value it steps to at ``t = 0`` [SI].
    duration : float, optional
        [s]; default the definition's small-step duration (governor 8 s).
    """
    if step is not None and disturbance is not None:
        raise DesignError("validate: a reference step or a disturbance, not both")
    definition = loop_definition(name)
    d, point, source = loop_design(name, point, design)
    loop = d.loop
    if name == "governor":
        from plants import load

        plant, op = _governor_plant(load("engine"), loop)
        sim_loop = _MeasuredDirectly(loop)
        default_step = GOVERNOR_STEP_FRACTION * float(op.state("pt_speed"))
        default_duration = GOVERNOR_DURATION
    else:
        plant, op = operating_point(name, point)
        sim_loop = loop
        cases = definition.validation
        default_step = cases.small_step(plant, point) if cases else None
        default_duration = cases.step_duration if cases else 0.4
    duration = float(default_duration if duration is None else duration)
    law = EcuLaw.for_loop(loop, d.controller, anti_windup=anti_windup)
    out = loop.output
    y0 = float(op.state(out)) if out in plant.state_names else float(op.output(out))
    cl = loop.closed_loop(discrete=True)
    inputs = None
    if disturbance is None:
        size = float(default_step if step is None else step)
        if size == 0 or not math.isfinite(size):
            raise DesignError(f"validate --step: {size!r} is not a usable step")
        signal, case = "reference", "step"
        reference = y0 + size
        _check_reference(plant, out, y0, reference)
    else:
        signal, value = disturbance
        plant.input_index(signal)  # a SignalError naming an unknown input
        value = float(plant.check_value(signal, float(value)))
        size = value - float(op.input(signal))
        if size == 0:
            raise DesignError(f"validate --disturbance {signal}: the value is the "
                              f"operating point's; give another")
        case = "disturbance"
        reference = y0
        inputs = {signal: value}
    sim = simulate_sampled_loop(plant, law, sim_loop, duration, reference, x0=op,
                                inputs=inputs)
    t = sim.time
    y_nl = np.asarray(sim.outputs[out], dtype=float)
    channel = 0 if case == "step" else (1 if signal == loop.disturbance else None)
    y_lin = None
    if channel is not None:
        lin = control.forced_response(cl[0, channel], T=t, U=np.full(t.size, size))
        y_lin = y0 + np.asarray(lin.outputs).ravel()
    if case == "step":
        metrics = {"nonlinear": step_metrics(t, y_nl, y0, y0 + size),
                   "linear": step_metrics(t, y_lin, y0, y0 + size)}
    else:
        metrics = {"nonlinear": _disturbance_metrics(t, y_nl, y0, d.spec),
                   "linear": None if y_lin is None else
                   _disturbance_metrics(t, y_lin, y0, d.spec)}
    checks = _spec_checks(d, case, signal, size, metrics, loop, definition)
    return LoopRun(name, dict(point), source, case, signal, size, out, definition.output_unit,
                   loop.actuator, definition.actuator_unit, t, y_nl, y_lin,
                   np.asarray(sim.outputs[loop.actuator], dtype=float),
                   np.asarray(sim.outputs["reference"], dtype=float), metrics, checks, d)


def _disturbance_metrics(t, y, y0: float, spec) -> dict:
    """Peak and final deviation from the held position, and the deviation at the load
    spec's time after the step (``spec.load_time``) [output SI unit]."""
    dev = np.abs(np.asarray(y) - y0)
    k = int(np.searchsorted(t, float(getattr(spec, "load_time", 0.2) or 0.2)))
    return {"peak_deviation": float(dev.max()), "final_deviation": float(dev[-1]),
            "deviation_at_load_time": float(dev[min(k, dev.size - 1)]),
            "load_time_s": float(getattr(spec, "load_time", 0.2) or 0.2)}


def _check_reference(plant, output: str, start: float, reference: float) -> None:
    """Refuse a step whose reference leaves the controlled signal's declared range (a
    piston beyond its stroke): one line, before anything runs."""
    from plants.units import from_si

    sig = plant.signal(output)
    low, high = sig.low, sig.high
    if (low is None or reference >= low) and (high is None or reference <= high):
        return
    unit = sig.display_unit or sig.unit

    def show(v):
        return "..." if v is None else f"{from_si(float(v), sig.unit, unit):.6g}"

    raise DesignError(f"validate --step: the reference {show(start)} -> {show(reference)} "
                      f"{unit} leaves {output}'s range [{show(low)}, {show(high)}] {unit}")


def _spec_checks(d, case, signal, size, metrics, loop, definition) -> list[Check]:
    """The design's spec table (linear, as designed) and the specs the run shows on the
    nonlinear plant."""
    checks = [Check(f"spec {r.name} ({r.kind} {r.required:g} {r.unit}), linear loop",
                    bool(r.met), float(r.achieved), float(r.required), r.unit, r.kind,
                    "the linear discrete loop at the point")
              for r in d.table]
    spec, nl = d.spec, metrics["nonlinear"]
    if case == "step":
        if spec.overshoot_pct is not None:
            checks.append(check_le("overshoot (nonlinear step)", nl["overshoot_pct"],
                                   float(spec.overshoot_pct), "%"))
        if spec.settling_time is not None:
            checks.append(check_le("settling time, 2 % band (nonlinear step)",
                                   nl["settling_time_s"], float(spec.settling_time), "s"))
        limit = 100.0 * float(spec.steady_state_error) if spec.steady_state_error else 1.0
        checks.append(check_le("steady-state error at the end (nonlinear step)",
                               nl["steady_state_error_pct"], max(limit, 1.0), "% of step",
                               "limit: the spec's steady error or 1 % of the step, the "
                               "larger (a short run ends before the last 0.1 %)"))
    elif signal == loop.disturbance and spec.load_error is not None and spec.load_step:
        scale = abs(size) / float(spec.load_step)
        limit = float(spec.load_error) * scale
        checks.append(check_le(
            f"load error {nl['load_time_s']:g} s after the step (nonlinear)",
            nl["deviation_at_load_time"], limit, definition.output_unit,
            f"spec {spec.load_error:g} {definition.output_unit} for a {spec.load_step:g} "
            f"{definition.disturbance_unit} step, scaled to this step's {abs(size):g}"))
    return checks
