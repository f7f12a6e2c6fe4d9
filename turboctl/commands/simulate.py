"""turboctl simulate --plant P --input name=value ...: open-loop simulation."""

from __future__ import annotations

from plants.errors import SignalError
from plants.limits import check_samples
from plants.units import format_value, from_si

from ..common import (
    add_range_option,
    load_plant,
    out_of_range,
    output_file,
    parse_assignments,
    plot_file,
    print_table,
    response_csv,
    save_figure,
    signal_value,
    write_csv,
)

# Heavy imports (numpy, linearize, design, validation's studies, python-control, scipy,
# matplotlib) stay inside the functions that use them: `turboctl --help` loads every
# command module, and must load none of them (tests/test_startup.py).


def register(sub):
    p = sub.add_parser("simulate", help="simulate a plant open loop",
                       description="Simulate a plant from its nominal initial state with "
                       "the given inputs held from t = 0 (a step from nominal). Prints "
                       "the final value of every output (of the --output ones when given), "
                       "in display units.")
    p.add_argument("--plant", required=True, help="plant name (igv, pts, fcu, ...)")
    p.add_argument("--input", action="append", metavar="NAME=VALUE",
                   help="input value from t=0, e.g. current=0.1 or 'supply_pressure=15 bar'")
    p.add_argument("--duration", type=float, default=0.5, help="simulated time [s]")
    p.add_argument("--samples", type=int, default=1001, help="output samples")
    p.add_argument("--params", metavar="FILE",
                   help="TOML file of parameter overrides (default: the shipped set, "
                   "plants/data)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a parameter (repeatable; default: none)")
    p.add_argument("--csv", metavar="FILE", type=output_file,
                   help="write the run over time to CSV, display units in the headers: "
                   "time, inputs, states and outputs, or with --output time, inputs and "
                   "those outputs")
    p.add_argument("--plot", metavar="FILE", type=plot_file,
                   help="write a figure of the chosen outputs (.png, .pdf or .svg)")
    p.add_argument("--output", action="append", metavar="NAME",
                   help="output to print, write and plot (repeatable; default: every "
                   "output printed and written, the first three plotted)")
    add_range_option(p)
    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def run(args):
    import numpy as np

    plant = load_plant(args.plant, args.set, args.params)
    if not 0 < args.duration < 1e6 or args.samples < 2:
        raise SignalError("--duration must be > 0 s and finite (below 1e6 s), --samples >= 2")
    check_samples(args.samples, plant.nstates + plant.ninputs + plant.noutputs,
                  f"--samples {args.samples} ({plant.name})")
    given = parse_assignments(args.input, "--input")
    for k in given:
        plant.input_index(k)
    inputs = {k: signal_value(plant, k, v) for k, v in given.items()}
    t = np.linspace(0.0, args.duration, args.samples)
    names = args.output or plant.output_names[:3]
    for n in names:
        plant.output_index(n)
    response = plant.simulate(t, inputs=inputs)
    if args.csv:
        marks = "".join(f"# out_of_range: {m}\n" for m in out_of_range(args))
        write_csv(args.csv, marks + response_csv(plant, response, args.output))
    if args.plot:
        _plot(plant, response, names, args.plot)
    rows = []
    for k, sig in enumerate(plant.outputs):
        if args.output and sig.name not in args.output:
            continue
        rows.append({"output": sig.name,
                     "final": format_value(from_si(response.outputs[k, -1], sig.unit,
                                                   sig.display_unit)),
                     "unit": sig.display_unit})
    print_table(rows, ["output", "final", "unit"])
    return 0


def _plot(plant, response, names, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(names), 1, sharex=True, figsize=(7, 2.2 * len(names) + 0.5),
                             squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        sig = plant.signal(name)
        k = plant.output_index(name)
        ax.plot(response.time, [from_si(v, sig.unit, sig.display_unit)
                                for v in response.outputs[k]])
        ax.set_ylabel(f"{name} [{sig.display_unit}]")
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{plant.name}: open-loop simulation")
    fig.tight_layout()
    save_figure(fig, path)
