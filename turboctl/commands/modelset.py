"""turboctl modelset --plant P --grid name=start:stop:count ...: trim and linearize over a grid."""

from __future__ import annotations

import math

from plants.errors import ParameterError, SignalError
from plants.limits import MAX_GRID_POINTS, check_count
from plants.units import format_value, from_si, parse_typed_value, parse_value_list

from ..common import (
    add_plant_arguments,
    count_option,
    load_plant,
    marks,
    model_json,
    output_file,
    print_table,
    signal_value,
    values,
    write_json,
)

# Heavy imports (numpy, linearize, design, validation's studies, python-control, scipy,
# matplotlib) stay inside the functions that use them: `turboctl --help` loads every
# command module, and must load none of them (tests/test_startup.py).


def register(sub):
    p = sub.add_parser(
        "modelset", help="trim and linearize a plant over a grid of scheduling variables",
        description="Trim and linearize the plant at every point of a grid of states, "
        "inputs, outputs or parameters (a progress bar on stderr), e.g. the EHSA over supply "
        "pressure x stroke: turboctl modelset --plant igv --grid 'supply_pressure=15 bar:37 "
        "bar:3' --grid 'piston_position=6 mm:54 mm:3' --free current. Prints one row per "
        "point (scheduling values and the solved inputs); --json FILE writes every model "
        "(A, B, C, D, names, operating point) as 'turboctl linearize --json' does.")
    add_plant_arguments(p)
    p.add_argument("--grid", action="append", required=True,
                   metavar="NAME=START:STOP:COUNT",
                   help="a grid axis: name=start:stop:count or name=v1;v2;... (units as for "
                   "--input; a parameter name schedules on that parameter)")
    p.add_argument("--fix", action="append", metavar="NAME=VALUE",
                   help="hold another state or input at a value at every point")
    p.add_argument("--free", action="append", metavar="NAME",
                   help="input to solve for (default: the best-conditioned choice)")
    p.add_argument("--input", action="append", metavar="NAME", help="input channel to keep")
    p.add_argument("--output", action="append", metavar="NAME",
                   help="output channel to keep")
    p.add_argument("--json", metavar="FILE", type=output_file,
                   help="write all models as JSON")
    p.add_argument("--jobs", type=_jobs, metavar="J",
                   help="run the grid on J local worker processes, in fixed chunks of 16 "
                   "points (the same models for any J; pays from a few hundred points, a "
                   "worker builds its plant first); default: one continuation over the "
                   "whole grid in this process")
    p.add_argument("--scheduler", metavar="ADDR",
                   help="run the chunks on this Dask scheduler (tcp://HOST:8786); default "
                   "$TURBOCTL_SCHEDULER when --jobs is given, else none")
    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def _jobs(text: str) -> int:
    return count_option(text, high=256)


def _value(plant, name: str, text: str) -> float:
    names = plant.state_names + plant.input_names + plant.output_names
    if name in names:
        return signal_value(plant, name, text)
    spec = plant.params.spec(name)
    try:
        value = parse_typed_value(text, spec.unit, spec.display_unit)
    except ValueError as exc:
        raise SignalError(f"--grid {name}={text[:60]}: {exc}") from None
    reason = spec.check(value)
    if reason:
        from plants.ranges import refuse_or_record  # imports numpy: not at --help

        refuse_or_record(f"parameter {name} = {text[:60]}: {reason}", ParameterError)
    return value


def parse_grid(plant, items: list[str]) -> dict[str, list[float]]:
    """``name=start:stop:count`` or ``name=v1;v2;...`` items -> ``{name: values}`` (SI)."""
    grid = {}
    for item in items:
        if "=" not in item:
            raise SignalError(f"--grid {item!r}: expected name=start:stop:count")
        name, spec = (s.strip() for s in item.split("=", 1))
        if name in grid:
            raise SignalError(f"--grid {name} is given twice; give each variable once")
        try:
            grid[name] = parse_value_list(spec, lambda text, n=name: _value(plant, n, text))
        except SignalError:
            raise
        except ValueError as exc:
            raise SignalError(f"--grid {item[:80]!r}: {exc}") from None
        points = math.prod(len(v) for v in grid.values())
        check_count(points, MAX_GRID_POINTS, "--grid: points of the grid (product of the axes)")
    return grid


def _display(plant, name: str, value: float) -> str:
    try:
        sig = plant.signal(name)
        unit, disp = sig.unit, sig.display_unit
    except SignalError:
        spec = type(plant.params).spec(name)
        unit, disp = spec.unit, spec.display_unit
    return f"{format_value(from_si(value, unit, disp), 5)} {disp}".strip()


def run(args):
    from linearize import model_set, text_progress
    from linearize.executor import resolve_scheduler

    scheduler = resolve_scheduler(args.scheduler) if (args.scheduler or args.jobs) else None
    plant = load_plant(args.plant, args.set, args.params)
    grid = parse_grid(plant, args.grid)
    progress = text_progress()
    try:
        ms = model_set(plant, grid, fix=values(plant, args.fix, "--fix"), free=args.free,
                       inputs=args.input, outputs=args.output, progress=progress,
                       jobs=args.jobs, scheduler=scheduler)
    except BaseException:
        progress.clear()  # the error line stands alone, not after a half-drawn bar
        raise
    free = list(args.free or [])
    rows = []
    for point, _sys, op in ms:
        row = {n: _display(plant, n, v) for n, v in point.items()}
        for n in free:
            row[n] = _display(plant, n, op.input(n))
        row["residual"] = f"{op.residual_norm:.2g}"
        rows.append(row)
    print_table(rows, list(rows[0]))
    if args.json:
        write_json(args.json, {
            "plant": plant.name, "grid": grid, **marks(args),
            "models": [dict(model_json(plant, sys, op), point=point)
                       for point, sys, op in ms]})
    return 0
