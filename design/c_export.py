"""The ECU laws as portable C99: one ``.c`` and one ``.h`` a loop, generated from the
single-source discrete laws of :mod:`design.ecu_law`.

What is generated (``export_loop``, ``turboctl export --loop``):

- ``turboctl_<loop>.h`` / ``turboctl_<loop>.c``: the law of one sample at the ECU rate,
  ``<loop>_init(state*)`` and ``<loop>_step(state*, const measurements*, setpoint)``.
  No dynamic memory, no globals but ``static const`` tables, no state outside the
  struct the caller owns; ``double`` by default, ``float`` with ``-DTURBOCTL_FLOAT``
  (the typedef ``turboctl_real``); only ``<math.h>``'s ``sqrt`` (the governor's
  corrected speed).
- ``README.md``: signals, units, sample time, how to call it; ``vectors.csv``: a
  recorded input sequence and the Python law's outputs (back-to-back test vectors);
  ``export.json``: what was exported, the files (the folder's marker), the design.

The position loops (``igv``, ``pts``, ``fcu``) are :class:`~design.ecu_law.ScheduledEcuLaw`
of the shipped schedule artifact with the nominal design artifact's bias held (the
incremental form the coupled ECU runs, ``validation.engine_transients``), or
:class:`~design.ecu_law.EcuLaw` of a design artifact: every coefficient of the discrete
law (remainder ``A, B, C, D``, integral step ``r0 T``, Tustin term ``c_q``, bias,
tracking ``T/T_t``) tabulated at the grid points and interpolated multilinearly in the
clamped scheduling inputs, as the CasADi ``linear`` interpolant does. The governor is
:class:`~design.ecu_law.LimiterSelectionLaw` (:func:`design.selection.selection_graph`):
sensors, compensator, acceleration/deceleration ``Wf/P3`` tables, the governor's gain
table on corrected HP speed (:class:`~design.selection.GovernorGainSchedule`, the shipped
``design/data/governor-full.schedule.json`` by default), min/max selection and tracking,
written out statement by statement in the same order.
"""

from __future__ import annotations

import csv
import functools
import io
import json
import math
from dataclasses import dataclass, field

import numpy as np

from .ecu_law import EcuLaw, LimiterSelectionLaw, ScheduledEcuLaw
from .errors import DesignError
from .selection import SELECTED_LABELS, STANDARD_TEMPERATURE

__all__ = ["EXPORT_FORMAT", "LOOPS", "CFLAGS", "position_law", "governor_law",
           "selection_to_dict", "selection_from_dict", "generate", "test_vectors",
           "law_outputs", "export_files", "c_identifier"]

#: the format tag of ``export.json`` (the marker of a folder turboctl exported into)
EXPORT_FORMAT = "turboctl-export/1"
#: the loops that export as C
LOOPS = ("igv", "pts", "fcu", "governor")
#: the flags the generated code is verified with (tests, bench)
CFLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2")


def c_identifier(name: str) -> str:
    """A signal name as a C identifier (``T1`` stays, ``a-b`` -> ``a_b``)."""
    out = "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in name)
    return out if out and not out[0].isdigit() else f"_{out}"


def _lit(value: float) -> str:
    """A double as a C literal that reads back to the same bits (``repr`` is the shortest
    round-tripping decimal; C compilers round decimal literals correctly)."""
    v = float(value)
    if not math.isfinite(v):
        raise DesignError(f"C export: a non-finite coefficient {v!r}")
    text = repr(v)
    if "e" not in text and "." not in text:
        text += ".0"
    return text


def _r(value: float) -> str:
    """A constant in an expression, in the build's precision."""
    return f"TC_R({_lit(value)})"


# ---------------------------------------------------------------- the laws to export
@dataclass
class PositionLaw:
    """What the C of a position loop is generated from (see :func:`position_law`)."""

    loop: str
    law: object                     # EcuLaw or ScheduledEcuLaw
    source: str
    variables: list = field(default_factory=list)   # (name, unit, description)
    measurement: str = "lvdt_signal"
    reference: str = "position_reference"
    reference_unit: str = "m"
    #: the setpoint's declared range [reference unit] (None: the loop's, see
    #: :func:`setpoint_range`)
    setpoint_range: tuple | None = None


def position_law(loop: str, design_file=None) -> PositionLaw:
    """The discrete law of a position loop to export.

    Default: the shipped schedule artifact (``design/data/<loop>-full.schedule.json``)
    with the bias of the shipped design artifact held (:class:`ScheduledEcuLaw`
    ``fixed_bias``, as the coupled ECU runs it). ``design_file``: a design artifact
    (``turboctl design --json``: the unscheduled :class:`EcuLaw`) or a schedule artifact
    (``turboctl schedule --json``: its ECU and sensor must be the shipped design's).
    """
    from .artifacts import default_artifact, load_artifact
    from .registry import loop_definition
    from .tuning import Design

    if loop not in LOOPS or loop == "governor":
        raise DesignError(f"C export: unknown position loop {loop!r}; known: igv, pts, fcu")
    nominal = default_artifact(loop, "design", "full")
    if design_file is None:
        gs = default_artifact(loop, "schedule", "full")
        source = f"design/data/{loop}-full.schedule.json (bias: {loop}-full.design.json)"
    else:
        art = load_artifact(design_file, loop=loop)
        source = str(design_file)
        if isinstance(art, Design):
            law = EcuLaw.for_loop(art.loop, art.controller)
            return _position(loop, law, source, art.loop, [])
        gs = art
    if gs is None or nominal is None:
        raise DesignError(f"C export: no shipped design/schedule artifact for loop {loop!r}")
    base = nominal.loop
    lv = gs.lvdt or {}
    if lv and not (math.isclose(float(lv.get("gain", base.sensor.gain)), base.sensor.gain)
                   and math.isclose(float(lv.get("null", base.sensor.null_position)),
                                    base.sensor.null_position)):
        raise DesignError(f"C export: the schedule's LVDT (gain {lv.get('gain')}, null "
                          f"{lv.get('null')}) is not the design's ({base.sensor.gain}, "
                          f"{base.sensor.null_position})")
    law = ScheduledEcuLaw(gs, base, fixed_bias=base.bias)
    definition = loop_definition(loop)
    variables = []
    for name in law.variables:
        var = definition.variable(name)
        variables.append((name, var.unit, var.description))
    return _position(loop, law, source, base, variables)


def _position(loop, law, source, base, variables) -> PositionLaw:
    return PositionLaw(loop, law, source, variables, measurement=base.measurement,
                       reference=base.reference, reference_unit=base.output_unit)


@dataclass
class GovernorLaw:
    """What the C of the governor is generated from (see :func:`governor_law`)."""

    law: LimiterSelectionLaw
    source: str
    limits: dict                    # limiter name -> default limit (its unit)
    #: the setpoint's declared range [rad/s] (None: see :func:`setpoint_range`)
    setpoint_range: tuple | None = None


def governor_law(selection, limits: dict, sample_time: float, method: str = "tustin",
                 source: str = "design.engine_outer_loop", *,
                 governor_schedule="shipped") -> GovernorLaw:
    """The governor/limiter selection law to export: ``selection`` a
    :class:`design.governor.LimiterSelection`, ``limits`` its limiters' default limits
    (the ``limits`` of :func:`design.engine_outer_loop`).

    ``governor_schedule``: ``"shipped"`` (default) the selection's own gain table, else
    the shipped one (:func:`design.governor.shipped_governor_schedule`: the shipped
    governor is scheduled on corrected HP speed); None the fixed gains of
    ``selection.loops["governor"]``; or a :class:`~design.selection.GovernorGainSchedule`.
    """
    missing = [n for n in selection.names[1:] if n not in limits]
    if missing:
        raise DesignError(f"C export: no default limit for {', '.join(missing)}")
    if isinstance(governor_schedule, str):
        if governor_schedule != "shipped":
            raise DesignError(f"C export: governor schedule {governor_schedule!r}: "
                              f"'shipped', None or a GovernorGainSchedule")
        if getattr(selection, "governor_schedule", None) is None:
            from .governor import shipped_governor_schedule

            table = shipped_governor_schedule()
            if table is not None:
                selection = selection.replaced(governor_schedule=table)
    elif governor_schedule is not getattr(selection, "governor_schedule", None):
        selection = selection.replaced(governor_schedule=governor_schedule)
    law = LimiterSelectionLaw(selection, sample_time, method=method)
    return GovernorLaw(law, source, {n: float(limits[n]) for n in selection.names[1:]})


