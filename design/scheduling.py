"""Gain scheduling: a design at every point of a grid, gains interpolated between them.

:func:`schedule` tunes one controller structure at every point of a rectangular grid of
scheduling variables (EHSA: supply pressure x stroke fraction; FCU: pump speed x valve
opening), from a :func:`linearize.model_set` sweep (trim by continuation and exact
linearization at every point), a loop factory, or given loops. The result, a
:class:`GainSchedule`, holds the gains and the operating-point current on the grid, each
design's metrics and spec verdict, a smoothness check, and the interpolated controller:

- :meth:`GainSchedule.gains_at`: scipy ``RegularGridInterpolator`` (linear); a point
  outside the grid is clamped to its edge, with a :class:`ScheduleClampWarning` and
  ``clamped=True`` in the result;
- :meth:`GainSchedule.block`: a :class:`~design.blocks.ControllerBlock` whose gains are
  CasADi ``interpolant('linear')`` of the (clamped) scheduling inputs, with an output
  ``schedule_clamped``; :meth:`GainSchedule.nlsys` the same as a
  ``control.NonlinearIOSystem``.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.interpolate import RegularGridInterpolator

from plants.units import display_unit, from_si

from .blocks import ControllerBlock
from .controllers import STRUCTURES, Controller
from .ecu_law import ScheduledEcuLaw
from .errors import DesignError
from .plant_loops import POINT_UNITS, loops_from_model_set
from .registry import default_spec, loop_definition, loop_names
from .serialize import ARTIFACT_FORMAT, clean
from .specs import LoopSpec, parse_spec
from .structures import gain_unit
from .tuning import tune

__all__ = ["GainSchedule", "ScheduleClampWarning", "schedule", "schedule_from_models",
           "schedule_named_loop", "gain_curves", "smoothness"]


class ScheduleClampWarning(UserWarning):
    """A scheduling variable outside the grid: the gains were clamped at the edge."""


def smoothness(values: np.ndarray) -> float:
    """Largest relative change of ``values`` between grid neighbours along any axis:
    ``max |g_i+1 - g_i| / max(|g_i|, |g_i+1|)``."""
    worst = 0.0
    for axis in range(values.ndim):
        a = np.moveaxis(values, axis, 0)
        if a.shape[0] < 2:
            continue
        d = np.abs(np.diff(a, axis=0))
        m = np.maximum(np.abs(a[1:]), np.abs(a[:-1]))
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.where(m > 0, d / m, 0.0)
        worst = max(worst, float(np.max(rel)))
    return worst


@dataclass
class GainSchedule:
    """Gains of one structure over a grid of scheduling variables.

    Attributes
    ----------
    loop : str
    structure : str
    variables : list of str
    axes : list of ndarray
        Increasing grid values of each variable (SI).
    gains : dict of ndarray
        Gain name -> values on the grid (shape: the axes' lengths).
    bias : ndarray
        Operating-point current on the grid [A].
    sign : int
    metrics : ndarray of dict
        Discrete-loop metrics of each point's design.
    met : ndarray of bool
        Each point: every spec met.
    tables : ndarray of list
        Each point's spec table.
    smoothness_limit : float
        Largest acceptable neighbour-to-neighbour relative gain change.
    """

    loop: str
    structure: str
    variables: list
    axes: list
    gains: dict
    bias: np.ndarray
    sign: int
    metrics: np.ndarray
    met: np.ndarray
    tables: np.ndarray
    spec: LoopSpec
    smoothness_limit: float = 0.5
    lvdt: dict = field(default_factory=dict)
    limits: tuple = (0.0, 1.0)
    units: dict = field(default_factory=dict)

    def __post_init__(self):
        shape = tuple(len(a) for a in self.axes)
        for k, v in self.gains.items():
            if v.shape != shape:
                raise DesignError(f"schedule gain {k}: shape {v.shape}, grid {shape}")
        self._interp = {k: RegularGridInterpolator(self.axes, v, method="linear")
                        for k, v in {**self.gains, "bias": self.bias}.items()}

    # ------------------------------------------------------------ checks
    def smoothness(self) -> dict:
        """Gain name -> largest relative change between neighbours."""
        return {k: smoothness(v) for k, v in self.gains.items()}

    @property
    def smooth(self) -> bool:
        return all(v <= self.smoothness_limit for v in self.smoothness().values())

    @property
    def all_met(self) -> bool:
        return bool(np.all(self.met))

    def worst_point(self, metric: str = "phase_margin_deg", largest: bool = False):
        """Grid point (dict) and value of the worst ``metric`` (smallest by default)."""
        vals = np.vectorize(lambda m: float(m.get(metric, math.nan)))(self.metrics)
        idx = np.unravel_index(np.nanargmax(vals) if largest else np.nanargmin(vals),
                               vals.shape)
        point = {v: float(self.axes[i][idx[i]]) for i, v in enumerate(self.variables)}
        return point, float(vals[idx])

    # ------------------------------------------------------------ interpolation
    def _clamp(self, point) -> tuple[np.ndarray, bool, list]:
        if isinstance(point, Mapping):
            missing = [v for v in self.variables if v not in point]
            extra = [k for k in point if k not in self.variables]
            if missing or extra:
                raise DesignError(f"schedule point: expected {', '.join(self.variables)}; "
                                  f"missing {missing}, unknown {extra}")
            x = np.array([float(point[v]) for v in self.variables])
        else:
            x = np.asarray(point, dtype=float).ravel()
            if x.size != len(self.variables):
                raise DesignError(f"schedule point: {x.size} values for "
                                  f"{len(self.variables)} variables")
        lo = np.array([a[0] for a in self.axes])
        hi = np.array([a[-1] for a in self.axes])
        xc = np.clip(x, lo, hi)
        outside = [self.variables[i] for i in range(len(x)) if xc[i] != x[i]]
        return xc, bool(outside), outside

    def gains_at(self, point, warn: bool = True) -> dict:
        """Interpolated gains and bias at a point (mapping or sequence in
        ``variables`` order). Outside the grid: clamped to the edge,
        ``result["clamped"] = True`` and a :class:`ScheduleClampWarning`."""
        xc, clamped, outside = self._clamp(point)
        out = {k: float(f(xc)[0]) for k, f in self._interp.items()}
        out["clamped"] = clamped
        if clamped and warn:
            warnings.warn(f"schedule {self.loop}: {', '.join(outside)} outside the grid; "
                          f"gains clamped at the edge", ScheduleClampWarning, stacklevel=2)
        return out

    def controller_at(self, point, warn: bool = True):
        """A :class:`~design.controllers.Controller` with the interpolated gains."""
        g = self.gains_at(point, warn)
        return Controller(self.structure, {k: g[k] for k in STRUCTURES[self.structure]},
                          sign=self.sign, bias=g["bias"])

    # ------------------------------------------------------------ blocks
    def block(self, anti_windup: str = "back_calculation",
              tracking_time: float | None = None, name: str | None = None,
              include_filter: bool = True) -> ControllerBlock:
        """The scheduled nonlinear controller (CasADi graph; inputs: reference, LVDT
        signal, then the scheduling variables)."""
        syms = [ca.SX.sym(v) for v in self.variables]
        lo = [float(a[0]) for a in self.axes]
        hi = [float(a[-1]) for a in self.axes]
        clamped_syms = [ca.fmin(ca.fmax(s, lo[i]), hi[i]) for i, s in enumerate(syms)]
        outside = sum(ca.logic_or(s < lo[i], s > hi[i]) for i, s in enumerate(syms))
        grid = [list(map(float, a)) for a in self.axes]
        xq = ca.vertcat(*clamped_syms)

        def interp(label, values):
            f = ca.interpolant(f"{self.loop}_{label}", "linear", grid,
                               np.asarray(values, dtype=float).ravel(order="F").tolist())
            return f(xq)

        gains = {k: interp(k, v) for k, v in self.gains.items()}
        bias = interp("bias", self.bias)
        lv = self.lvdt
        return ControllerBlock(
            self.structure, gains, sign=self.sign, bias=float(np.mean(self.bias)),
            limits=self.limits, lvdt_gain=lv.get("gain", 1.0), lvdt_null=lv.get("null", 0.0),
            filter_cutoff=lv.get("filter_cutoff") if include_filter else None,
            anti_windup=anti_windup, tracking_time=tracking_time,
            scheduling=list(zip(self.variables, syms)), name=name or f"{self.loop}_ecu",
            reference_name=lv.get("reference", "position_reference"),
            measurement_name=lv.get("measurement", "lvdt_signal"),
            bias_expr=bias, clamped_expr=ca.if_else(outside > 0, 1.0, 0.0))

    def ecu_law(self, loop, anti_windup: str = "back_calculation",
                tracking_time: float | None = None):
        """The scheduled discrete ECU law on ``loop``'s ECU and sensor
        (:class:`design.ecu_law.ScheduledEcuLaw`: coefficient tables interpolated in the
        clamped scheduling inputs, flagged outside the grid)."""
        return ScheduledEcuLaw(self, loop, anti_windup=anti_windup,
                               tracking_time=tracking_time)

    def nlsys(self, **kw):
        """:meth:`block` as a ``control.NonlinearIOSystem`` (outputs: current,
        schedule_clamped)."""
        return self.block(**kw).nlsys()

    def connections(self, plant) -> dict:
        """How the block's scheduling inputs come from a plant, for
        :func:`design.blocks.closed_loop_ode`."""
        definition = loop_definition(self.loop)
        out = {}
        for v in self.variables:
            var = definition.variable(v) if v in definition.variable_names else None
            if v in plant.input_names:
                out[v] = ("input", v, 1.0)
            elif var is not None and var.signal in plant.output_names:
                out[v] = ("output", var.signal, 1.0 / var.scale(plant))
            elif v in plant.output_names:
                out[v] = ("output", v, 1.0)
            else:
                raise DesignError(f"scheduling variable {v!r}: not a signal of plant "
                                  f"{plant.name!r}")
        return out

    def to_dict(self) -> dict:
        shape = [len(a) for a in self.axes]
        points = []
        for idx in itertools.product(*[range(n) for n in shape]):
            m = self.metrics[idx]
            points.append({
                "point": {v: float(self.axes[i][idx[i]]) for i, v in enumerate(self.variables)},
                "gains": {k: float(g[idx]) for k, g in self.gains.items()},
                "bias_A": float(self.bias[idx]),
                "met": bool(self.met[idx]),
                "metrics": {k: m.get(k) for k in ("phase_margin_deg", "gain_margin_db",
                                                  "disk_margin", "bandwidth_hz",
                                                  "overshoot_pct", "settling_time_s",
                                                  "load_error", "steady_state_error")
                            if k in m},
                "missed": [r.name for r in self.tables[idx] if not r.met],
                "spec_table": [r.to_dict() for r in self.tables[idx]],
            })
        worst_pm = self.worst_point("phase_margin_deg")
        worst_bw = self.worst_point("bandwidth_hz")

        return clean({
            "artifact": "schedule", "format": ARTIFACT_FORMAT,
            "loop": self.loop, "structure": self.structure, "sign": self.sign,
            "lvdt": self.lvdt, "limits": list(self.limits),
            "variables": self.variables, "units": self.units,
            "axes": {v: list(map(float, a)) for v, a in zip(self.variables, self.axes)},
            "gains": {k: v.tolist() for k, v in self.gains.items()},
            "bias_A": self.bias.tolist(),
            "smoothness": self.smoothness(), "smoothness_limit": self.smoothness_limit,
            "smooth": self.smooth, "all_met": self.all_met,
            "worst_phase_margin": {"point": worst_pm[0], "phase_margin_deg": worst_pm[1]},
            "worst_bandwidth": {"point": worst_bw[0], "bandwidth_hz": worst_bw[1]},
            "spec": self.spec.to_dict(), "points": points,
            "interpolation": "scipy RegularGridInterpolator / casadi interpolant, linear; "
                             "clamped at the grid edges (flagged)",
        })


def schedule_from_models(loops: Mapping, grid: Mapping[str, Sequence[float]],
                         spec: LoopSpec, structure: str, name: str,
                         smoothness_limit: float = 0.5, maxiter: int = 300) -> GainSchedule:
    """A schedule from given loops: ``loops[(v1, v2, ...)]`` is the
    :class:`~design.loops.FeedbackLoop` at that grid point (a model set)."""
    variables = list(grid)
    axes = [np.asarray(sorted(float(v) for v in grid[k])) for k in variables]
    for v, a in zip(variables, axes):
        if a.size < 1 or np.any(np.diff(a) <= 0):
            raise DesignError(f"schedule grid {v}: needs increasing, distinct values")
    if structure not in STRUCTURES:
        raise DesignError(f"schedule structure {structure!r}; known: "
                          f"{', '.join(STRUCTURES)} (auto is not allowed: one structure "
                          f"for the whole grid)")
    shape = tuple(len(a) for a in axes)
    gains = {k: np.zeros(shape) for k in STRUCTURES[structure]}
    bias = np.zeros(shape)
    metrics = np.empty(shape, dtype=object)
    met = np.zeros(shape, dtype=bool)
    tables = np.empty(shape, dtype=object)
    sign = None
    first = None
    for idx in itertools.product(*[range(n) for n in shape]):
        key = tuple(float(axes[i][idx[i]]) for i in range(len(axes)))
        if key not in loops:
            raise DesignError(f"schedule: no model at {dict(zip(variables, key))}")
        loop = loops[key]
        d = tune(loop, spec, structure, maxiter=maxiter)
        if sign is None:
            sign, first = d.controller.sign, loop
        elif d.controller.sign != sign:
            raise DesignError(f"schedule {name}: the plant's sign changes across the grid "
                              f"at {dict(zip(variables, key))}")
        for k in gains:
            gains[k][idx] = d.controller.gains[k]
        bias[idx] = loop.bias
        metrics[idx] = d.metrics
        met[idx] = d.met
        tables[idx] = d.table
    unity = first.unity_sensor
    lvdt = {"gain": 1.0 if unity else first.sensor.gain,
            "null": 0.0 if unity else first.sensor.null_position,
            "filter_cutoff": None if unity or first.sensor.filter_order != 1
            else first.sensor.filter_cutoff,
            "reference": first.reference, "measurement": first.measurement}
    return GainSchedule(name, structure, variables, axes, gains, bias, sign, metrics, met,
                        tables, spec, smoothness_limit, lvdt,
                        (first.ecu.current_low, first.ecu.current_high))


def schedule(loop: str, grid: Mapping[str, Sequence[float]], spec: LoopSpec | None = None,
             structure: str | None = None, *,
             factory: Callable[[str, dict], object] | None = None,
             smoothness_limit: float = 0.5, maxiter: int = 300) -> GainSchedule:
    """Design ``loop`` at every point of ``grid`` and schedule the gains.

    Parameters
    ----------
    loop : str
        ``"igv"``, ``"pts"`` or ``"fcu"``.
    grid : mapping
        Scheduling variable -> values (SI; fractions for ``stroke_fraction`` and
        ``valve_fraction``), e.g. ``{"supply_pressure": [15e5, 26e5, 37e5],
        "stroke_fraction": [0.1, 0.5, 0.9]}``.
    spec : LoopSpec, optional
        Default: :func:`design.registry.default_spec`.
    structure : str, optional
        One structure for the whole grid; default: the one ``structure="auto"`` picks
        at the grid's middle point.
    factory : callable, optional
        ``factory(loop, point) -> FeedbackLoop``; default: one
        :func:`linearize.model_set` sweep over the grid
        (:func:`design.plant_loops.loops_from_model_set`).
    """
    spec = spec or default_spec(loop)
    variables = list(grid)
    if not variables:
        raise DesignError("schedule: the grid is empty")
    axes = [sorted(float(v) for v in grid[k]) for k in variables]
    if factory is None:
        found = loops_from_model_set(loop, dict(zip(variables, axes)))
        # the model set's keys are recomputed from the trimmed states: match to the grid
        loops = {}
        for key in itertools.product(*axes):
            near = min(found, key=lambda k: sum(abs(a - b) / max(abs(b), 1e-12)
                                                for a, b in zip(k, key)))
            loops[key] = found[near]
    else:
        loops = {key: factory(loop, dict(zip(variables, key)))
                 for key in itertools.product(*axes)}
    if structure is None:
        mid = tuple(a[len(a) // 2] for a in axes)
        structure = tune(loops[mid], spec, "auto", maxiter=maxiter).controller.structure
    return schedule_from_models(loops, dict(zip(variables, axes)), spec, structure, loop,
                                smoothness_limit, maxiter)




def _axis_display(loop: str, variable: str, missing: str) -> tuple[str, float]:
    if loop in loop_names():
        d = loop_definition(loop)
        if variable in d.variable_names:
            v = d.variable(variable)
            if v.display_unit:
                return v.display_unit, _display_factor(v.unit, v.display_unit)
            return missing, 1.0
    if variable in POINT_UNITS:  # not a scheduling variable (the governor's power)
        disp = display_unit(POINT_UNITS[variable])
        return disp, _display_factor(POINT_UNITS[variable], disp)
    return missing, 1.0


def _display_factor(unit: str, display: str) -> float:
    return float(from_si(1.0, unit, display))


def _gain_unit_names(loop: str) -> tuple[str, str]:
    """(output unit, error unit) of a loop's controller gains."""
    if loop not in loop_names():
        return "A", "V"
    d = loop_definition(loop)
    err = "V" if d.sensor.kind == "lvdt" and d.builder is None else d.output_unit
    return d.actuator_unit, f"({err})" if "/" in err else err


def gain_curves(gs: GainSchedule) -> dict:
    """Plot-ready gain curves: for each gain, one line over the first scheduling variable
    per value of the second (display units on the x axis)."""
    v0 = gs.variables[0]
    unit0, f0 = _axis_display(gs.loop, v0, "-")
    x = np.asarray(gs.axes[0]) * f0
    out = {}
    for k, g in gs.gains.items():
        lines = []
        if g.ndim == 1:
            lines.append((k, x, g))
        else:
            v1 = gs.variables[1]
            unit1, f1 = _axis_display(gs.loop, v1, "")
            flat = g.reshape(g.shape[0], -1)
            for j, val in enumerate(gs.axes[1]):
                # the label stays "name = value unit": the report's legend reads it
                lines.append((f"{v1} = {val * f1:.3g} {unit1}".strip(), x, flat[:, j]))
        unit = gain_unit(gs.structure, k, *_gain_unit_names(gs.loop))
        # words on the axis ("supply pressure [bar]"); a CSV column turns the spaces back
        out[k] = {"lines": lines, "xlabel": f"{v0.replace('_', ' ')} [{unit0}]", "unit": unit}
    return out


def schedule_named_loop(loop: str, grid: Mapping, spec=None, structure: str | None = None,
                        maxiter: int = 300) -> GainSchedule:
    """The CLI's entry point: ``spec`` a string over the defaults or a LoopSpec; the
    governor is scheduled over power from ``grid = {"fuel_fraction": [...]}``."""
    if not isinstance(spec, LoopSpec):
        spec = parse_spec(spec, default_spec(loop))

    definition = loop_definition(loop)
    if definition.scheduler is not None:
        definition.check_names(grid)
        for k, values in grid.items():
            for v in values:
                definition.variable(k).check(None, float(v), loop)
        return definition.scheduler(definition, grid, spec, structure)
    return schedule(loop, grid, spec, structure, maxiter=maxiter)
