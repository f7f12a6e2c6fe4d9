"""turboctl validate --loop LOOP: the designed controller in the sampled loop on the
nonlinear plant, with the linear prediction beside it (validation.loop_run)."""

from __future__ import annotations

import sys

from design.registry import loop_definitions

from ..common import (
    add_allow_fail_option,
    dump_json,
    output_file,
    parse_assignments,
    plot_file,
    print_table,
    save_figure,
    write_csv,
)

# Heavy imports (validation, design's tuning, python-control, matplotlib) stay inside
# run(): `turboctl --help` loads every command module.

#: longest run accepted [s] (the governor: about a second of CPU per simulated second)
MAX_DURATION = 60.0


def register(sub):
    loops = loop_definitions()
    points = "; ".join(f"{d.name} {d.point_help}" for d in loops if d.point_help)
    p = sub.add_parser(
        "validate", help="run a designed loop on its nonlinear plant (sampled ECU) against "
        "the linear prediction",
        description="Trim the loop's nonlinear plant at the operating point and run the "
        "designed controller there as the ECU runs it (1 kHz, one-sample delay, ZOH, LVDT "
        "filter, current limits, anti-windup), beside the linear prediction of the same "
        "design (the discrete closed loop); print the metrics of both and the spec checks "
        "(the design's spec table and the specs the nonlinear response shows). The "
        "controller: the shipped design (design/data), the shipped gain schedule's at "
        "another --at point, or --design FILE (a saved 'design --json'); the governor, "
        "which ships none, is tuned at the point. Exit 1 when a spec fails, unless "
        "--allow-fail. Example: turboctl validate --loop igv --at 'supply_pressure=15 bar' "
        "--step '1 mm' --plot igv.png")
    p.add_argument("--loop", required=True, choices=[d.name for d in loops],
                   help="which loop")
    p.add_argument("--at", action="append", metavar="NAME=VALUE",
                   help=f"operating point (default: the design's): {points}")
    p.add_argument("--design", metavar="FILE",
                   help="the design to run: a 'design --json' file of this loop (default: "
                   "the shipped design)")
    case = p.add_mutually_exclusive_group()
    case.add_argument("--step", metavar="VALUE",
                      help="reference step in the controlled output's unit, e.g. '0.5 mm', "
                      "'50 rpm', or '%%' of the travel (position loops) or of the speed "
                      "(governor) (default: the loop's small step: 1 %% of the travel; "
                      "governor 1 %% of the PT speed)")
    case.add_argument("--disturbance", metavar="NAME=VALUE",
                      help="instead of a step: a plant input stepping to VALUE at t = 0, "
                      "e.g. 'load_force=500 N', 'supply_pressure=15 bar', "
                      "'load_torque=3000 N*m' (governor)")
    p.add_argument("--duration", metavar="S",
                   help="run length [s] (default: the loop's small-step run, EHSA 0.4 s, "
                   "FCU 0.1 s; governor 8 s)")
    p.add_argument("--plot", metavar="FILE", type=plot_file,
                   help="write the nonlinear and linear responses (.png, .pdf or .svg)")
    p.add_argument("--csv", metavar="FILE", type=output_file,
                   help="write the responses as CSV (display units in the headers)")
    p.add_argument("--json", action="store_true",
                   help="print the run as JSON (metrics, checks, responses; SI)")
    add_allow_fail_option(p, "a spec fails")
    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def _percent(text: str) -> float | None:
    import re

    m = re.fullmatch(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*%\s*", text)
    return None if m is None else float(m.group(1)) / 100.0


def _step_value(definition, text: str, base: float) -> float:
    """``--step`` in SI: a quantity in the output's unit or a percentage of ``base``."""
    from plants.errors import SignalError
    from plants.units import parse_typed_value

    fraction = _percent(text)
    if fraction is not None:
        value = fraction * base
    else:
        try:
            value = parse_typed_value(text, definition.output_unit,
                                      definition.output_display[0])
        except ValueError as exc:
            raise SignalError(f"--step {text[:60]}: {exc}") from None
    import math

    if not math.isfinite(value) or value == 0.0:
        raise SignalError(f"--step {text[:60]}: give a finite step other than zero")
    return value


def _duration(text: str | None) -> float | None:
    from plants.errors import SignalError
    from plants.units import parse_typed_value

    if text is None:
        return None
    try:
        value = parse_typed_value(text, "s", "s")
    except ValueError as exc:
        raise SignalError(f"--duration {text[:60]}: {exc}") from None
    if not 0.0 < value <= MAX_DURATION:
        raise SignalError(f"--duration {text[:60]}: must lie in (0, {MAX_DURATION:g}] s")
    return value


def run(args):
    from design.artifacts import load_artifact
    from design.plant_loops import parse_point
    from design.registry import loop_definition
    from plants.errors import SignalError

    from ..common import signal_value

    definition = loop_definition(args.loop)
    # every input is read and checked before the trim and the run
    point = parse_point(args.loop, parse_assignments(args.at, "--at")) or None
    duration = _duration(args.duration)
    design = load_artifact(args.design, "design", args.loop) if args.design else None
    if args.loop == "governor":
        from validation.loop_run import check_governor_point

        check_governor_point(point, design)  # before the tuning and the trims
    plant = definition.load_plant()
    if point is not None:
        definition.check_point(point, plant)
    disturbance = None
    if args.disturbance:
        items = parse_assignments([args.disturbance], "--disturbance")
        if len(items) != 1:
            raise SignalError("--disturbance: give one NAME=VALUE")
        (name, text), = items.items()
        if name not in plant.input_names:
            raise SignalError(f"--disturbance {name}: not an input of plant "
                              f"{plant.name!r} (inputs: {', '.join(plant.input_names)})")
        if name == definition.actuator:
            raise SignalError(f"--disturbance {name}: the ECU drives it in this loop; "
                              f"step another input (e.g. {definition.disturbance})")
        disturbance = (name, signal_value(plant, name, text))
    step = None
    if args.step:
        base = (definition.travel(plant) if definition.travel_parameter else
                float(plant.nominal_state()[plant.state_index(definition.output)]))
        step = _step_value(definition, args.step, base)

    from validation.loop_run import run_loop

    result = run_loop(args.loop, point=point, design=design, step=step,
                      disturbance=disturbance, duration=duration)
    code = 0 if (result.passed or args.allow_fail) else 1
    if args.csv:
        write_csv(args.csv, _csv_text(result, definition))
    if args.plot:
        save_figure(_figure(result, definition), args.plot)
    verdict = _verdict(result)
    if args.json:
        print(dump_json(result.to_dict()))
        print(verdict, file=sys.stderr)
        return code
    _print(result, definition)
    print(verdict)
    return code


def _display(definition):
    """The controlled output's display unit and its SI -> display factor."""
    unit, factor = definition.output_display
    return unit, float(factor)


def _case_text(r, definition) -> str:
    unit, factor = _display(definition)
    if r.case == "step":
        return f"reference step {r.size * factor:+.4g} {unit}"
    from plants.units import from_si

    plant = definition.load_plant()
    sig = plant.signal(r.signal)
    new = from_si(r.size, sig.unit, sig.display_unit) if sig.unit != sig.display_unit \
        else r.size
    return (f"disturbance: {r.signal} steps by {new:+.4g} {sig.display_unit} at t = 0"
            + ("" if r.linear is not None else
               f" (no linear prediction: the linear loop's disturbance input is "
               f"{definition.disturbance})"))


def _print(r, definition) -> None:
    from design.plant_loops import describe_point

    unit, factor = _display(definition)
    print(f"validate {r.loop}: {r.source}; controller {r.design.controller.describe()}")
    print("operating point: " + describe_point(r.design.loop))
    print(f"case: {_case_text(r, definition)}, {r.time[-1]:.4g} s, sampled ECU "
          f"{1 / r.design.loop.ecu.sample_time:g} Hz on the nonlinear plant, beside the "
          f"linear prediction")
    lin, nl = r.metrics["linear"] or {}, r.metrics["nonlinear"]
    if r.case == "step":
        rows = [("rise time (10-90 %)", "rise_time_s", 1e3, "ms"),
                ("settling time (2 % band)", "settling_time_s", 1e3, "ms"),
                ("overshoot", "overshoot_pct", 1.0, "%"),
                ("steady-state error", "steady_state_error_pct", 1.0, "% of step")]
        if r.loop == "governor":
            rows[0:2] = [(n, k, 1.0, "s") for n, k, _f, _u in rows[0:2]]
    else:
        rows = [("peak deviation", "peak_deviation", factor, unit),
                ("final deviation", "final_deviation", factor, unit),
                (f"deviation {nl['load_time_s']:g} s after the step",
                 "deviation_at_load_time", factor, unit)]
    print()
    print_table([{"metric": name, "linear": _num(lin.get(key), f),
                  "nonlinear": _num(nl.get(key), f), "unit": u}
                 for name, key, f, u in rows], ["metric", "linear", "nonlinear", "unit"])
    print()
    print_table([{"check": c.name, "value": _num(c.value), "limit": _num(c.limit),
                  "unit": c.unit, "verdict": "met" if c.passed else "MISSED"}
                 for c in r.checks], ["check", "value", "limit", "unit", "verdict"])


def _verdict(r) -> str:
    if r.passed:
        return "verdict: all specs met"
    return "verdict: MISSED " + "; ".join(
        f"{c.name} (limit {_num(c.limit)} {c.unit}, achieved {_num(c.value)})"
        for c in r.failed)


def _num(v, factor: float = 1.0) -> str:
    import math

    if v is None:
        return "-"
    if isinstance(v, bool):
        return str(int(v))
    if isinstance(v, (int, float)):
        v = float(v) * factor
        return f"{v:.4g}" if math.isfinite(v) else ("inf" if v > 0 else "-inf")
    return str(v)


def _csv_text(r, definition) -> str:
    """time [s], reference, nonlinear and linear output in the output's display unit,
    the applied actuator signal in its unit."""
    import csv
    import io

    unit, factor = _display(definition)
    buf = io.StringIO()
    w = csv.writer(buf)
    cols = [("time [s]", r.time, 1.0), (f"reference [{unit}]", r.reference, factor),
            (f"{r.output}_nonlinear [{unit}]", r.nonlinear, factor)]
    if r.linear is not None:
        cols.append((f"{r.output}_linear [{unit}]", r.linear, factor))
    cols.append((f"{r.actuator} [{r.actuator_unit}]", r.actuator_values, 1.0))
    w.writerow([c[0] for c in cols])
    for k in range(r.time.size):
        w.writerow([f"{c[1][k] * c[2]:.10g}" for c in cols])
    return buf.getvalue()


def _figure(r, definition):
    import matplotlib
    import numpy as np

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    unit, factor = _display(definition)
    t_unit, t_factor = ("s", 1.0) if r.time[-1] > 2.0 else ("ms", 1e3)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True,
                                 gridspec_kw={"height_ratios": [2, 1]})
    t = r.time * t_factor
    a1.plot(t, r.reference * factor, ":", color="0.4", label="reference")
    a1.plot(t, r.nonlinear * factor, "-", color="C0", lw=1.8, label="nonlinear plant")
    if r.linear is not None:
        # dashed over solid, and the largest difference said, so that coinciding curves
        # read as agreement rather than as a missing line
        gap = float(np.max(np.abs(r.nonlinear - r.linear)))
        said = (f"{100 * gap / abs(r.size):.2g} % of the step" if r.case == "step" else
                f"{gap * factor:.3g} {unit}")
        a1.plot(t, r.linear * factor, "--", color="C1", lw=1.4,
                label=f"linear prediction (largest difference {said})")
    a1.set_ylabel(f"{r.output} [{unit}]")
    a1.set_title(f"{r.loop.upper()}: {_case_text(r, definition)}")
    a1.grid(True, alpha=0.3)
    a1.legend()
    a2.plot(t, r.actuator_values, color="C2")
    a2.set_ylabel(f"{r.actuator} [{r.actuator_unit}]")
    a2.set_xlabel(f"time [{t_unit}]")
    a2.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig
