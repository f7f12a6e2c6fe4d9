"""turboctl compare --plant P --data FILE...: a plant against measured records."""

from __future__ import annotations

from ..common import (
    add_data_arguments,
    load_plant,
    marked,
    output_file,
    print_fits,
    save_figures,
    write_json,
)

# Heavy imports (linearize, design, validation's studies, python-control, scipy,
# matplotlib) stay inside the functions that use them: `turboctl --help` loads every
# command module, and they would add about a second to it.


def register(sub):
    p = sub.add_parser("compare", help="compare a plant with measured records",
                       description="Replay each record's measured inputs through the "
                       "nonlinear plant from an operating point trimmed at its first "
                       "sample; print NRMSE, the percentage deviation (max |sim - meas| / "
                       "measured travel), transient speed and settling time per output, "
                       "and the repeatability of repeated records. Data format: "
                       "docs/measured-data.md.")
    add_data_arguments(p)
    p.add_argument("--json", metavar="FILE", type=output_file,
                   help="write the metrics as JSON")
    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def run(args):
    from validation.compare import compare_data

    plant = load_plant(args.plant, args.set, args.params)
    result = compare_data(plant, args.data, args.output, mode=args.initial,
                          ignore=args.ignore)
    print_fits(result)
    if args.json:
        write_json(args.json, marked(result.as_dict(), args))
    if args.plot:
        save_figures(result.figures(), args.plot)
    return 0


