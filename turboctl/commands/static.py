"""turboctl static --plant P --input current=0:0.8:41: a steady-state characteristic."""

from __future__ import annotations

import csv
import io
import sys
from typing import TYPE_CHECKING

from plants.errors import SignalError
from plants.limits import MAX_SWEEP_POINTS, check_count
from plants.units import format_value, from_si, parse_count

from ..common import (
    add_allow_fail_option,
    add_ambient_arguments,
    add_plant_arguments,
    ambient_from_args,
    dump_json,
    load_plant,
    output_file,
    plot_file,
    print_table,
    save_figure,
    signal_value,
    values,
    with_ambient,
    write_csv,
)

if TYPE_CHECKING:
    import numpy as np

# Heavy imports (numpy, linearize, design, validation's studies, python-control, scipy,
# matplotlib) stay inside the functions that use them: `turboctl --help` loads every
# command module, and must load none of them (tests/test_startup.py).


def register(sub):
    p = sub.add_parser(
        "static", help="steady-state characteristic over one input",
        description="Steady outputs over a sweep of one input. A plant with held states "
        "(an EHSA piston) holds them and drops their equations, so the EHSA's "
        "characteristic is piston velocity against current at mid-stroke (seed Figs "
        "16-17). Example: turboctl static --plant igv --input current=0:0.8:41 "
        "--output piston_velocity --plot v.png")
    add_plant_arguments(p)
    p.add_argument("--input", metavar="NAME=START:STOP:COUNT",
                   help="input to sweep, e.g. current=0:0.8:41 or "
                   "'supply_pressure=15 bar:37 bar:12'")
    p.add_argument("--study", metavar="NAME",
                   help="a named steady-state study instead of a sweep (engine: fig2, fig3, "
                   "operating-line, corrected-governor; operating-line is the default for "
                   "--plant engine without --input). With "
                   "an ambient option, operating-line runs from ground idle to the maximum "
                   "at that day (--day all: the four envelope days) in corrected "
                   "parameters, its collapse onto the ISA line checked; corrected-governor: "
                   "the governor scheduled on corrected HP speed checked at each day "
                   "(default all four)")
    p.add_argument("--output", action="append", metavar="NAME",
                   help="output to report (repeatable; default the first three)")
    p.add_argument("--fix", action="append", metavar="NAME=VALUE",
                   help="hold another state or input at a value")
    p.add_argument("--no-hold", action="store_true",
                   help="do not hold the plant's held states")
    p.add_argument("--plot", metavar="FILE", type=plot_file,
                   help="write a figure (.png, .pdf or .svg)")
    p.add_argument("--csv", metavar="FILE", type=output_file,
                   help="write the table to CSV (display units)")
    p.add_argument("--json", action="store_true",
                   help="a study: print its table, checks and ambient as JSON")
    add_allow_fail_option(p, "a check fails (a study)")
    add_ambient_arguments(p, all_days=True)
    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def sweep(plant, text: str) -> tuple[str, np.ndarray]:
    import numpy as np

    if "=" not in text:
        raise SignalError(f"--input {text!r}: expected NAME=START:STOP:COUNT")
    name, rng = (s.strip() for s in text.split("=", 1))
    parts = rng.split(":")
    if len(parts) != 3:
        raise SignalError(f"--input {text!r}: expected NAME=START:STOP:COUNT")
    plant.input_index(name)
    try:
        count = parse_count(parts[2])
    except ValueError as exc:
        raise SignalError(f"--input {text[:80]!r}: COUNT: {exc}") from None
    check_count(count, MAX_SWEEP_POINTS, f"--input {name}: COUNT (points of the sweep)")
    start, stop = (signal_value(plant, name, v.strip()) for v in parts[:2])
    return name, np.linspace(start, stop, count)


def run(args):
    from linearize import static_characteristic

    plant = load_plant(args.plant, args.set, args.params)
    if args.study or (args.input is None and args.plant == "engine"):
        return run_study(plant, args.study or "operating-line", args)
    if args.input is None:
        raise SignalError("static: give --input NAME=START:STOP:COUNT (or --study NAME)")
    name, vals = sweep(plant, args.input)
    outputs = args.output or plant.output_names[:3]
    for n in outputs:
        plant.output_index(n)
    hold = False if args.no_hold else None
    sc = static_characteristic(plant, name, vals, outputs, hold=hold,
                               fix=with_ambient(plant, args, values(plant, args.fix, "--fix"),
                                                "--fix"))
    sig_in = plant.signal(name)
    columns = [(f"{name} [{sig_in.display_unit}]",
                [from_si(v, sig_in.unit, sig_in.display_unit) for v in sc.values])]
    for n in outputs:
        sig = plant.signal(n)
        columns.append((f"{n} [{sig.display_unit}]",
                        [from_si(v, sig.unit, sig.display_unit) for v in sc.output(n)]))
    if sc.held:
        parts = []
        for k, v in sc.held.items():
            sig = plant.signal(k)
            parts.append(f"{k} = {format_value(from_si(v, sig.unit, sig.display_unit), 4)} "
                         f"{sig.display_unit}")
        print(f"held: {', '.join(parts)}")
    heads = [c[0] for c in columns]
    rows = [{h: format_value(c[1][i], 6) for h, c in zip(heads, columns)}
            for i in range(len(vals))]
    print_table(rows, heads)
    if args.csv:
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(heads)
        for i in range(len(vals)):
            w.writerow([f"{c[1][i]:.10g}" for c in columns])
        write_csv(args.csv, buf.getvalue())
    if args.plot:
        _plot(plant, name, columns, args.plot, sc.held)
    return 0


