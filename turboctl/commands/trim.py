"""turboctl trim --plant P --fix name=value ... --free name ...: an operating point."""

from __future__ import annotations

from plants.errors import SignalError
from plants.units import format_value, from_si

from ..common import (
    add_ambient_arguments,
    add_initial_option,
    add_plant_arguments,
    ambient_json,
    dump_json,
    initial_point,
    load_plant,
    marks,
    parse_assignments,
    point_json,
    print_table,
    signal_value,
    values,
    with_ambient,
)

# Heavy imports (linearize, design, validation's studies, python-control, scipy,
# matplotlib) stay inside the functions that use them: `turboctl --help` loads every
# command module, and they would add about a second to it.


def register(sub):
    p = sub.add_parser(
        "trim", help="find a steady operating point",
        description="Solve for a steady operating point: every state steady and free, every "
        "input at nominal, except as given. --fix holds a state or input at a value, or "
        "constrains an output (one more equation); --free lets an input be solved for. "
        "Example (EHSA null current at mid-stroke, 15 bar): turboctl trim --plant igv "
        "--fix 'piston_position=30 mm' --fix 'supply_pressure=15 bar' --free current")
    add_plant_arguments(p)
    p.add_argument("--fix", action="append", metavar="NAME=VALUE",
                   help="hold a state/input at, or constrain an output to, a value "
                   "(unit required unless the display unit is SI)")
    p.add_argument("--free", action="append", metavar="NAME",
                   help="input to solve for (default: as many as are fixed, the "
                   "best-conditioned choice)")
    p.add_argument("--bound", action="append", metavar="NAME=LOW:HIGH",
                   help="bounds of a free variable, e.g. current=0:0.8 (either side may "
                   "be empty)")
    p.add_argument("--hold", action="store_true",
                   help="hold the plant's held states (e.g. an EHSA piston) and drop their "
                   "equations")
    add_initial_option(p)
    add_ambient_arguments(p)
    p.add_argument("--json", action="store_true", help="print JSON (SI values)")
    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def bounds(plant, items) -> dict:
    out = {}
    for k, v in parse_assignments(items, "--bound").items():
        if ":" not in v:
            raise SignalError(f"--bound {k}={v}: expected LOW:HIGH")
        lo, hi = v.split(":", 1)
        out[k] = (signal_value(plant, k, lo) if lo.strip() else None,
                  signal_value(plant, k, hi) if hi.strip() else None)
    return out


def run(args):
    from linearize import trim

    plant = load_plant(args.plant, args.set, args.params)
    fix = with_ambient(plant, args, values(plant, args.fix, "--fix"), "--fix")
    op = trim(plant, fix=fix, free=args.free or [],
              bounds=bounds(plant, args.bound), hold=args.hold,
              initial=initial_point(plant, args.initial))
    if args.json:
        print(dump_json(dict(point_json(plant, op), **ambient_json(plant, op, args),
                             **marks(args))))
        return 0
    print_point(plant, op)
    return 0


def print_point(plant, op) -> None:
    rows = []
    for kind, group, vals in (("state", plant.states, op.states),
                              ("input", plant.inputs, op.inputs),
                              ("output", plant.outputs, op.outputs)):
        for sig, v in zip(group, vals):
            rows.append({"kind": kind, "name": sig.name,
                         "value": format_value(from_si(float(v), sig.unit, sig.display_unit)),
                         "unit": sig.display_unit})
    print_table(rows, ["kind", "name", "value", "unit"])
    print(f"residual {op.residual_norm:.3g} (scaled), {op.iterations} iterations, "
          f"{op.method}" + (f"; at bounds: {', '.join(op.at_bounds)}" if op.at_bounds else ""))
