"""turboctl transient --manoeuvre accel --day hot: one engine transient on the coupled
plant under the sampled ECU (validation.engine_transients), with its checks."""

from __future__ import annotations

import csv
import io
import math
import sys

from ..common import (
    add_allow_fail_option,
    output_file,
    plot_file,
    print_table,
    save_figure,
    write_csv,
    write_json,
)

# Heavy imports (validation, design, casadi, matplotlib) stay inside run(): `turboctl
# --help` loads every command module.

#: the manoeuvres and days (validation.engine_transients.MANOEUVRES / DAYS), spelled
#: here so that argparse refuses others before anything is imported
MANOEUVRES = ("accel", "decel", "dump", "accept")
DAYS = ("cold", "isa", "hot", "isa_3000m")
#: longest run accepted [s] (a second of run is about a second of CPU)
MAX_DURATION = 60.0


def register(sub):
    p = sub.add_parser(
        "transient", help="an engine transient on the coupled plant under the sampled ECU",
        description="One manoeuvre on the coupled turboshaft (engine + FCU + IGV/PTS EHSAs) "
        "with the sampled ECU running the designed FCU, IGV and PTS position loops and the "
        "governor/limiter selection, from the closed loop's trimmed steady state at the "
        "ambient day: accel (idle -> maximum), decel (maximum -> idle), dump (full load "
        "dump at maximum), accept (load 50 -> 100 %). Prints the metrics and the checks; "
        "exit 1 when a check fails (0 with --allow-fail). Example: turboctl transient "
        "--manoeuvre dump --day hot --plot dump.png")
    p.add_argument("--manoeuvre", required=True, choices=MANOEUVRES)
    p.add_argument("--day", required=True, choices=DAYS,
                   help="ambient: cold -30 C, isa +15 C, hot +50 C at sea level; isa_3000m")
    p.add_argument("--duration", metavar="S", help="run length [s] (default per "
                   "manoeuvre: accel 12, decel 10, dump 8, accept 10)")
    p.add_argument("--integrator", default="rodas3",
                   help="between ECU samples: rodas3 (fixed-step, compiled and cached: the "
                   "fast path, default) or CVODES (error-controlled, the reference)")
    p.add_argument("--json", metavar="FILE", type=output_file,
                   help="write the metrics and checks as JSON")
    p.add_argument("--csv", metavar="FILE", type=output_file,
                   help="write the run (10 ms samples) as CSV")
    p.add_argument("--plot", metavar="FILE", type=plot_file,
                   help="write a figure (.png, .pdf or .svg)")
    add_allow_fail_option(p, "a check fails")
    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def _duration(text):
    from plants.errors import ParameterError

    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        raise ParameterError(f"--duration {text[:40]!r}: not a number (seconds)") from None
    if not (math.isfinite(value) and 0.01 <= value <= MAX_DURATION):
        raise ParameterError(f"--duration {text[:40]!r}: must be between 0.01 and "
                             f"{MAX_DURATION:g} s")
    return value


def run(args):
    duration = _duration(args.duration)  # refused before anything is computed
    from plants.errors import ParameterError
    from plants.integration import INTERVAL_METHODS

    if args.integrator not in INTERVAL_METHODS:
        raise ParameterError(f"--integrator {args.integrator[:40]!r}: use "
                             f"{' or '.join(INTERVAL_METHODS)}")
    from validation.engine_transients import DAYS as DAY_MAP
    from validation.engine_transients import coupled_engine_ecu, manoeuvre_section, transient_rows

    day = DAY_MAP[args.day]
    print(f"transient {args.manoeuvre} at {day.label()}: building the coupled loop ...",
          file=sys.stderr)
    model = coupled_engine_ecu()
    sec = manoeuvre_section(model, args.manoeuvre, [day], duration=duration,
                            method=args.integrator)
    res = sec.result[0]
    print(sec.title)
    row = transient_rows([res])[0]
    rows = [{"metric": k, "value": (f"{v:.5g}" if isinstance(v, float) else str(v))}
            for k, v in row.items() if v is not None and v != ""]
    print_table(rows, ["metric", "value"])
    for c in res["checks"]:
        value = "none" if c.value is None else f"{c.value:.5g}"
        limit = "" if c.limit is None else f" {c.relation} {c.limit}"
        print(f"{'pass' if c.passed else 'FAIL'}  {c.name}: {value} {c.unit}{limit} "
              f"{c.detail}".rstrip())
    passed = all(c.passed for c in res["checks"])
    if args.json:
        write_json(args.json, {"format": "turboctl-transient/1", "manoeuvre":
                               args.manoeuvre, "day": args.day, "passed": passed,
                               "metrics": res["metrics"], "error": res["error"],
                               "checks": [c.as_dict() for c in res["checks"]]})
    if args.csv and sec.curves:
        curve = sec.curves[0]
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow([curve.x_label, *curve.columns])
        cols = list(curve.columns.values())
        for k in range(len(curve.x)):
            w.writerow([f"{curve.x[k]:.10g}", *(f"{c[k]:.10g}" for c in cols)])
        write_csv(args.csv, buf.getvalue())
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(8, 11))
        sec.full_figure(fig)
        fig.tight_layout()
        save_figure(fig, args.plot)
    return 0 if (passed or args.allow_fail) else 1
