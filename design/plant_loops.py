"""The shipped loops built from the nonlinear plants: trim, exact linearization, loop.

- ``fcu``: FCU metering valve; ``current`` -> ``metering_valve_position`` (LVDT eq 70 on
  the valve); operating point by the metering-valve position and the pump speed.
- ``igv``, ``pts``: EHSA; ``current`` and ``load_force`` -> ``piston_position``; the
  current that holds the piston at a stroke fraction, at a supply pressure.

Each builder trims the plant with :func:`linearize.trim`, linearizes it exactly with
:func:`linearize.linearize` and wraps it in a :class:`~design.loops.FeedbackLoop` with the
plant's own LVDT parameters, the trimmed current as bias and the plant's current range
as the ECU's limits.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import plants
from plants.errors import DesignError
from plants.units import parse_value_list

from .ecu import Ecu, Lvdt
from .loops import FeedbackLoop

__all__ = ["ehsa_loop", "fcu_loop", "build_loop", "design_named_loop", "parse_grid", "parse_point",
           "ecu_from_options", "loops_from_model_set", "LOOP_NAMES", "SCHEDULING_VARIABLES"]

LOOP_NAMES = ("fcu", "igv", "pts", "governor")

#: scheduling variables of each loop: name -> (unit, description, default grid)
SCHEDULING_VARIABLES = {
    "igv": {"supply_pressure": ("Pa", "EHSA supply pressure", (15e5, 26e5, 37e5)),
            "stroke_fraction": ("", "piston position / stroke", (0.1, 0.5, 0.9))},
    "pts": {"supply_pressure": ("Pa", "EHSA supply pressure", (15e5, 26e5, 37e5)),
            "stroke_fraction": ("", "piston position / stroke", (0.1, 0.5, 0.9))},
    "fcu": {"pump_speed": ("rad/s", "pump speed (HP spool through the AGB)", None),
            "valve_fraction": ("", "metering valve position / contour end", None)},
    "governor": {"fuel_fraction": ("", "fuel flow / nominal (rated power)",
                                   (0.5, 0.75, 1.0))},
}


def _lin():
    try:
        from linearize import linearize, trim
    except ImportError as exc:  # pragma: no cover - the linearize stage is a dependency
        raise DesignError(f"the linearize stage is not available: {exc}") from None
    return trim, linearize


def _plant(name: str, plant=None, params: Mapping | None = None):
    if plant is None:
        plant = plants.load(name)
    if params:
        plant = plant.with_params(dict(params))
    return plant


def _current_limits(plant, ecu: Ecu | None) -> Ecu:
    """The ECU's timing (default 1 kHz, one-sample delay) with the plant's current range
    as limits."""
    import dataclasses

    sig = plant.signal("current")
    return dataclasses.replace(ecu or Ecu(),
                               current_low=sig.low if sig.low is not None else 0.0,
                               current_high=sig.high if sig.high is not None else 1.0)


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
    trim, linearize = _lin()
    plant = _plant(name, plant, params)
    prm = plant.params
    if not 0.0 < stroke_fraction < 1.0:
        raise DesignError(f"stroke_fraction={stroke_fraction}: must lie in (0, 1)")
    ps = prm.supply_pressure if supply_pressure is None else float(supply_pressure)
    if not ps > 0:
        raise DesignError(f"supply_pressure={ps}: must be > 0 Pa")
    fix = {"piston_position": stroke_fraction * prm.stroke, "supply_pressure": ps,
           "load_force": load_force}
    op = trim(plant, fix=fix, free=["current"])
    sys = linearize(plant, op, inputs=["current", "load_force"],
                    outputs=["piston_position"])
    sensor = Lvdt(gain=prm.lvdt_gain, null_position=prm.lvdt_null_position,
                  filter_cutoff=lvdt_cutoff)
    point = {"supply_pressure": ps, "stroke_fraction": stroke_fraction,
             "piston_position": fix["piston_position"], "load_force": load_force,
             "current": float(op.input("current"))}
    return FeedbackLoop(name, sys, actuator="current", output="piston_position",
                        disturbance="load_force", sensor=sensor,
                        ecu=_current_limits(plant, ecu), bias=float(op.input("current")),
                        operating_point=point)


def fcu_loop(pump_speed: float | None = None, valve_fraction: float | None = None, *,
             plant=None, params: Mapping | None = None, ecu: Ecu | None = None,
             lvdt_cutoff: float = 2 * math.pi * 250.0) -> FeedbackLoop:
    """FCU metering-valve loop at a pump speed [rad/s] and a valve opening (fraction of
    the contour end); defaults: the plant's nominal operating point (nominal current).

    The linear plant is ``current`` -> ``metering_valve_position`` (more current opens
    the valve: positive sign).
    """
    trim, linearize = _lin()
    plant = _plant("fcu", plant, params)
    prm = plant.params
    fix = {}
    if pump_speed is not None:
        if not pump_speed > 0:
            raise DesignError(f"pump_speed={pump_speed}: must be > 0 rad/s")
        fix["pump_speed"] = float(pump_speed)
    if valve_fraction is None:
        op = trim(plant, fix=fix) if fix else trim(plant)
    else:
        if not 0.0 < valve_fraction < 1.0:
            raise DesignError(f"valve_fraction={valve_fraction}: must lie in (0, 1)")
        fix["metering_valve_position"] = valve_fraction * prm.metering_contour_end
        op = trim(plant, fix=fix, free=["current"])
    sys = linearize(plant, op, inputs=["current"], outputs=["metering_valve_position"])
    sensor = Lvdt(gain=prm.lvdt_gain, null_position=prm.lvdt_null_position,
                  filter_cutoff=lvdt_cutoff)
    x = float(op.state("metering_valve_position"))
    point = {"pump_speed": float(op.input("pump_speed")),
             "valve_fraction": x / prm.metering_contour_end,
             "metering_valve_position": x, "current": float(op.input("current"))}
    return FeedbackLoop("fcu", sys, actuator="current", output="metering_valve_position",
                        sensor=sensor, ecu=_current_limits(plant, ecu),
                        bias=float(op.input("current")), operating_point=point)


def build_loop(name: str, point: Mapping | None = None, **kw) -> FeedbackLoop:
    """A shipped loop by name at a scheduling point (``{"supply_pressure": 15e5,
    "stroke_fraction": 0.2}`` for the EHSAs, ``{"pump_speed": ..., "valve_fraction":
    ...}`` for the FCU). The governor needs an engine model: see
    :mod:`design.governor`."""
    point = dict(point or {})
    if name in ("igv", "pts"):
        unknown = set(point) - {"supply_pressure", "stroke_fraction"}
        if unknown:
            raise DesignError(f"loop {name}: unknown scheduling variable(s) "
                              f"{', '.join(sorted(unknown))}; use supply_pressure, "
                              f"stroke_fraction")
        return ehsa_loop(name, point.get("supply_pressure"),
                         point.get("stroke_fraction", 0.5), **kw)
    if name == "fcu":
        unknown = set(point) - {"pump_speed", "valve_fraction"}
        if unknown:
            raise DesignError(f"loop fcu: unknown scheduling variable(s) "
                              f"{', '.join(sorted(unknown))}; use pump_speed, "
                              f"valve_fraction")
        return fcu_loop(point.get("pump_speed"), point.get("valve_fraction"), **kw)
    if name == "governor":
        from .governor import governor_loop_default

        if kw:
            from .governor import governor_loop_from_plant

            return governor_loop_from_plant(point, **kw)
        return governor_loop_default(point)
    raise DesignError(f"unknown loop {name!r}; known: {', '.join(LOOP_NAMES)}")


# ------------------------------------------------------------------ edge parsing
_VARIABLE_UNITS = {"supply_pressure": ("Pa", "bar"), "pump_speed": ("rad/s", "rpm"),
                   "stroke_fraction": ("", ""), "valve_fraction": ("", ""),
                   "fuel_fraction": ("", ""), "fuel_current": ("A", "")}

_LOOP_VARIABLES = {"igv": ("supply_pressure", "stroke_fraction"),
                   "pts": ("supply_pressure", "stroke_fraction"),
                   "fcu": ("pump_speed", "valve_fraction"),
                   "governor": ("fuel_fraction", "fuel_current")}


def _variable_value(loop: str, name: str, text: str) -> float:
    from plants.units import parse_typed_value

    if loop not in _LOOP_VARIABLES:
        raise DesignError(f"unknown loop {loop!r}; known: {', '.join(LOOP_NAMES)}")
    if name not in _LOOP_VARIABLES[loop]:
        raise DesignError(f"loop {loop}: unknown scheduling variable {name!r}; use "
                          f"{', '.join(_LOOP_VARIABLES[loop])}")
    si, display = _VARIABLE_UNITS[name]
    try:
        si = si or "dimensionless"
        return parse_typed_value(text, si, display or si)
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
        if loop not in SCHEDULING_VARIABLES or any(
                v[2] is None for v in SCHEDULING_VARIABLES[loop].values()):
            raise DesignError(f"loop {loop}: give the grid, e.g. --grid "
                              f"{_LOOP_VARIABLES.get(loop, ('x',))[0]}=...")
        grid = {k: list(v[2]) for k, v in SCHEDULING_VARIABLES[loop].items()}
    return grid


def design_named_loop(loop: str, spec=None, structure: str = "auto",
                      point: Mapping | None = None, ecu: Ecu | None = None):
    """Build the shipped loop ``loop`` at ``point`` and tune it (the CLI's entry point).

    ``spec``: a :class:`~design.specs.LoopSpec`, a ``"pm=60,bw=20Hz"`` string applied
    over the loop's defaults, or None (defaults).
    """
    from .specs import LoopSpec, default_spec, parse_spec
    from .tuning import tune

    if loop not in LOOP_NAMES:
        raise DesignError(f"unknown loop {loop!r}; known: {', '.join(LOOP_NAMES)}")
    if not isinstance(spec, LoopSpec):
        spec = parse_spec(spec, default_spec(loop))
    kw = {"ecu": ecu} if ecu is not None else {}
    return tune(build_loop(loop, point, **kw), spec, structure)


def ecu_from_options(sample_rate: str | None = None, discretization: str | None = None,
                     delay_samples: int | None = None, loop=None) -> Ecu | None:
    """An :class:`~design.ecu.Ecu` from command-line strings (``"1kHz"``); None when
    nothing is given (the loop's default)."""
    import dataclasses

    if sample_rate is None and discretization is None and delay_samples is None:
        return None
    from .specs import _frequency

    base = Ecu()
    changes = {}
    if sample_rate is not None:
        rate = _frequency(sample_rate) / (2 * math.pi)
        if not rate > 0:
            raise DesignError(f"--sample-rate {sample_rate}: must be > 0")
        changes["sample_time"] = 1.0 / rate
    if discretization is not None:
        changes["discretization"] = discretization
    if delay_samples is not None:
        changes["delay_samples"] = delay_samples
    return dataclasses.replace(base, **changes)


def _model_set_grid(loop: str, plant, grid: Mapping) -> tuple[dict, dict]:
    """Scheduling grid -> model-set grid over plant signals, and the trim options."""
    prm = plant.params
    if loop in ("igv", "pts"):
        unknown = set(grid) - {"supply_pressure", "stroke_fraction"}
        if unknown:
            raise DesignError(f"loop {loop}: unknown scheduling variable(s) "
                              f"{', '.join(sorted(unknown))}")
        ms_grid = {"supply_pressure": list(grid.get("supply_pressure",
                                                    [prm.supply_pressure])),
                   "piston_position": [f * prm.stroke for f in
                                       grid.get("stroke_fraction", [0.5])]}
        return ms_grid, {"fix": {"load_force": 0.0}, "free": ["current"],
                         "inputs": ["current", "load_force"], "outputs": ["piston_position"]}
    if loop == "fcu":
        unknown = set(grid) - {"pump_speed", "valve_fraction"}
        if unknown:
            raise DesignError(f"loop fcu: unknown scheduling variable(s) "
                              f"{', '.join(sorted(unknown))}")
        ms_grid = {}
        if "pump_speed" in grid:
            ms_grid["pump_speed"] = list(grid["pump_speed"])
        if "valve_fraction" in grid:
            ms_grid["metering_valve_position"] = [f * prm.metering_contour_end
                                                  for f in grid["valve_fraction"]]
        opts = {"inputs": ["current"], "outputs": ["metering_valve_position"]}
        if "metering_valve_position" in ms_grid:
            opts["free"] = ["current"]
        return ms_grid, opts
    raise DesignError(f"loop {loop}: no model-set schedule (use fcu, igv, pts)")


def loops_from_model_set(loop: str, grid: Mapping, *, plant=None, ecu: Ecu | None = None,
                         lvdt_cutoff: float = 2 * math.pi * 250.0) -> dict:
    """Feedback loops at every point of ``grid`` (scheduling variables), from one
    :func:`linearize.model_set` sweep (trim by continuation + exact linearization).

    Returns ``{(v1, v2, ...): FeedbackLoop}`` keyed by the scheduling values in the order
    of ``grid``.
    """
    from linearize import model_set

    plant = _plant("fcu" if loop == "fcu" else loop, plant, None)
    prm = plant.params
    ms_grid, opts = _model_set_grid(loop, plant, grid)
    ms = model_set(plant, ms_grid, **opts)
    sensor = Lvdt(gain=prm.lvdt_gain, null_position=prm.lvdt_null_position,
                  filter_cutoff=lvdt_cutoff)
    ecu = _current_limits(plant, ecu)
    loops = {}
    for point, sys, op in ms:
        current = float(op.input("current"))
        if loop in ("igv", "pts"):
            sched = {"supply_pressure": point["supply_pressure"],
                     "stroke_fraction": point["piston_position"] / prm.stroke}
            info = {**sched, "piston_position": point["piston_position"], "current": current}
            fl = FeedbackLoop(loop, sys, actuator="current", output="piston_position",
                              disturbance="load_force", sensor=sensor, ecu=ecu, bias=current,
                              operating_point=info)
        else:
            x = float(op.state("metering_valve_position"))
            sched = {}
            if "pump_speed" in grid:
                sched["pump_speed"] = point["pump_speed"]
            if "valve_fraction" in grid:
                sched["valve_fraction"] = point["metering_valve_position"] / \
                    prm.metering_contour_end
            info = {**sched, "metering_valve_position": x, "current": current}
            fl = FeedbackLoop("fcu", sys, actuator="current",
                              output="metering_valve_position", sensor=sensor, ecu=ecu,
                              bias=current, operating_point=info)
        key = tuple(float(sched[v]) for v in grid)
        loops[key] = fl
    return loops