def _plot(plant, name, columns, path, held):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(columns) - 1
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(7, 2.4 * n + 0.6), squeeze=False)
    for ax, (label, ys) in zip(axes[:, 0], columns[1:]):
        ax.plot(columns[0][1], ys, ".-")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel(columns[0][0])
    title = f"{plant.name}: steady-state characteristic"
    if held:
        title += " (held: " + ", ".join(held) + ")"
    fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path)


def run_study(plant, key: str, args) -> int:
    """Print (and plot, and write) one named study of :mod:`validation.engine_studies`;
    exit 1 when one of its checks fails (a failed trim included), unless --allow-fail."""
    from plants.atmosphere import ENVELOPE_DAYS
    from validation.engine_studies import AMBIENT_STUDIES, STUDIES

    if plant.name != "engine":
        raise SignalError(f"static --study: studies exist for the engine, not {plant.name!r}")
    known = list(dict.fromkeys([*STUDIES, *AMBIENT_STUDIES]))
    if key not in known:
        raise SignalError(f"static --study {key!r}: known studies {', '.join(known)}")
    amb = ambient_from_args(args)
    if amb is not None and key not in AMBIENT_STUDIES:
        raise SignalError(f"static --study {key}: the ambient options apply to the "
                          f"{' and '.join(AMBIENT_STUDIES)} studies (Figs 2-3 are the "
                          f"seed's ISA day)")
    if key not in STUDIES:  # every envelope day unless told
        amb = tuple(ENVELOPE_DAYS) if amb is None else amb
    if amb is None:
        study = STUDIES[key](plant)
    else:
        study = AMBIENT_STUDIES[key](plant, amb if isinstance(amb, tuple) else (amb,))
    if args.json:
        print(dump_json({"study": study.key, "title": study.title,
                         "ambient": [{"day": d.name, "altitude_m": d.altitude,
                                      "isa_offset_K": d.offset, "pressure_Pa": d.pressure,
                                      "temperature_K": d.temperature}
                                     for d in getattr(study, "days", ())] or None,
                         "table": study.table,
                         "checks": [c.as_dict() for c in study.checks]}))
    else:
        _print_study(study)
    if args.csv:
        heads = list(dict.fromkeys(h for r in study.table for h in r))
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(heads)
        for r in study.table:
            w.writerow(["" if r.get(h) is None else r.get(h) for h in heads])
        write_csv(args.csv, buf.getvalue())
    if args.plot:
        save_figure(study.figure(), args.plot)
    failed = [c for c in study.checks if not c.passed]
    if failed:
        print(f"verdict: {len(failed)} check(s) FAILED: {failed[0].name}"
              + (f" ({failed[0].detail})" if failed[0].detail else ""), file=sys.stderr)
    return 1 if failed and not args.allow_fail else 0


def _print_study(study) -> None:
    print(study.title)
    heads = list(dict.fromkeys(h for r in study.table for h in r))
    print_table([{h: (format_value(r[h], 5) if isinstance(r.get(h), float) else
                      r.get(h, "")) for h in heads} for r in study.table], heads)
    for check in study.checks:
        print(check_line(check))


def check_line(check) -> str:
    """``pass  name: value unit (limit <= L unit) detail``; a check with no value (a
    yes/no check) shows none, a limit only where it has one."""
    def num(v):
        return format_value(float(v), 5) if isinstance(v, (int, float)) and \
            not isinstance(v, bool) else str(v)

    unit = f" {check.unit}" if check.unit and check.unit != "-" else ""
    text = f"{'pass' if check.passed else 'FAIL'}  {check.name}"
    if check.value is not None:
        text += f": {num(check.value)}{unit}"
    if check.limit is not None and check.relation:
        text += f" (limit {check.relation} {num(check.limit)}{unit})"
    if check.detail:
        text += f"; {check.detail}"
    return text