def selection_to_dict(g: GovernorLaw) -> dict:
    """The governor law as JSON data (``governor.selection.json`` of an export; read back
    by :func:`selection_from_dict`, ``--design FILE``): exact numbers."""
    sel = g.law.selection
    s = sel.schedules
    return {"artifact": "governor-selection", "format": EXPORT_FORMAT,
            "sample_time_s": g.law.sample_time, "discretization": g.law.method,
            "loops": {n: list(sel.loops[n]) for n in sel.names},
            "signals": dict(sel.loop_signals), "fuel_limits_kg_s": list(sel.fuel_limits),
            "bias_kg_s": sel.bias, "tracking_time_s": sel.tracking_time,
            "sensors_s": dict(sel.sensors), "compensation_s": dict(sel.compensation),
            "limits": dict(g.limits),
            "governor_schedule": None if sel.governor_schedule is None
            else sel.governor_schedule.to_dict(),
            "schedules": None if s is None else {
                "accel_speed": [float(v) for v in s.accel_speed],
                "accel_ratio": [float(v) for v in s.accel_ratio],
                "decel_speed": [float(v) for v in s.decel_speed],
                "decel_ratio": [float(v) for v in s.decel_ratio]},
            "source": g.source}


def selection_from_dict(d: dict, source: str = "governor selection") -> GovernorLaw:
    """The inverse of :func:`selection_to_dict`."""
    from .engine_schedules import EngineSchedules
    from .governor import LimiterSelection
    from .selection import GovernorGainSchedule

    if not isinstance(d, dict) or d.get("artifact") != "governor-selection":
        raise DesignError(f"{source}: not a governor selection (written by 'turboctl "
                          f"export --loop governor' as governor.selection.json)")
    try:
        s = d["schedules"]
        schedules = None if s is None else EngineSchedules(
            tuple(s["accel_speed"]), tuple(s["accel_ratio"]), tuple(s["decel_speed"]),
            tuple(s["decel_ratio"]))
        g = d.get("governor_schedule")
        table = None if g is None else GovernorGainSchedule.from_dict(g)
        sel = LimiterSelection({n: tuple(v) for n, v in d["loops"].items()},
                               fuel_min=d["fuel_limits_kg_s"][0],
                               fuel_max=d["fuel_limits_kg_s"][1], bias=d["bias_kg_s"],
                               tracking_time=d["tracking_time_s"], signals=d["signals"],
                               schedules=schedules, sensors=d["sensors_s"],
                               compensation=d["compensation_s"], governor_schedule=table)
        return governor_law(sel, d["limits"], d["sample_time_s"], d["discretization"],
                            source, governor_schedule=table)
    except (KeyError, TypeError, IndexError, ValueError) as exc:
        raise DesignError(f"{source}: malformed governor selection ({exc!r})") from None


# ---------------------------------------------------------------- inputs' defined behaviour
#: status bits of a step (``<LOOP>_STATUS_...`` in the header; ``s->status``)
STATUS_BITS = {"INVALID_MEASUREMENT": 1, "INVALID_SETPOINT": 2, "SETPOINT_CLAMPED": 4,
               "INVALID_LIMIT": 8}
#: how far beyond the position's declared range an LVDT reading is still a piston that
#: can be there (overtravel, noise): a fraction of the range, each side; a reading beyond
#: is an LVDT fault (open or shorted coil), not a position. Also widens the ambient
#: temperature's declared range into the governor's plausible T1.
MEASUREMENT_MARGIN = 0.1


@dataclass(frozen=True)
class InputCheck:
    """A plausibility check of one input of a step: finite and in ``[low, high]``
    (``low_open``: ``> low``); a failed check sets ``status`` and the step holds."""

    column: int         # in an input row (:func:`input_names`)
    name: str
    unit: str
    low: float          # -inf: no lower bound
    high: float         # inf: no upper bound
    low_open: bool
    status: str         # a key of STATUS_BITS
    why: str

    def ok(self, v: float) -> bool:
        v = float(v)
        return (math.isfinite(v) and (v > self.low if self.low_open else v >= self.low)
                and v <= self.high)


@functools.cache
def _plant_range(plant_name: str, signal: str, travel_parameter: str | None = None):
    """A shipped plant's declared range of ``signal`` (low, high; None: open), and the
    value of ``travel_parameter`` (None without one)."""
    import plants

    plant = plants.load(plant_name)
    s = plant.signal(signal)
    travel = (None if travel_parameter is None
              else float(getattr(plant.params, travel_parameter)))
    return s.low, s.high, travel


def setpoint_range(law) -> tuple[float, float]:
    """The setpoint's declared range, to which the generated step clamps it.

    A position loop: its controlled signal's declared range (``plant.signal``: the
    stroke), else ``[0, travel]`` (the loop's travel parameter: the FCU's metering
    contour end). The governor: ``[0, pt_speed_limit]`` (the engine's PT overspeed
    limit).
    """
    if law.setpoint_range is not None:
        return tuple(float(v) for v in law.setpoint_range)
    import plants

    if isinstance(law, GovernorLaw):
        return 0.0, float(plants.default_parameters("engine").pt_speed_limit)
    from .registry import loop_definition

    d = loop_definition(law.loop)
    s_low, s_high, travel = _plant_range(d.plant, d.output, d.travel_parameter)
    low = 0.0 if s_low is None else float(s_low)
    high = low + (1.0 if travel is None else travel) if s_high is None else float(s_high)
    return low, high


def input_checks(law) -> list[InputCheck]:
    """Every plausibility check the generated step makes before it computes (the
    README's and docs/export.md's table), in input-row order (:func:`input_names`).

    Position loops: the LVDT signal within the volts of the setpoint's range widened by
    :data:`MEASUREMENT_MARGIN` each side; the scheduling inputs finite (outside their
    grids they are clamped, flagged by ``clamped``); the setpoint finite. The governor:
    the speeds ``>= 0`` (spools do not turn backwards), TIT and P3 ``> 0`` (absolute),
    T1 within the ambient temperature's declared range widened by the margin; the
    setpoint and every limit finite.
    """
    inf = math.inf
    if isinstance(law, GovernorLaw):
        sel = law.law.selection
        t_low, t_high, _ = _plant_range("engine", "ambient_temperature")
        margin = MEASUREMENT_MARGIN * (t_high - t_low)
        rules = {"pt_speed": (0.0, inf, False, "rad/s", "a spool does not turn backwards"),
                 "hp_speed": (0.0, inf, False, "rad/s", "a spool does not turn backwards"),
                 "tit": (0.0, inf, True, "K", "an absolute temperature"),
                 "p3": (0.0, inf, True, "Pa", "an absolute pressure"),
                 "T1": (t_low - margin, t_high + margin, False, "K",
                        f"the ambient temperature's declared range {t_low:g}-{t_high:g} K "
                        f"widened by {MEASUREMENT_MARGIN:g} of it each side")}
        out = [InputCheck(0, "pt_speed_reference", "rad/s", -inf, inf, False,
                          "INVALID_SETPOINT", "finite")]
        for k, sig in enumerate(sel.signal_names):
            low, high, open_, unit, why = rules.get(sig, (-inf, inf, False, "SI", "finite"))
            out.append(InputCheck(1 + k, sig, unit, low, high, open_, "INVALID_MEASUREMENT",
                                  why))
        m = len(sel.signal_names)
        for k, n in enumerate(sel.names[1:]):
            out.append(InputCheck(1 + m + k, f"{n}_limit", "SI", -inf, inf, False,
                                  "INVALID_LIMIT", "finite"))
        return out
    ecu = law.law
    el = ecu.laws.flat[0] if isinstance(ecu, ScheduledEcuLaw) else ecu
    low, high = setpoint_range(law)
    margin = MEASUREMENT_MARGIN * (high - low)
    volts = sorted(el.reference_gain * (v - el.reference_null)
                   for v in (low - margin, high + margin))
    out = [InputCheck(0, law.reference, law.reference_unit, -inf, inf, False,
                      "INVALID_SETPOINT", "finite"),
           InputCheck(1, law.measurement, "V", volts[0], volts[1], False,
                      "INVALID_MEASUREMENT",
                      f"the LVDT volts of {low:g}-{high:g} {law.reference_unit} widened by "
                      f"{MEASUREMENT_MARGIN:g} of it each side")]
    for k, (name, unit, _desc) in enumerate(law.variables):
        out.append(InputCheck(2 + k, name, unit or "-", -inf, inf, False,
                              "INVALID_MEASUREMENT", "finite (clamped to its grid)"))
    return out


def held_command(law) -> float:
    """The command a step returns before its first valid sample (what ``init`` sets):
    the bias clamped to the command's limits (a scheduled law without a fixed bias: the
    bias at the grid's first point); the governor: its bias clamped to the fuel
    limits."""
    if isinstance(law, GovernorLaw):
        sel = law.law.selection
        return float(min(max(sel.bias, sel.fuel_limits[0]), sel.fuel_limits[1]))
    ecu = law.law
    lo, hi = ecu.limits
    if isinstance(ecu, ScheduledEcuLaw):
        bias = ecu.fixed_bias if ecu.fixed_bias is not None else ecu.laws.ravel(
            order="C")[0].bias
    else:
        bias = ecu.bias
    return float(min(max(bias, lo), hi))


