"""turboctl step --plant P --input I [--output Y ...] [--nonlinear] [--out FILE]."""

from __future__ import annotations

import math

from plants.errors import SignalError
from plants.units import format_value, from_si

from ..common import (
    add_point_arguments,
    load_plant,
    operating_point,
    plot_file,
    print_table,
    save_figure,
    values,
)

# Heavy imports (linearize, design, validation's studies, python-control, scipy,
# matplotlib) stay inside the functions that use them: `turboctl --help` loads every
# command module, and they would add about a second to it.


def register(sub):
    p = sub.add_parser(
        "step", help="step response of a linearized plant (optionally with the nonlinear one)",
        description="Step one input of the exact linearization at an operating point (as "
        "for 'turboctl linearize') by --amplitude (default 1 % of max(|value|, scale)). "
        "--nonlinear also simulates the nonlinear plant from the same point and prints the "
        "normalised difference per output.")
    add_point_arguments(p)
    p.add_argument("--input", required=True, metavar="NAME", help="input to step")
    p.add_argument("--output", action="append", metavar="NAME",
                   help="output to show (repeatable; default the first two)")
    p.add_argument("--amplitude", metavar="VALUE",
                   help="step size (with unit unless SI; default: 1 %% of "
                   "max(|value|, scale))")
    p.add_argument("--duration", type=float, default=0.1, help="time span [s]")
    p.add_argument("--nonlinear", action="store_true", help="overlay the nonlinear response")
    p.add_argument("--out", metavar="FILE", type=plot_file,
                   help="write a figure (.png, .pdf or .svg)")
    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def run(args):
    from linearize.verification import step_comparison

    if not (args.duration > 0 and math.isfinite(args.duration)) or args.duration >= 1e6:
        raise SignalError(f"--duration {args.duration}: must be a finite number of seconds "
                          f"above 0 (below 1e6 s)")
    plant = load_plant(args.plant, args.set, args.params)
    plant.input_index(args.input)
    names = args.output or plant.output_names[:2]
    for n in names:
        plant.output_index(n)
    amp = (values(plant, [f"{args.input}={args.amplitude}"], "--amplitude",
                  check=False)[args.input]
           if args.amplitude else None)
    op = operating_point(plant, args)
    cmp = step_comparison(plant, op, args.input, amp, duration=args.duration, outputs=names)
    if args.out:
        _plot(plant, args, cmp)
    rows = []
    errors = cmp.errors() if args.nonlinear else {}
    for k, n in enumerate(names):
        sig = plant.signal(n)
        row = {"output": n, "final (linear)": format_value(_delta(float(cmp.linear[k, -1]),
                                                                  sig), 4),
               "unit": sig.display_unit}
        if args.nonlinear:
            row["final (nonlinear)"] = format_value(_delta(float(cmp.nonlinear[k, -1]), sig), 4)
            row["normalised error"] = f"{errors[n]:.3g}"
        rows.append(row)
    print(f"step of {args.input} by {format_value(cmp.amplitude, 4)} "
          f"{plant.signal(args.input).unit} (responses relative to the operating point)")
    print_table(rows, list(rows[0]))
    return 0


def _delta(value, sig):
    """A difference in display units (offsets such as degC cancel)."""
    return from_si(value, sig.unit, sig.display_unit) - from_si(0.0, sig.unit, sig.display_unit)


def _plot(plant, args, cmp):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(cmp.output_names)
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(7, 2.2 * n + 0.6), squeeze=False)
    for k, (ax, name) in enumerate(zip(axes[:, 0], cmp.output_names)):
        sig = plant.signal(name)
        ax.plot(cmp.time, [_delta(v, sig) for v in cmp.linear[k]], label="linear (exact)")
        if args.nonlinear:
            ax.plot(cmp.time, [_delta(v, sig) for v in cmp.nonlinear[k]], "--",
                    label="nonlinear")
        ax.set_ylabel(f"d {name} [{sig.display_unit}]")
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend()
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{plant.name}: step of {args.input}")
    fig.tight_layout()
    save_figure(fig, args.out, "--out")
