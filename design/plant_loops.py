"""Loops built from the nonlinear plants by their definitions: trim, exact linearization.

Every loop of the registry (:mod:`design.registry`; shipped: ``fcu``, ``igv``, ``pts``,
``governor``) is built the same way from its :class:`~design.registry.LoopDefinition`:
the scheduling point fixes the plant signals the definition maps it to (a stroke fraction
fixes ``piston_position = stroke_fraction * stroke``; a fixed state frees the actuator,
the current that holds it), :func:`linearize.trim` finds the operating point,
:func:`linearize.linearize` the exact linear plant from the actuator (and the
disturbance) to the output, and a :class:`~design.loops.FeedbackLoop` wraps it with the
plant's own sensor parameters, the trimmed actuator value as bias and the actuator's
declared range as the ECU's limits. A definition with its own ``builder`` (the governor)
builds its loop itself.

- ``fcu``: FCU metering valve; ``current`` -> ``metering_valve_position``.
- ``igv``, ``pts``: EHSA; ``current`` and ``load_force`` -> ``piston_position``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

from linearize import linearize, model_set, trim
from plants.units import display_unit, from_si, parse_typed_value, parse_value_list

from .ecu import Ecu, Lvdt
from .errors import DesignError
from .loops import FeedbackLoop
from .registry import LoopDefinition, default_spec, loop_definition, loop_names
from .specs import LoopSpec, parse_frequency, parse_spec
from .tuning import tune

__all__ = ["ehsa_loop", "fcu_loop", "build_loop", "definition_loop", "design_named_loop",
           "parse_grid", "parse_point", "describe_point", "operating_point",
           "ecu_from_options", "loops_from_model_set", "LOOP_NAMES"]

#: the shipped loops (the registry may hold more: :func:`design.registry.loop_names`)
LOOP_NAMES = loop_names()


def _plant(definition: LoopDefinition, plant=None, params: Mapping | None = None):
    if plant is None:
        plant = definition.load_plant()
    if params:
        plant = plant.with_params(dict(params))
    return plant


def loop_ecu(definition: LoopDefinition, plant, ecu: Ecu | None = None) -> Ecu:
    """The ECU of a loop: the given one (default: the definition's rate and delay) with
    the definition's current limits, or else the declared range of the plant's
    actuator signal, as limits."""
    base = ecu or Ecu(sample_time=definition.ecu.sample_time,
                      delay_samples=definition.ecu.delay_samples)
    if definition.ecu.current_limits is not None:
        lo, hi = definition.ecu.current_limits
    else:
        sig = plant.signal(definition.actuator)
        lo = sig.low if sig.low is not None else 0.0
        hi = sig.high if sig.high is not None else 1.0
    return dataclasses.replace(base, current_low=lo, current_high=hi)


def loop_sensor(definition: LoopDefinition, plant, cutoff: float | None = None):
    """The loop's sensor from the plant's parameters (None: unity)."""
    s = definition.sensor
    if s.kind == "unity":
        return None
    prm = plant.params
    return Lvdt(gain=float(getattr(prm, s.gain_parameter)),
                null_position=float(getattr(prm, s.null_parameter)),
                filter_cutoff=s.filter_cutoff if cutoff is None else cutoff)


def _wrap(definition: LoopDefinition, plant, sys, op, ecu, cutoff) -> FeedbackLoop:
    d = definition
    return FeedbackLoop(d.name, sys, actuator=d.actuator, output=d.output,
                        disturbance=d.disturbance, sensor=loop_sensor(d, plant, cutoff),
                        ecu=loop_ecu(d, plant, ecu), bias=float(op.input(d.actuator)),
                        operating_point=d.point_values(plant, op), output_unit=d.output_unit,
                        actuator_unit=d.actuator_unit, disturbance_unit=d.disturbance_unit,
                        measurement=d.sensor.measurement)


def operating_point(definition: LoopDefinition | str, point: Mapping | None = None, *,
                    plant=None, params: Mapping | None = None,
                    fixed: Mapping | None = None):
    """Trim a loop's plant at a scheduling point: ``(plant, op)``.

    The point is checked first (unknown variable, value outside its interval or its
    signal's declared range: a DesignError naming it)."""
    d = loop_definition(definition)
    plant = _plant(d, plant, params)
    fix, free, _values = d.trim_request(plant, dict(point or {}))
    fix.update({k: float(v) for k, v in (fixed or {}).items()})
    if free:
        op = trim(plant, fix=fix, free=free)
    else:
        op = trim(plant, fix=fix) if fix else trim(plant)
    return plant, op


def definition_loop(definition: LoopDefinition | str, point: Mapping | None = None, *,
                    plant=None, params: Mapping | None = None, ecu: Ecu | None = None,
                    lvdt_cutoff: float | None = None,
                    fixed: Mapping | None = None) -> FeedbackLoop:
    """The loop of a definition at a scheduling point (see the module notes)."""
    d = loop_definition(definition)
    plant, op = operating_point(d, point, plant=plant, params=params, fixed=fixed)
    inputs = [d.actuator] + ([d.disturbance] if d.disturbance else [])
    sys = linearize(plant, op, inputs=inputs, outputs=[d.output])
    return _wrap(d, plant, sys, op, ecu, lvdt_cutoff)


def ehsa_loop(name: str = "igv", supply_pressure: float | None = None,
              stroke_fraction: float = 0.5, *, plant=None, params: Mapping | None = None,
              ecu: Ecu | None = None, load_force: float = 0.0,
              lvdt_cutoff: float = 2 * math.pi * 250.0) -> FeedbackLoop:
    """EHSA position loop (IGV or PTS) at a supply pressure [Pa] and a stroke fraction.

    The operating point holds the piston still at ``stroke_fraction * stroke`` (the
    null current, about 0.3 A); the linear plant has inputs ``current`` and
    ``load_force`` and output ``piston_position``. Its sign is negative (more current
    retracts the piston), handled by the loop.
    """
    point = {"stroke_fraction": stroke_fraction}
    if supply_pressure is not None:
        point["supply_pressure"] = supply_pressure
    return definition_loop(name, point, plant=plant, params=params, ecu=ecu,
                           lvdt_cutoff=lvdt_cutoff, fixed={"load_force": load_force})


def fcu_loop(pump_speed: float | None = None, valve_fraction: float | None = None, *,
             plant=None, params: Mapping | None = None, ecu: Ecu | None = None,
             lvdt_cutoff: float = 2 * math.pi * 250.0) -> FeedbackLoop:
    """FCU metering-valve loop at a pump speed [rad/s] and a valve opening (fraction of
    the contour end); defaults: the plant's nominal operating point (nominal current).

    The linear plant is ``current`` -> ``metering_valve_position`` (more current opens
    the valve: positive sign).
    """
    point = {k: v for k, v in (("pump_speed", pump_speed),
                               ("valve_fraction", valve_fraction)) if v is not None}
    return definition_loop("fcu", point, plant=plant, params=params, ecu=ecu,
                           lvdt_cutoff=lvdt_cutoff)


def build_loop(name: str, point: Mapping | None = None, **kw) -> FeedbackLoop:
    """A registered loop by name at a scheduling point (``{"supply_pressure": 15e5,
    "stroke_fraction": 0.2}`` for the EHSAs, ``{"pump_speed": ..., "valve_fraction":
    ...}`` for the FCU, ``{"fuel_fraction": 0.8}`` for the governor)."""
    d = loop_definition(name)
    point = dict(point or {})
    if d.builder is not None:
        d.check_point(point)
        return d.builder(d, point, **kw)
    return definition_loop(d, point, **kw)


#: SI units of operating-point values that are neither a loop's scheduling variables nor
#: signals of its plant (the governor's points and schedules over power); they are shown
#: in the display-unit policy's unit (plants.units.DISPLAY_UNITS)
POINT_UNITS = {"power": "W"}


def describe_point(loop: FeedbackLoop) -> str:
    """A loop's operating point in display units (``supply_pressure 37 bar, ...``): each
    value in its scheduling variable's or plant signal's display unit."""
    d = loop_definition(loop.name) if loop.name in loop_names() else None
    plant = None
    if d is not None:
        try:
            plant = d.load_plant()
        except Exception:  # the description must not fail on a custom plant
            plant = None
    parts = []
    for k, v in loop.operating_point.items():
        if not isinstance(v, (int, float)):
            continue
        si = disp = None
        if d is not None and k in d.variable_names:
            var = d.variable(k)
            si, disp = var.unit, var.display_unit
        elif plant is not None and k in (plant.state_names + plant.input_names
                                         + plant.output_names):
            sig = plant.signal(k)
            si, disp = sig.unit, sig.display_unit
        elif k in POINT_UNITS:
            si = POINT_UNITS[k]
            disp = display_unit(si)
        if si and disp:
            parts.append(f"{k} {from_si(float(v), si, disp):.6g} {disp}")
        else:
            parts.append(f"{k} {float(v):.6g}")
    return ", ".join(parts)


# ------------------------------------------------------------------ edge parsing
def _variable_value(loop: str, name: str, text: str) -> float:
    var = loop_definition(loop).variable(name)
    si = var.unit or "dimensionless"
    try:
        return parse_typed_value(text, si, var.display_unit or si)
    except ValueError as exc:
        raise DesignError(f"{name}={text.strip()}: {exc}") from None


def parse_point(loop: str, assignments: Mapping[str, str]) -> dict:
    """``{"supply_pressure": "15 bar"}`` -> ``{"supply_pressure": 1.5e6}`` (SI), with
    the loop's variables checked and units required where they are not SI-bare."""
    return {k: _variable_value(loop, k, v) for k, v in assignments.items()}


def parse_grid(loop: str, items: list[str] | None) -> dict:
    """``["supply_pressure=15bar:37bar:3", "stroke_fraction=0.1;0.5;0.9"]`` -> grid.

    Each item is ``name=start:stop:count`` (linearly spaced) or ``name=v1;v2;...``.
    Default: the loop's default grid (EHSA: 15/26/37 bar x 0.1/0.5/0.9 stroke).
    """
    d = loop_definition(loop)
    grid = {}
    for item in items or []:
        if "=" not in item:
            raise DesignError(f"--grid {item!r}: expected name=start:stop:count or "
                              f"name=v1;v2;...")
        name, spec = (s.strip() for s in item.split("=", 1))
        try:
            values = parse_value_list(spec, lambda text, n=name: _variable_value(loop, n, text))
        except ValueError as exc:
            raise DesignError(f"--grid {item!r}: {exc}") from None
        grid[name] = values
    if not grid:
        grid = d.default_grid()
        if grid is None:
            raise DesignError(f"loop {loop}: give the grid, e.g. --grid "
                              f"{d.variable_names[0]}=...")
    return grid


def design_named_loop(loop: str, spec=None, structure: str = "auto",
                      point: Mapping | None = None, ecu: Ecu | None = None,
                      initial=None):
    """Build the shipped loop ``loop`` at ``point`` and tune it (the CLI's entry point).

    ``spec``: a :class:`~design.specs.LoopSpec`, a ``"pm=60,bw=20Hz"`` string applied
    over the loop's defaults, or None (defaults). ``initial``: an operating point of the
    engine where the trim starts, for the loop that trims the engine (the governor at a
    ``fuel_fraction``); any other loop refuses it.
    """
    loop_definition(loop)
    if not isinstance(spec, LoopSpec):
        spec = parse_spec(spec, default_spec(loop))
    # refused before the trim: a spec the sampled loop cannot have
    spec.check_sampling(ecu.sample_time if ecu is not None
                        else loop_definition(loop).ecu.sample_time)
    kw = {"ecu": ecu} if ecu is not None else {}
    if initial is not None:
        if loop != "governor" or "fuel_fraction" not in (point or {}):
            raise DesignError(f"loop {loop}: an initial operating point applies only where "
                              f"the loop trims the engine (the governor at "
                              f"fuel_fraction=...); this one trims from its own "
                              f"scheduling point")
        kw["initial"] = initial
    return tune(build_loop(loop, point, **kw), spec, structure)


def ecu_from_options(sample_rate: str | None = None, discretization: str | None = None,
                     delay_samples: int | None = None, loop=None) -> Ecu | None:
    """An :class:`~design.ecu.Ecu` from command-line strings (``"1kHz"``); None when
    nothing is given (the loop's default)."""
    if sample_rate is None and discretization is None and delay_samples is None:
        return None

    if loop is not None:
        e = loop_definition(loop).ecu
        base = Ecu(sample_time=e.sample_time, delay_samples=e.delay_samples)
    else:
        base = Ecu()
    changes = {}
    if sample_rate is not None:
        rate = parse_frequency(sample_rate) / (2 * math.pi)
        if not rate > 0:
            raise DesignError(f"--sample-rate {sample_rate}: must be > 0")
        changes["sample_time"] = 1.0 / rate
    if discretization is not None:
        changes["discretization"] = discretization
    if delay_samples is not None:
        changes["delay_samples"] = delay_samples
    return dataclasses.replace(base, **changes)


def _model_set_grid(d: LoopDefinition, plant, grid: Mapping) -> tuple[dict, dict]:
    """Scheduling grid -> model-set grid over plant signals, and the trim options: each
    axis maps to its signal; a variable off the grid with a default is a one-value axis."""
    d.check_names(grid)
    ms_grid = {}
    for v in d.scheduling:
        if v.name in grid:
            for x in grid[v.name]:
                v.check(plant, float(x), d.name)
            ms_grid[v.signal] = [v.to_signal(plant, x) for x in grid[v.name]]
        elif v.default_value(plant) is not None:
            ms_grid[v.signal] = [v.to_signal(plant, v.default_value(plant))]
    opts = {"inputs": [d.actuator] + ([d.disturbance] if d.disturbance else []),
            "outputs": [d.output]}
    if d.fixed:
        opts["fix"] = {k: float(x) for k, x in d.fixed.items()}
    if any(v.kind == "state" and v.signal in ms_grid for v in d.scheduling):
        opts["free"] = [d.actuator]
    return ms_grid, opts


def loops_from_model_set(loop: str, grid: Mapping, *, plant=None, ecu: Ecu | None = None,
                         lvdt_cutoff: float | None = None) -> dict:
    """Feedback loops at every point of ``grid`` (scheduling variables), from one
    :func:`linearize.model_set` sweep (trim by continuation + exact linearization).

    Returns ``{(v1, v2, ...): FeedbackLoop}`` keyed by the scheduling values in the order
    of ``grid``.
    """
    d = loop_definition(loop)
    if d.builder is not None:
        raise DesignError(f"loop {loop}: no model-set schedule (it builds its own loops)")
    plant = _plant(d, plant, None)
    ms_grid, opts = _model_set_grid(d, plant, grid)
    ms = model_set(plant, ms_grid, **opts)
    loops = {}
    for _point, sys, op in ms:
        fl = _wrap(d, plant, sys, op, ecu, lvdt_cutoff)
        key = tuple(float(fl.operating_point[v]) for v in grid)
        loops[key] = fl
    return loops