def guarded_outputs(law, inputs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The generated step's defined behaviour on any input rows, in Python: the
    commands, flags and status words a C build must give.

    A row failing an :func:`input_checks` check is not computed: the state stays, the
    command is the last valid one (:func:`held_command` before any), the flag stays, the
    status says which kind of input failed. Otherwise the setpoint is clamped to
    :func:`setpoint_range` (status ``SETPOINT_CLAMPED`` when it was outside) and the
    Python law steps on the row (:func:`law_outputs`' law, same state).
    """
    inputs = np.atleast_2d(np.asarray(inputs, dtype=float))
    checks = input_checks(law)
    low, high = setpoint_range(law)
    governor = isinstance(law, GovernorLaw)
    ecu = law.law
    x = None if governor else ecu.initial_state()
    command, flag = held_command(law), 0.0
    cmds, flags, statuses = [], [], []
    for row in inputs:
        status = 0
        for c in checks:
            if not c.ok(row[c.column]):
                status |= STATUS_BITS[c.status]
        if not status:
            row = row.copy()
            if row[0] < low or row[0] > high:
                row[0] = min(max(row[0], low), high)
                status = STATUS_BITS["SETPOINT_CLAMPED"]
            if governor:
                if x is None:
                    x = ecu.initial_state(measurements=dict(zip(ecu.input_names, row)))
                x, command, k = ecu.step(x, row)
                flag = float(k)
            elif isinstance(ecu, ScheduledEcuLaw):
                x, command, cl = ecu.step(x, row[0], row[1], row[2:])
                flag = float(cl)
            else:
                x, command = ecu.step(x, row[0], row[1])
                flag = 0.0
        cmds.append(command)
        flags.append(flag)
        statuses.append(status)
    return np.asarray(cmds), np.asarray(flags), np.asarray(statuses)


# ---------------------------------------------------------------- C text
_REAL_TYPEDEF = """\
#ifndef TURBOCTL_REAL_DEFINED
#define TURBOCTL_REAL_DEFINED
/* the arithmetic type: double, or float with -DTURBOCTL_FLOAT */
#ifdef TURBOCTL_FLOAT
typedef float turboctl_real;
#else
typedef double turboctl_real;
#endif
#endif
"""

_C_PRELUDE = """\
/* a constant in the build's precision */
#define TC_R(x) ((turboctl_real)(x))
#ifdef TURBOCTL_FLOAT
#define TC_SQRT(x) sqrtf(x)
#else
#define TC_SQRT(x) sqrt(x)
#endif
#define TC_MIN(a, b) ((a) < (b) ? (a) : (b))
#define TC_MAX(a, b) ((a) > (b) ? (a) : (b))
"""


def _banner(what: str, source: str) -> str:
    return (f"/* {what}\n * Generated by turboctl (design.c_export) from {source}.\n"
            f" * Do not edit: regenerate with 'turboctl export'. C99, no dynamic memory,\n"
            f" * no globals but static const tables; see README.md. */\n")


def _array(name: str, values, per_line: int = 4) -> str:
    vals = [_lit(v) for v in np.asarray(values, dtype=float).ravel()]
    lines = []
    for k in range(0, len(vals), per_line):
        lines.append("    " + ", ".join(vals[k:k + per_line]))
    return (f"static const turboctl_real {name}[{len(vals)}] = {{\n" + ",\n".join(lines)
            + "\n};\n")


def _coefficients(law) -> tuple[list[str], np.ndarray]:
    """The discrete law's coefficients at every grid point (C order of the grid), in the
    order of ScheduledEcuLaw._build: names and a (points x coefficients) table."""
    def row(e):
        n = e.a.shape[0]
        vals = list(e.a.ravel()) + list(e.b.ravel()) + list(e.c.ravel()) + [e.d[0, 0]]
        vals += [e.r0 * e.sample_time, e.c_q, e.bias,
                 e.sample_time / e.tracking_time if e.integrator else 0.0]
        names = ([f"a{i}{j}" for i in range(n) for j in range(n)] + [f"b{i}" for i in range(n)]
                 + [f"c{i}" for i in range(n)] + ["d", "rt", "cq", "bias", "kt"])
        return names, vals

    laws = law.laws.ravel(order="C") if isinstance(law, ScheduledEcuLaw) else [law]
    names = row(laws[0])[0]
    table = np.array([row(e)[1] for e in laws], dtype=float)
    return names, table


def _status_defines(U: str, governor: bool) -> list[str]:
    return (["/* s->status after a step (bits; 0: every input valid and used as given).",
             " * INVALID_*: the step computed nothing: the state is unchanged and the",
             " * command returned is the last valid one (at start the init's); the caller's",
             " * fault logic decides what to do after how many such samples. */"]
            + [f"#define {U}_STATUS_{k} {v}" for k, v in STATUS_BITS.items()
               if governor or k != "INVALID_LIMIT"])


def _guard(law, U: str, exprs: dict, held: str) -> list[str]:
    """The step's plausibility checks (:func:`input_checks`), then the hold (return
    ``held``, nothing advanced) and the setpoint's clamp."""
    out = ["    /* the inputs' plausibility (README: defined behaviour) */"]
    for c in input_checks(law):
        v = exprs[c.column]
        conds = [f"isfinite({v})"]
        if math.isfinite(c.low):
            conds.append(f"{v} {'>' if c.low_open else '>='} {_r(c.low)}")
        if math.isfinite(c.high):
            conds.append(f"{v} <= {_r(c.high)}")
        out.append(f"    if (!({' && '.join(conds)})) status |= {U}_STATUS_{c.status};"
                   f"  /* {c.name}: {c.why} */")
    low, high = setpoint_range(law)
    out += ["    s->status = status;",
            f"    if (status) return {held};  /* hold: nothing advanced */",
            f"    if (setpoint < {U}_SETPOINT_LOW || setpoint > {U}_SETPOINT_HIGH) {{",
            f"        setpoint = setpoint < {U}_SETPOINT_LOW ? {U}_SETPOINT_LOW : "
            f"{U}_SETPOINT_HIGH;",
            f"        s->status = {U}_STATUS_SETPOINT_CLAMPED;", "    }"]
    del low, high
    return out


def _position_c(p: PositionLaw) -> tuple[str, str]:
    law, L = p.law, p.loop
    U = L.upper()
    scheduled = isinstance(law, ScheduledEcuLaw)
    first = law.laws.flat[0] if scheduled else law
    n = first.a.shape[0]
    integ = first.integrator
    nstates = law.nstates
    names, table = _coefficients(law)
    ncoef = len(names)
    idx = {nm: k for k, nm in enumerate(names)}
    lo, hi = law.limits
    fixed = getattr(law, "fixed_bias", None) if scheduled else None
    mname = c_identifier(p.measurement)
    sp_low, sp_high = setpoint_range(p)
    # ---- header
    meas = [f"    turboctl_real {mname};  /* LVDT signal [V] (after the demodulation "
            f"filter) */"]
    for name, unit, desc in p.variables:
        meas.append(f"    turboctl_real {c_identifier(name)};  /* {desc} "
                    f"[{unit or '-'}] (scheduling) */")
    h = [_banner(f"ECU law of the {L} loop.", p.source), f"#ifndef TURBOCTL_{U}_H",
         f"#define TURBOCTL_{U}_H", "", _REAL_TYPEDEF,
         "#ifdef __cplusplus", 'extern "C" {', "#endif", "",
         f"/* sample time [s]: call {L}_step once every sample */",
         f"#define {U}_SAMPLE_TIME {_lit(law.sample_time)}",
         "/* the command's limits [A] */",
         f"#define {U}_COMMAND_LOW {_lit(lo)}", f"#define {U}_COMMAND_HIGH {_lit(hi)}",
         f"#define {U}_NSTATES {nstates}",
         f"/* the setpoint's declared range [{p.reference_unit}]: a setpoint outside is "
         f"clamped to it */",
         f"#define {U}_SETPOINT_LOW {_lit(sp_low)}",
         f"#define {U}_SETPOINT_HIGH {_lit(sp_high)}",
         *_status_defines(U, False), "",
         "typedef struct {", *meas, f"}} {L}_measurements;", "",
         "/* owned by the caller; set by the init functions, advanced by the step */",
         "typedef struct {",
         f"    turboctl_real x[{max(nstates, 1)}];  /* controller states"
         + (" (the last: the integral)" if integ else "") + " */",
         "    int clamped;  /* 1 when a scheduling input was outside its grid (clamped) */",
         "    turboctl_real command;  /* the last valid command [A] (held on invalid "
         "input) */",
         f"    int status;  /* the last step's {U}_STATUS_ bits */",
         f"}} {L}_state;", "",
         "/* at rest: every state zero (the command is the bias at zero error) */",
         f"void {L}_init({L}_state *s);"]
    if integ:
        h += ["/* at rest with the command `command` [A] at zero error (bumpless start at "
              "an operating point) */",
              f"void {L}_init_command({L}_state *s, turboctl_real command, "
              f"const {L}_measurements *m);"]
    h += [f"/* one sample: measurements, setpoint {p.reference} [{p.reference_unit}] -> "
          f"current command [A] */",
          f"turboctl_real {L}_step({L}_state *s, const {L}_measurements *m, "
          f"turboctl_real setpoint);", "",
          "#ifdef __cplusplus", "}", "#endif", f"#endif /* TURBOCTL_{U}_H */", ""]
    # ---- source
    c = [_banner(f"ECU law of the {L} loop.", p.source), f'#include "turboctl_{L}.h"',
         "#include <math.h>", "", _C_PRELUDE]
    if scheduled:
        axes = law.axes
        dims = len(axes)
        for i, a in enumerate(axes):
            c.append(f"/* grid of {law.variables[i]} */")
            c.append(_array(f"axis{i}", a))
        c.append(f"/* coefficients at each grid point (C order of the grid), each row: "
                 f"{', '.join(names)} */")
        c.append(_array("coef", table, per_line=ncoef if ncoef <= 5 else 4))
        c.append(f"#define NCOEF {ncoef}")
        c.append("")
        strides = [int(np.prod([len(a) for a in axes[i + 1:]])) for i in range(dims)]
        body = [f"static int lookup(const {L}_measurements *m, turboctl_real *k)", "{",
                f"    turboctl_real t[{dims}];", f"    int j[{dims}];",
                "    int c, i, clamped = 0;"]
        for i, a in enumerate(axes):
            v = f"m->{c_identifier(law.variables[i])}"
            body += [f"    {{   /* {law.variables[i]}: clamp to the grid, find the cell */",
                     f"        turboctl_real v = {v};",
                     f"        if (!(v >= axis{i}[0])) {{ v = axis{i}[0]; clamped = 1; }}",
                     f"        if (v > axis{i}[{len(a) - 1}]) {{ v = axis{i}[{len(a) - 1}]; "
                     f"clamped = 1; }}",
                     f"        j[{i}] = 0;",
                     f"        while (j[{i}] < {len(a) - 2} && v >= axis{i}[j[{i}] + 1]) "
                     f"j[{i}]++;",
                     f"        t[{i}] = (v - axis{i}[j[{i}]]) / (axis{i}[j[{i}] + 1] - "
                     f"axis{i}[j[{i}]]);", "    }"]
        body += ["    for (i = 0; i < NCOEF; i++) k[i] = TC_R(0.0);",
                 f"    for (c = 0; c < {2 ** dims}; c++) {{  /* the cell's corners */",
                 "        turboctl_real w = TC_R(1.0);", "        int row = 0;"]
        for i in range(dims):
            body += [f"        if (c & {1 << i}) {{ w *= t[{i}]; row += (j[{i}] + 1) * "
                     f"{strides[i]}; }}",
                     f"        else {{ w *= TC_R(1.0) - t[{i}]; row += j[{i}] * {strides[i]}; }}"]
        body += ["        for (i = 0; i < NCOEF; i++) k[i] += w * coef[row * NCOEF + i];",
                 "    }", "    return clamped;", "}", ""]
        c += body
    else:
        c.append(f"/* the law's coefficients: {', '.join(names)} */")
        c.append(_array("coef", table, per_line=4))
        c.append(f"#define NCOEF {ncoef}")
        c.append("")
        c += [f"static int lookup(const {L}_measurements *m, turboctl_real *k)", "{",
              "    int i;", "    (void)m;", "    for (i = 0; i < NCOEF; i++) k[i] = coef[i];",
              "    return 0;", "}", ""]
    c += [f"void {L}_init({L}_state *s)", "{", "    int i;",
          f"    for (i = 0; i < {max(nstates, 1)}; i++) s->x[i] = TC_R(0.0);",
          "    s->clamped = 0;",
          f"    s->command = {_r(held_command(p))};  /* the bias within the limits */",
          "    s->status = 0;", "}", ""]
    bias_expr = _r(fixed) if fixed is not None else f"k[{idx['bias']}]"
    if integ:
        c += [f"void {L}_init_command({L}_state *s, turboctl_real command, "
              f"const {L}_measurements *m)", "{", "    turboctl_real k[NCOEF];",
              f"    {L}_init(s);", "    s->clamped = lookup(m, k);",
              f"    s->x[{nstates - 1}] = {_r(law.sign)} * (command - {bias_expr});",
              "    s->command = command;", "}", ""]
    sign = _r(law.sign)
    step = [f"turboctl_real {L}_step({L}_state *s, const {L}_measurements *m, "
            f"turboctl_real setpoint)", "{", "    turboctl_real k[NCOEF];",
            "    turboctl_real e, v, cmd, bias;", "    int status = 0;"]
    if n:
        step.append(f"    turboctl_real xn[{n}];")
        step.append("    int i, j;")
    exprs = {0: "setpoint", 1: f"m->{mname}"}
    exprs.update({2 + i: f"m->{c_identifier(v[0])}" for i, v in enumerate(p.variables)})
    step += _guard(p, U, exprs, "s->command")
    step += ["    s->clamped = lookup(m, k);",
             f"    bias = {bias_expr};",
             "    /* error [V]: the setpoint through the LVDT's gain and null, minus the "
             "measurement */",
             f"    e = {_r(law.reference_gain)} * (setpoint - {_r(law.reference_null)}) - "
             f"m->{mname};",
             f"    v = k[{idx['d']}] * e;"]
    if n:
        step += [f"    for (i = 0; i < {n}; i++) v += k[{idx['c0']} + i] * s->x[i];",
                 f"    for (i = 0; i < {n}; i++) {{",
                 f"        xn[i] = k[{idx['b0']} + i] * e;",
                 f"        for (j = 0; j < {n}; j++) xn[i] += k[{idx['a00']} + {n} * i + j] "
                 f"* s->x[j];", "    }"]
    if integ:
        q = f"s->x[{n}]"
        step += [f"    v = v + {q} + k[{idx['cq']}] * e;"]
    step += ["    /* the current limits */",
             f"    cmd = bias + {sign} * v;",
             f"    if (cmd < {_r(lo)}) cmd = {_r(lo)};",
             f"    if (cmd > {_r(hi)}) cmd = {_r(hi)};"]
    if integ:
        step.append(f"    {{   /* the integral and its anti-windup ({law.anti_windup}) */")
        if law.anti_windup != "none":
            step.append(f"        turboctl_real v_sat = {sign} * (cmd - bias);")
        if law.anti_windup == "back_calculation":
            step.append(f"        {q} = {q} + k[{idx['rt']}] * e + k[{idx['kt']}] * "
                        f"(v_sat - v);")
        elif law.anti_windup == "conditional":
            step += ["        int pushing = (v > v_sat && e > 0) || (v < v_sat && e < 0);",
                     f"        if (!pushing) {q} = {q} + k[{idx['rt']}] * e;"]
        else:
            step.append(f"        {q} = {q} + k[{idx['rt']}] * e;")
        step.append("    }")
    if n:
        step.append(f"    for (i = 0; i < {n}; i++) s->x[i] = xn[i];")
    step += ["    s->command = cmd;", "    return cmd;", "}", ""]
    c += step
    return "\n".join(h), "\n".join(c)


def _governor_c(g: GovernorLaw) -> tuple[str, str]:
    law = g.law
    sel, dt = law.selection, law.sample_time
    names, sigs = list(sel.names), list(sel.signal_names)
    nq = len(names)
    lagged = [s for s in sigs if sel.sensors.get(s)]
    compensated = [s for s in lagged if sel.compensation.get(s)]
    units = {"pt_speed": "rad/s", "hp_speed": "rad/s", "tit": "K", "p3": "Pa", "T1": "K"}
    desc = {"pt_speed": "power-turbine (output) speed", "hp_speed": "HP (gas-generator) speed",
            "tit": "turbine inlet temperature (thermocouple)",
            "p3": "compressor delivery pressure P3", "T1": "engine inlet temperature T1"}
    n_states = law.nstates
    L, U = "governor", "GOVERNOR"
    sp_low, sp_high = setpoint_range(g)
    meas = [f"    turboctl_real {c_identifier(s)};  /* {desc.get(s, s)} "
            f"[{units.get(s, 'SI')}] */" for s in sigs]
    limit_members = [f"    turboctl_real {c_identifier(n)}_limit;  /* "
                     f"[{units.get(sel.loop_signals[n], 'SI')}], default {g.limits[n]:.6g} */"
                     for n in names[1:]]
    labels = list(SELECTED_LABELS)
    sel_doc = [f" *   {k}: {n}" for k, n in enumerate(names)] + [
        f" *   {nq}: acceleration schedule", f" *   {nq + 1}: deceleration schedule"]
    h = [_banner("ECU law of the engine governor and its limiters (min/max selection).",
                 g.source),
         f"#ifndef TURBOCTL_{U}_H", f"#define TURBOCTL_{U}_H", "", _REAL_TYPEDEF,
         "#ifdef __cplusplus", 'extern "C" {', "#endif", "",
         f"/* sample time [s]: call {L}_step once every sample */",
         f"#define {U}_SAMPLE_TIME {_lit(dt)}",
         "/* the fuel demand's limits [kg/s] */",
         f"#define {U}_FUEL_MIN {_lit(sel.fuel_limits[0])}",
         f"#define {U}_FUEL_MAX {_lit(sel.fuel_limits[1])}",
         f"#define {U}_NSTATES {n_states}", f"#define {U}_NLOOPS {nq}",
         "/* the setpoint's declared range [rad/s] (up to the engine's PT overspeed "
         "limit): a setpoint outside is clamped to it */",
         f"#define {U}_SETPOINT_LOW {_lit(sp_low)}",
         f"#define {U}_SETPOINT_HIGH {_lit(sp_high)}",
         *_status_defines(U, True), "",
         "typedef struct {", *meas, f"}} {L}_measurements;", "",
         "/* owned by the caller. x: the loops' integrals [kg/s] ("
         + ", ".join(names) + "), the sensors (" + ", ".join(lagged) + "), the compensators ("
         + (", ".join(compensated) or "none") + ").",
         " * The limits are set to the design's by the init functions; the caller may "
         "change them.",
         " * selected, after a step:", *sel_doc, " */", "typedef struct {",
         f"    turboctl_real x[{n_states}];", *limit_members,
         "    int selected;", "    int primed;  /* 0: the first step starts the sensors at "
         "its measurements */",
         "    turboctl_real demand;  /* the last valid demand [kg/s] (held on invalid "
         "input) */",
         f"    int status;  /* the last step's {U}_STATUS_ bits */",
         f"}} {L}_state;", "",
         "/* at rest: integrals zero (the demand is the bias), design limits; the sensors "
         "start at the first step's measurements */",
         f"void {L}_init({L}_state *s);",
         "/* at rest at the demand `demand` [kg/s], the sensors at `m` */",
         f"void {L}_init_at({L}_state *s, const {L}_measurements *m, turboctl_real demand);",
         "/* one sample: measurements, setpoint pt_speed_reference [rad/s] -> fuel demand "
         "[kg/s] */",
         f"turboctl_real {L}_step({L}_state *s, const {L}_measurements *m, "
         f"turboctl_real setpoint);", "",
         "#ifdef __cplusplus", "}", "#endif", f"#endif /* TURBOCTL_{U}_H */", ""]
    del labels
    c = [_banner("ECU law of the engine governor and its limiters.", g.source),
         f'#include "turboctl_{L}.h"', "#include <math.h>", "", _C_PRELUDE]
    s = sel.schedules
    gov = sel.governor_schedule
    if s is not None:
        c.append("/* acceleration / deceleration Wf/P3 [kg/(s Pa)] against corrected HP "
                 "speed [rad/s]; linear, clamped */")
        c.append(_array("accel_speed", s.accel_speed))
        c.append(_array("accel_ratio", s.accel_ratio))
        c.append(_array("decel_speed", s.decel_speed))
        c.append(_array("decel_ratio", s.decel_ratio))
    if gov is not None:
        c.append(f"/* the governor's PI gains against corrected HP speed [rad/s] "
                 f"({gov.source.replace('*/', '* /')}):"
                 " kp [kg/s per rad/s], ki [kg/s per rad];\n * linear, clamped; they act on "
                 "the corrected PT-speed error (N_ref - N) / sqrt(T1 / 288.15 K) */")
        c.append(_array("governor_speed", gov.speeds))
        c.append(_array("governor_kp", gov.kp))
        c.append(_array("governor_ki", gov.ki))
    if s is not None or gov is not None:
        c += ["static turboctl_real table(const turboctl_real *x, const turboctl_real *y, "
              "int n, turboctl_real v)", "{", "    int j = 0;",
              "    turboctl_real t;", "    if (!(v >= x[0])) v = x[0];",
              "    if (v > x[n - 1]) v = x[n - 1];",
              "    while (j < n - 2 && v >= x[j + 1]) j++;",
              "    t = (v - x[j]) / (x[j + 1] - x[j]);",
              "    return (TC_R(1.0) - t) * y[j] + t * y[j + 1];", "}", ""]
    # init
    c += [f"void {L}_init({L}_state *s)", "{", "    int i;",
          f"    for (i = 0; i < {n_states}; i++) s->x[i] = TC_R(0.0);"]
    c += [f"    s->{c_identifier(n)}_limit = {_r(g.limits[n])};" for n in names[1:]]
    c += ["    s->selected = 0;", "    s->primed = 0;",
          f"    s->demand = {_r(held_command(g))};  /* the bias within the fuel limits */",
          "    s->status = 0;", "}", ""]
    c += [f"void {L}_init_at({L}_state *s, const {L}_measurements *m, turboctl_real demand)",
          "{", "    int i;", f"    {L}_init(s);",
          f"    for (i = 0; i < {nq}; i++) s->x[i] = demand - {_r(sel.bias)};"]
    for k, sig in enumerate(lagged):
        c.append(f"    s->x[{nq + k}] = m->{c_identifier(sig)};")
    for k, sig in enumerate(compensated):
        c.append(f"    s->x[{nq + len(lagged) + k}] = m->{c_identifier(sig)};")
    c += ["    s->primed = 1;", "    s->demand = demand;", "}", ""]
    # step
    st = [f"turboctl_real {L}_step({L}_state *s, const {L}_measurements *m, "
          f"turboctl_real setpoint)", "{",
          f"    turboctl_real e[{nq}], w[{nq}];",
          "    turboctl_real lowest, chosen, bounded, w_out;", "    int loop, index, held;",
          "    int status = 0;"]
    for sig in sigs:
        st.append(f"    turboctl_real seen_{c_identifier(sig)};")
    if s is not None or gov is not None:
        st.append("    turboctl_real n_c;")
    if s is not None:
        st.append("    turboctl_real accel, decel;")
    if gov is not None:
        st.append("    turboctl_real gain_factor, kp_0, ki_0;")
    exprs = {0: "setpoint"}
    exprs.update({1 + k: f"m->{c_identifier(sig)}" for k, sig in enumerate(sigs)})
    exprs.update({1 + len(sigs) + k: f"s->{c_identifier(n)}_limit"
                  for k, n in enumerate(names[1:])})
    st += _guard(g, U, exprs, "s->demand")
    st += ["    if (!s->primed) {  /* the sensors start at the first measurements */"]
    st += [f"        s->x[{nq + k}] = m->{c_identifier(sig)};" for k, sig in enumerate(lagged)]
    st += [f"        s->x[{nq + len(lagged) + k}] = m->{c_identifier(sig)};"
           for k, sig in enumerate(compensated)]
    st += ["        s->primed = 1;", "    }"]
    st.append("    /* the sensors: y_s+ = y_s + (1 - exp(-T/tau)) (y - y_s), exact for a "
              "held input */")
    for k, sig in enumerate(lagged):
        cid = c_identifier(sig)
        tau = float(sel.sensors[sig])
        alpha = 1.0 - math.exp(-dt / tau)
        st.append(f"    {{ turboctl_real ys_{cid} = s->x[{nq + k}];")
        # compensator needs the sensor before its update
        comp = sig in compensated
        st.append(f"      seen_{cid} = ys_{cid} + {_r(alpha)} * (m->{cid} - ys_{cid});  "
                  f"/* tau {tau:g} s */")
        st.append(f"      s->x[{nq + k}] = seen_{cid};")
        if comp:
            j = compensated.index(sig)
            tau_c = float(sel.compensation[sig])
            a, a_c = math.exp(-dt / tau), math.exp(-dt / tau_c)
            kc = tau / (tau - tau_c) * (a - a_c)
            r = tau / tau_c
            vi = nq + len(lagged) + j
            st += [f"      {{ /* lead-lag (tau s + 1)/(tau_c s + 1), tau_c {tau_c:g} s: "
                   f"its lag v sampled exactly with the sensor */",
                   f"        turboctl_real v = m->{cid} + (s->x[{vi}] - m->{cid}) * {_r(a_c)}"
                   f" + (ys_{cid} - m->{cid}) * {_r(kc)};",
                   f"        s->x[{vi}] = v;",
                   f"        seen_{cid} = {_r(r)} * seen_{cid} + {_r(1.0 - r)} * v;", "      }"]
        st.append("    }")
    for sig in sigs:
        if sig not in lagged:
            st.append(f"    seen_{c_identifier(sig)} = m->{c_identifier(sig)};")
    tstd = STANDARD_TEMPERATURE
    if s is not None or gov is not None:
        st += ["    /* the sensed corrected HP speed */",
               f"    n_c = seen_hp_speed / TC_SQRT(seen_T1 / {_r(tstd)});"]
    if gov is not None:
        st += ["    /* the governor's gains at n_c (the table's, linear, clamped) times "
               "1 / sqrt(theta): they act on the corrected PT-speed error */",
               f"    gain_factor = TC_R(1.0) / TC_SQRT(seen_T1 / {_r(tstd)});",
               f"    kp_0 = table(governor_speed, governor_kp, {len(gov.speeds)}, n_c) * "
               "gain_factor;",
               f"    ki_0 = table(governor_speed, governor_ki, {len(gov.speeds)}, n_c) * "
               "gain_factor;"]
    if s is not None:
        st += ["    /* the schedules at the sensed corrected HP speed, times the sensed P3, "
               "corrected for T1 */",
               f"    accel = table(accel_speed, accel_ratio, {len(s.accel_speed)}, n_c) * "
               f"seen_p3 * TC_SQRT(seen_T1 / {_r(tstd)});",
               f"    decel = table(decel_speed, decel_ratio, {len(s.decel_speed)}, n_c) * "
               f"seen_p3 / TC_SQRT(seen_T1 / {_r(tstd)});"]
    st.append("    /* each loop's error and fuel demand */")
    half = 0.5 * dt if law.method == "tustin" else 0.0
    ki_of = {}
    for k, n in enumerate(names):
        kp, ki, sense = (float(v) for v in sel.loops[n][:3])
        kp_c, ki_c, direct_c = _r(kp), _r(ki), _r(half * ki)
        if k == 0 and gov is not None:  # scheduled: the Tustin term is T/2 ki_0
            kp_c, ki_c, direct_c = "kp_0", "ki_0", f"{_r(half)} * ki_0"
        ki_of[n] = ki_c
        target = "setpoint" if k == 0 else f"s->{c_identifier(n)}_limit"
        sensed = f"seen_{c_identifier(sel.loop_signals[n])}"
        st.append(f"    e[{k}] = {_r(sense)} * ({target} - {sensed});  /* {n} */")
        st.append(f"    w[{k}] = {_r(sel.bias)} + {kp_c} * e[{k}] + s->x[{k}] + "
                  f"{direct_c} * e[{k}];")
    raising = [sel.loop_kind(n) == "max" for n in names]
    st.append("    /* min selection (the limiters take fuel away), then max (the minimum "
              "loops add it) */")
    st.append("    lowest = w[0];")
    for k in range(1, nq):
        if not raising[k]:
            st.append(f"    lowest = TC_MIN(lowest, w[{k}]);")
    st.append("    chosen = lowest;")
    for k in range(1, nq):
        if raising[k]:
            st.append(f"    chosen = TC_MAX(chosen, w[{k}]);")
    st.append("    bounded = chosen;")
    if s is not None:
        st += ["    bounded = TC_MIN(bounded, accel);", "    bounded = TC_MAX(bounded, decel);"]
    st += [f"    w_out = TC_MIN(TC_MAX(bounded, {_r(sel.fuel_limits[0])}), "
           f"{_r(sel.fuel_limits[1])});",
           "    /* which loop is selected: the last of the lowest, then a winning minimum "
           "loop */", "    loop = 0;"]
    eps = _r(1e-12)
    for k in range(1, nq):
        if not raising[k]:
            st.append(f"    if (w[{k}] <= lowest + {eps}) loop = {k};")
    for k in range(1, nq):
        if raising[k]:
            st.append(f"    if (w[{k}] > lowest + {eps} && w[{k}] >= chosen - {eps}) "
                      f"loop = {k};")
    st.append("    index = loop;")
    if s is not None:
        st += [f"    if (chosen > accel + {eps}) index = {nq};",
               f"    if (decel > TC_MIN(chosen, accel) + {eps}) index = {nq + 1};",
               "    /* the acceleration schedule bounds the demand: every integrator "
               "tracks it */",
               f"    held = chosen > accel + {eps} && "
               f"(w_out - accel < {eps} && accel - w_out < {eps});"]
    else:
        st.append("    held = 0;")
    st.append("    /* the integrals: back-calculation of the selected loop, tracking of the "
              "others */")
    tt = float(sel.tracking_time)
    for k, n in enumerate(names):
        ki_c = ki_of[n]
        st.append(f"    if (loop == {k} && !held) s->x[{k}] = s->x[{k}] + {_r(dt)} * "
                  f"({ki_c} * e[{k}] + (w_out - w[{k}]) / {_r(tt)});")
        st.append(f"    else s->x[{k}] = s->x[{k}] + {_r(dt)} * ({ki_c} * e[{k}] + "
                  f"(w_out - {_r(sel.bias)} - s->x[{k}]) / {_r(tt)});")
    st += ["    s->selected = index;", "    s->demand = w_out;", "    return w_out;", "}", ""]
    c += st
    return "\n".join(h), "\n".join(c)


_FLOAT_DEFAULT = """\
/* exported with --float: float unless built with -DTURBOCTL_DOUBLE */
#if !defined(TURBOCTL_DOUBLE) && !defined(TURBOCTL_FLOAT)
#define TURBOCTL_FLOAT
#endif
"""


def generate(law, *, float_default: bool = False) -> dict:
    """``{file name: text}`` of the C library of a :class:`PositionLaw` or
    :class:`GovernorLaw` (``float_default``: see :func:`export_files`)."""
    if isinstance(law, GovernorLaw):
        h, c = _governor_c(law)
        name = "governor"
    else:
        h, c = _position_c(law)
        name = law.loop
    if float_default:
        h = h.replace(_REAL_TYPEDEF, _FLOAT_DEFAULT + _REAL_TYPEDEF, 1)
    return {f"turboctl_{name}.h": h, f"turboctl_{name}.c": c}


# ---------------------------------------------------------------- test vectors
def input_names(law) -> list[str]:
    """The columns of a test vector's inputs: the setpoint, the measurements (the
    struct's order), and for the governor the limits."""
    if isinstance(law, GovernorLaw):
        sel = law.law.selection
        return (["setpoint"] + list(sel.signal_names)
                + [f"{n}_limit" for n in sel.names[1:]])
    return ["setpoint", law.measurement] + [v[0] for v in law.variables]


def test_vectors(law, samples: int = 2000, seed: int = 15) -> np.ndarray:
    """A recorded input sequence (``samples x len(input_names)``) that visits the
    law's branches: steps large enough to saturate, scheduling inputs swept across and
    beyond their grids; for the governor every limiter, the schedules and the minimum
    loop in turn. Deterministic (``seed``)."""
    rng = np.random.default_rng(seed)
    k = np.arange(samples)
    if isinstance(law, GovernorLaw):
        return _governor_inputs(law, samples, rng)
    el = law.law.laws.flat[0] if isinstance(law.law, ScheduledEcuLaw) else law.law
    kref, null = el.reference_gain, el.reference_null
    # setpoints around the null, measurement a lagging first-order "plant" with noise;
    # inside the setpoint's declared range (the stroke: outside it the C clamps, a
    # behaviour of its own, tested apart)
    low, high = setpoint_range(law)
    levels = np.clip(null * np.array([1.0, 1.6, 0.5, 1.2, 1.0, 2.5, 0.2, 1.1]),
                     low + 0.02 * (high - low), high - 0.02 * (high - low))
    seg = max(samples // len(levels), 1)
    sp = levels[np.minimum(k // seg, len(levels) - 1)]
    pos = np.empty(samples)
    y = null
    for i in range(samples):
        y += 0.02 * (sp[i] - y)
        pos[i] = y
    meas = kref * (pos - null) + 1e-3 * rng.standard_normal(samples) * abs(kref * null)
    cols = [sp, meas]
    if isinstance(law.law, ScheduledEcuLaw):
        for i, ax in enumerate(law.law.axes):
            lo, hi = float(ax[0]), float(ax[-1])
            span = hi - lo
            phase = 2 * np.pi * (i + 1) * k / samples
            cols.append(lo + span * (0.5 + 0.65 * np.sin(phase + 0.7 * i)))
    return np.column_stack(cols)


def _governor_inputs(g: GovernorLaw, samples: int, rng) -> np.ndarray:
    sel = g.law.selection
    sigs = list(sel.signal_names)
    s = sel.schedules
    hp_design = g.limits.get("hp_speed_limiter", 4893.0) * 0.95
    base = {"pt_speed": g.limits.get("pt_speed_limiter", 2426.9) / 1.03, "tit": 1450.0,
            "hp_speed": hp_design, "p3": 1.4e6, "T1": 288.15}
    k = np.arange(samples)
    seg = max(samples // 8, 1)
    phase = np.minimum(k // seg, 7)
    ref = np.full(samples, base["pt_speed"])
    vals = {n: np.full(samples, base.get(n, 1.0)) for n in sigs}
    # 0: governing, 1: demand up (accel schedule), 2: TIT over its limit, 3: HP over its
    # limit, 4: PT overspeed, 5: demand down (decel), 6: HP under idle, 7: hot day sweep
    ref[phase == 1] *= 1.05
    vals["tit"][phase == 2] = g.limits.get("tit_limiter", 1650.0) + 30.0
    vals["hp_speed"][phase == 3] = g.limits.get("hp_speed_limiter", hp_design) + 20.0
    vals["pt_speed"][phase == 4] = g.limits.get("pt_speed_limiter", 2500.0) + 10.0
    ref[phase == 5] *= 0.9
    vals["hp_speed"][phase == 6] = g.limits.get("hp_speed_minimum", 2889.0) - 50.0
    ref[phase == 6] *= 0.93
    if s is not None:
        sweep = phase == 7
        lo, hi = float(s.accel_speed[0]), float(s.accel_speed[-1])
        vals["hp_speed"][sweep] = np.linspace(0.95 * lo, 1.05 * hi, int(sweep.sum()))
        vals["T1"][sweep] = 318.0
    for n in sigs:
        vals[n] = vals[n] * (1.0 + 2e-4 * rng.standard_normal(samples))
    cols = [ref] + [vals[n] for n in sigs] + [np.full(samples, g.limits[n])
                                               for n in sel.names[1:]]
    return np.column_stack(cols)


def law_outputs(law, inputs) -> tuple[np.ndarray, np.ndarray]:
    """The Python discrete law over ``inputs`` (:func:`test_vectors` layout), from its
    initial state (position: at rest; governor: at rest, the sensors at the first
    sample): the commands and the flags (clamped, or the selected loop)."""
    inputs = np.asarray(inputs, dtype=float)
    if isinstance(law, GovernorLaw):
        sel = law.law.selection
        order = ["pt_speed_reference"] + list(sel.signal_names) + [
            f"{n}_limit" for n in sel.names[1:]]
        assert order == list(sel.input_names)
        w, idx, _ = law.law.run(inputs)
        return w, idx.astype(float)
    ecu = law.law
    x = ecu.initial_state()
    cmds, flags = [], []
    for row in inputs:
        if isinstance(ecu, ScheduledEcuLaw):
            x, u, cl = ecu.step(x, row[0], row[1], row[2:])
        else:
            x, u = ecu.step(x, row[0], row[1])
            cl = False
        cmds.append(u)
        flags.append(float(cl))
    return np.asarray(cmds), np.asarray(flags)


def vectors_csv(law, inputs, commands, flags) -> str:
    """The back-to-back vectors as CSV text: one row per sample."""
    flag = "selected" if isinstance(law, GovernorLaw) else "clamped"
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["sample"] + input_names(law) + ["command", flag])
    for i, (row, u, f) in enumerate(zip(inputs, commands, flags)):
        w.writerow([i] + [repr(float(v)) for v in row] + [repr(float(u)), int(f)])
    return buf.getvalue()


# ---------------------------------------------------------------- README
def readme(law, samples: int) -> str:
    """The README of an export folder: signals, units, sample time, API, vectors."""
    if isinstance(law, GovernorLaw):
        sel = law.law.selection
        name, dt, source = "governor", law.law.sample_time, law.source
        rows = [("setpoint", "pt_speed_reference", "rad/s", "PT speed reference")]
        units = {"pt_speed": "rad/s", "hp_speed": "rad/s", "tit": "K", "p3": "Pa",
                 "T1": "K"}
        rows += [(f"m->{c_identifier(s)}", s, units.get(s, "SI"),
                  "sensed through a lag of "
                  f"{sel.sensors[s]:g} s" if s in sel.sensors else "raw")
                 for s in sel.signal_names]
        rows += [(f"s->{c_identifier(n)}_limit", f"{n} limit",
                  units.get(sel.loop_signals[n], "SI"), f"default {law.limits[n]:.8g}")
                 for n in sel.names[1:]]
        rows.append(("return", "fuel_demand", "kg/s",
                     f"clamped to [{sel.fuel_limits[0]:g}, {sel.fuel_limits[1]:.6g}]"))
        rows.append(("s->selected", "selected", "-",
                     ", ".join(f"{k} {n}" for k, n in enumerate(
                         sel.names + ["accel schedule", "decel schedule"]))))
        flag = "selected"
    else:
        ecu = law.law
        el = ecu.laws.flat[0] if isinstance(ecu, ScheduledEcuLaw) else ecu
        name, dt, source = law.loop, ecu.sample_time, law.source
        rows = [("setpoint", law.reference, law.reference_unit,
                 f"error e = {el.reference_gain:g} V/m (setpoint - {el.reference_null:g} m)"
                 " - LVDT"),
                (f"m->{c_identifier(law.measurement)}", law.measurement, "V",
                 "LVDT signal after its demodulation filter")]
        rows += [(f"m->{c_identifier(v)}", v, u or "-", f"{d} (scheduling; clamped to its "
                  f"grid [{float(a[0]):.6g}, {float(a[-1]):.6g}])")
                 for (v, u, d), a in zip(law.variables, getattr(ecu, "axes", []))]
        rows.append(("return", "current_command", "A",
                     f"clamped to [{ecu.limits[0]:g}, {ecu.limits[1]:g}]"))
        rows.append(("s->clamped", "clamped", "-", "1: a scheduling input was clamped"))
        flag = "clamped"
    table = "\n".join(f"| `{a}` | {b} | {c} | {d} |" for a, b, c, d in rows)
    gains_note = ""
    if flag == "selected" and law.law.selection.governor_schedule is not None:
        gov = law.law.selection.governor_schedule
        gains_note = (f"- Governor gains: scheduled on the sensed corrected HP speed "
                      f"`N_HP / sqrt(T1 / 288.15 K)` (the tables `governor_speed`, "
                      f"`governor_kp`, `governor_ki`, {len(gov.speeds)} breakpoints "
                      f"{gov.speeds[0]:.6g}-{gov.speeds[-1]:.6g} rad/s, linear, held at the "
                      f"end values outside), times `1 / sqrt(T1 / 288.15 K)`; from "
                      f"{gov.source}.\n")
    limits_note = (", the limits (set them in the state before each step)"
                   if flag == "selected" else "")
    U = name.upper()
    low, high = setpoint_range(law)

    def bound(v):
        return "-" if not math.isfinite(v) else f"{v:.6g}"

    checks = "\n".join(
        f"| {c.name} | {c.unit} | {bound(c.low)}{' (excluded)' if c.low_open else ''} | "
        f"{bound(c.high)} | `{U}_STATUS_{c.status}` | {c.why} |" for c in input_checks(law))
    unit = "rad/s" if flag == "selected" else law.reference_unit
    what = "demand" if flag == "selected" else "command"
    state_field = "s->demand" if flag == "selected" else "s->command"
    inputs_section = f"""
## Invalid inputs: defined behaviour

Before it computes, `{name}_step` checks every input (finite and within the range below;
a NaN fails every check). When one fails, the step **computes nothing**: the state is
left as it was (no NaN or implausible value ever enters an integrator or a filter), it
returns the last valid {what} (`{state_field}`; before any valid sample the init's,
{held_command(law):.6g}) and `s->status` has the failed kind's bit. Nothing else is
decided for you: after how many invalid samples to switch to a safe command is the ECU's
fault logic (`s->status` every sample). A setpoint outside its declared range
[{low:.6g}, {high:.6g}] {unit} is clamped to it and the step runs on it
(`{U}_STATUS_SETPOINT_CLAMPED`). `s->status` is 0 when every input was valid and used as
given.

| input | unit | low | high | status bit | why |
|---|---|---|---|---|---|
{checks}
"""
    return f"""# turboctl ECU law: `{name}`

Generated by `turboctl export --loop {name}` from {source}.
The discrete controller exactly as `design.ecu_law` runs it in turboctl (see
`docs/export.md` of turboctl).

- Sample time: **{dt:g} s** ({1 / dt:g} Hz): call `{name}_step` once every sample,
  apply its command at the next sample (the ECU's one-sample computation delay is the
  caller's, as on the ECU).
- Files: `turboctl_{name}.h`, `turboctl_{name}.c` (C99; no dynamic memory; no globals
  but `static const` tables; the state is a struct you own).
- Precision: `double`; `-DTURBOCTL_FLOAT` for `float` (the typedef `turboctl_real`).
- Build: `gcc -std=c99 -O2 -c turboctl_{name}.c` (link `-lm`).
{gains_note}
## Signals

| C | signal | unit | note |
|---|---|---|---|
{table}

## Use

```c
#include "turboctl_{name}.h"
static {name}_state st;                /* one per controller instance */
{name}_init(&st);                      /* at start-up */
/* every {dt:g} s: */
{name}_measurements m = {{ ... }};     /* this sample's measurements */
turboctl_real u = {name}_step(&st, &m, setpoint);
```

## Back-to-back vectors

`vectors.csv`: {samples} samples from `{name}_init`; columns: the sample, the inputs
(setpoint, the measurements{limits_note}), then the Python law's `command` and
`{flag}`. A C build must reproduce `command` to 1e-12 relative in double (1e-5 in
float); turboctl's test `tests/test_export_c.py` does so through ctypes. The vectors are
valid inputs; the behaviour on invalid ones (above) is tested by
`tests/test_export_c_inputs.py`.
{inputs_section}"""


# ---------------------------------------------------------------- the folder
def export_files(law, samples: int = 2000, *, float_default: bool = False) -> dict:
    """Every file of an export folder as ``{name: text}`` (the marker ``export.json``
    included; :func:`validation.files.atomic_folder` writes them). ``float_default``:
    the header selects ``float`` unless the build defines ``TURBOCTL_DOUBLE``."""
    files = generate(law, float_default=float_default)
    inputs = test_vectors(law, samples)
    commands, flags = law_outputs(law, inputs)
    if not np.all(np.isfinite(commands)):
        raise DesignError("C export: the Python law gave a non-finite command on the "
                          "test vectors")
    files["vectors.csv"] = vectors_csv(law, inputs, commands, flags)
    files["README.md"] = readme(law, samples)
    name = "governor" if isinstance(law, GovernorLaw) else law.loop
    if isinstance(law, GovernorLaw):
        files["governor.selection.json"] = json.dumps(selection_to_dict(law), indent=2) + "\n"
    marker = {"format": EXPORT_FORMAT, "loop": name, "source": law.source,
              "sample_time_s": law.law.sample_time,
              "files": sorted([*files, "export.json"])}
    files["export.json"] = json.dumps(marker, indent=2) + "\n"
    return files


# ---------------------------------------------------------------- build and run (ctypes)
def compiler() -> str | None:
    """The C compiler the verification uses: ``$CC``, else gcc, else cc (None: none)."""
    import os
    import shutil

    cc = os.environ.get("CC")
    if cc:
        return shutil.which(cc)
    return shutil.which("gcc") or shutil.which("cc")


def build_library(files: dict, name: str, *, float_build: bool = False,
                  cflags=CFLAGS):
    """Compile the exported ``files`` (``{file name: text}``) into a shared library with
    ``cflags`` (default :data:`CFLAGS`: ``-std=c99 -Wall -Wextra -Werror -pedantic -O2``)
    plus ``-DTURBOCTL_FLOAT`` when ``float_build``, cached in
    :func:`plants.compiled.cache_folder` under a key of the C sources (the ``.c`` and
    ``.h`` files; not the vectors or the README), flags and compiler version (written
    under a temporary name and renamed: concurrent runs are safe).

    Returns
    -------
    pathlib.Path
        The library.

    Raises
    ------
    DesignError
        No compiler, or the code does not compile (the compiler's first message).
    """
    import hashlib
    import os
    import subprocess
    import tempfile
    from pathlib import Path

    from plants.compiled import cache_folder

    cc = compiler()
    if cc is None:
        raise DesignError("C export: no C compiler (gcc or cc, or $CC) to verify with")
    flags = [*cflags, "-fPIC", "-shared",
             "-DTURBOCTL_FLOAT" if float_build else "-DTURBOCTL_DOUBLE"]
    try:
        version = subprocess.run([cc, "--version"], capture_output=True, text=True,
                                 timeout=60).stdout.splitlines()[:1]
    except (OSError, subprocess.SubprocessError) as exc:
        raise DesignError(f"C export: the compiler {cc} does not run ({exc})") from None
    sources = sorted((k, v) for k, v in files.items() if k.endswith((".c", ".h")))
    blob = json.dumps([sources, flags, version]).encode()  # the library's inputs only
    key = hashlib.sha256(blob).hexdigest()[:20]
    folder = cache_folder() / "c_export"
    library = folder / f"turboctl_{name}{'_float' if float_build else ''}-{key}.so"
    if library.exists():
        return library
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder, prefix=".build-") as build:
        for fname, text in sources:
            Path(build, fname).write_text(text, encoding="utf-8")
        out = Path(build, "lib.so")
        proc = subprocess.run([cc, *flags, "-o", str(out), f"turboctl_{name}.c", "-lm"],
                              cwd=build, capture_output=True, text=True, timeout=600)
        if proc.returncode != 0:
            lines = proc.stderr.strip().splitlines()
            first = next((ln for ln in lines if "error" in ln), lines[0] if lines
                         else "(no message)")
            raise DesignError(f"C export: {cc} refused turboctl_{name}.c: {first}")
        os.replace(out, library)
    return library


def _ctypes_structs(law, real):
    import ctypes

    if isinstance(law, GovernorLaw):
        sel = law.law.selection
        meas = [(c_identifier(s), real) for s in sel.signal_names]
        state = ([("x", real * law.law.nstates)]
                 + [(f"{c_identifier(n)}_limit", real) for n in sel.names[1:]]
                 + [("selected", ctypes.c_int), ("primed", ctypes.c_int),
                    ("demand", real), ("status", ctypes.c_int)])
    else:
        meas = [(c_identifier(law.measurement), real)] + [
            (c_identifier(v[0]), real) for v in law.variables]
        state = [("x", real * max(law.law.nstates, 1)), ("clamped", ctypes.c_int),
                 ("command", real), ("status", ctypes.c_int)]

    class Measurements(ctypes.Structure):
        _fields_ = meas

    class State(ctypes.Structure):
        _fields_ = state

    return Measurements, State


class CLaw:
    """An exported law loaded through ctypes: ``step(setpoint, measurements, limits)``
    one sample at a time, as an ECU calls it (for tests, the closed loop and ``export
    --verify``)."""

    def __init__(self, law, library, float_build: bool = False):
        import ctypes

        self.law = law
        self.name = "governor" if isinstance(law, GovernorLaw) else law.loop
        self.real = ctypes.c_float if float_build else ctypes.c_double
        self.lib = ctypes.CDLL(str(library))
        self.Measurements, self.State = _ctypes_structs(law, self.real)
        self._step = getattr(self.lib, f"{self.name}_step")
        self._step.restype = self.real
        self._step.argtypes = [ctypes.POINTER(self.State), ctypes.POINTER(self.Measurements),
                               self.real]
        self.state = self.State()
        self.meas = self.Measurements()
        self.fields = [f[0] for f in self.Measurements._fields_]
        self.init()

    def init(self):
        getattr(self.lib, f"{self.name}_init")(self._ref(self.state))

    @staticmethod
    def _ref(obj):
        import ctypes

        return ctypes.byref(obj)

    def init_command(self, command: float, measurements) -> None:
        """``<loop>_init_command`` (position loops with an integral)."""
        for f, v in zip(self.fields, measurements):
            setattr(self.meas, f, float(v))
        fn = getattr(self.lib, f"{self.name}_init_command")
        fn.argtypes = [self._step.argtypes[0], self.real, self._step.argtypes[1]]
        fn(self._ref(self.state), float(command), self._ref(self.meas))

    def step(self, row) -> tuple[float, int]:
        """One sample of an input row (:func:`input_names` layout): ``(command, flag)``."""
        m = len(self.fields)
        for f, v in zip(self.fields, row[1:1 + m]):
            setattr(self.meas, f, float(v))
        if isinstance(self.law, GovernorLaw):
            for n, v in zip(self.law.law.selection.names[1:], row[1 + m:]):
                setattr(self.state, f"{c_identifier(n)}_limit", float(v))
        u = self._step(self._ref(self.state), self._ref(self.meas), float(row[0]))
        flag = self.state.selected if isinstance(self.law, GovernorLaw) else self.state.clamped
        return float(u), int(flag)

    @property
    def status(self) -> int:
        """The last step's status bits (:data:`STATUS_BITS`)."""
        return int(self.state.status)

    def run(self, inputs) -> tuple[np.ndarray, np.ndarray]:
        """From init, over every row: commands and flags."""
        self.init()
        out = [self.step(row) for row in np.asarray(inputs, dtype=float)]
        return np.array([o[0] for o in out]), np.array([o[1] for o in out], dtype=float)


def match_error(c_commands, py_commands, scale: float | None = None) -> float:
    """The largest difference of the C commands from the Python law's: relative,
    ``|c - py| / |py|`` (``scale`` None; a command at an exact limit, 0 A, is 0 in both),
    or ``|c - py| / scale`` (the float build is judged against the command's range: near
    0 A what counts is a float's absolute resolution, about 6e-8 A on a 1 A range)."""
    c, p = np.asarray(c_commands, float), np.asarray(py_commands, float)
    diff = np.abs(c - p)
    if scale is not None:
        return float(np.max(diff) / float(scale))
    return float(np.max(np.where(diff == 0, 0.0, diff / np.maximum(np.abs(p), 1e-300))))


def command_range(law) -> float:
    """The command's range (high - low limit) [A, or kg/s for the governor]."""
    if isinstance(law, GovernorLaw):
        lo, hi = law.law.selection.fuel_limits
    else:
        lo, hi = law.law.limits
    return float(hi - lo)


#: the match required of the C build: relative in double, of the command range in float
DOUBLE_TOLERANCE, FLOAT_TOLERANCE = 1e-12, 1e-5


def verify(law, files: dict, *, float_build: bool = False, inputs=None) -> dict:
    """Compile ``files`` (:func:`export_files`) with :data:`CFLAGS`, replay the test
    vectors (or ``inputs``) through ctypes and compare with the Python law.

    Returns
    -------
    dict
        ``error`` (:func:`match_error`: relative in double, of the command range in
        float), ``measure``, ``tolerance``, ``flag_mismatches`` (samples whose clamped
        flag or selected loop differ), ``samples``, ``met``.
    """
    name = "governor" if isinstance(law, GovernorLaw) else law.loop
    if inputs is None:
        inputs = test_vectors(law, len(files["vectors.csv"].splitlines()) - 1)
    py, flags = law_outputs(law, inputs)
    clib = CLaw(law, build_library(files, name, float_build=float_build), float_build)
    cu, cf = clib.run(inputs)
    if float_build:
        err, measure, tol = match_error(cu, py, command_range(law)), "error / range", \
            FLOAT_TOLERANCE
    else:
        err, measure, tol = match_error(cu, py), "relative error", DOUBLE_TOLERANCE
    mismatches = int(np.sum(cf != flags))
    return {"error": err, "measure": measure, "tolerance": tol,
            "flag_mismatches": mismatches, "samples": int(len(py)),
            "met": bool(err <= tol and (float_build or mismatches == 0))}
