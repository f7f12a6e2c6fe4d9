"""The shipped default artifacts: compute, write, check.

For every registered loop with validation cases and each of the report's grids
(``full``, ``quick``): the gain schedule over the grid with the loop's default spec, and
the nominal design (the loop's default point, the schedule's structure). They are
written to ``design/data/<loop>-<grid>.schedule.json`` and ``...design.json`` (package
data) and read by the report's loop sections (:mod:`validation.loop_validation`).

The governor's gains on corrected HP speed (the shipped governor's table,
:func:`design.governor.shipped_governor_schedule`) are the schedule artifact
``design/data/governor-full.schedule.json``
(:func:`design.governor.corrected_governor_schedule` at its defaults; ``--loop governor``,
``full`` grid only).

Regenerate after a change to a plant, a loop definition or the tuner::

    python3 -m design.defaults            # rewrite design/data/*.json
    python3 -m design.defaults --check    # recompute into memory, compare (exit 1 if not)
    python3 -m design.defaults --check --loop fcu --grid quick
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from .artifacts import DATA_DIR, default_artifact_path
from .plant_loops import build_loop
from .registry import default_spec, loop_definition, loop_definitions
from .scheduling import schedule
from .tuning import tune

__all__ = ["GRIDS", "compute", "write", "compare", "main"]

GRIDS = ("full", "quick")


#: the loop whose only artifact is its schedule on corrected HP speed (``full`` grid)
GOVERNOR = "governor"


def compute_governor():
    """The shipped governor's schedule (:func:`design.governor.corrected_governor_schedule`
    at its defaults: the engine trimmed on the ISA day at six corrected HP speeds)."""
    from .governor import corrected_governor_schedule

    return corrected_governor_schedule()


def _artifacts(loops, grids):
    """``[(path, compute() -> artifact object)]`` of the loops and grids asked for."""
    names = loops or [d.name for d in loop_definitions() if d.validation is not None]
    out = []
    for loop in names:
        if loop == GOVERNOR:
            continue
        for grid in grids:
            pair = {}

            def get(kind, loop=loop, grid=grid, pair=pair):
                if not pair:
                    pair["schedule"], pair["design"] = compute(loop, grid)
                return pair[kind]
            for kind in ("schedule", "design"):
                out.append((default_artifact_path(loop, kind, grid),
                            lambda kind=kind, get=get: get(kind)))
    if (loops is None or GOVERNOR in loops) and "full" in grids:
        out.append((default_artifact_path(GOVERNOR, "schedule", "full"), compute_governor))
    return out


def compute(loop: str, grid: str = "full"):
    """``(schedule, nominal design)`` of a loop on the report's ``grid`` (the same
    computation the report makes when no artifact is shipped)."""
    d = loop_definition(loop)
    if d.validation is None:
        raise ValueError(f"loop {loop}: no validation cases, no default artifacts")
    plant = d.load_plant()
    points = (d.validation.quick_grid if grid == "quick" else d.validation.grid)(plant)
    spec = default_spec(loop)
    gs = schedule(loop, {k: list(v) for k, v in points.items()}, spec)
    nominal = tune(build_loop(loop), spec, gs.structure)
    return gs, nominal


def _text(data: dict) -> str:
    return json.dumps(data, indent=1, allow_nan=False) + "\n"


def write(loops=None, grids=GRIDS, folder: Path = DATA_DIR) -> list[Path]:
    """Compute and write the default artifacts; returns the files written."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for default_path, make in _artifacts(loops, grids):
        path = folder / default_path.name
        tmp = path.with_suffix(".tmp")
        tmp.write_text(_text(make().to_dict()))
        tmp.replace(path)
        written.append(path)
    return written


def compare(a, b, rtol: float = 1e-6, atol: float = 1e-12, path: str = "") -> list[str]:
    """Differences between two JSON trees: numbers beyond ``rtol``/``atol``, anything
    else unequal. Returns ``["path: a != b", ...]``.

    An array of numbers (a vector, a matrix) is compared entry by entry relative to its
    largest entry: a state matrix's round-off-sized entries (1e-7 beside 1e13) move with
    any reordering of the arithmetic and are not results of their own."""
    out = []
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{path}/{k}: only in {'the second' if k not in a else 'the first'}")
            else:
                out += compare(a[k], b[k], rtol, atol, f"{path}/{k}")
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: length {len(a)} != {len(b)}"]
        flat = _numbers(a)
        if flat:
            atol = max(atol, rtol * max(abs(v) for v in flat))
        for i, (x, y) in enumerate(zip(a, b)):
            out += compare(x, y, rtol, atol, f"{path}[{i}]")
    elif (isinstance(a, (int, float)) and isinstance(b, (int, float))
          and not isinstance(a, bool) and not isinstance(b, bool)):
        if not math.isclose(a, b, rel_tol=rtol, abs_tol=atol):
            out.append(f"{path}: {a!r} != {b!r}")
    elif a != b:
        out.append(f"{path}: {a!r} != {b!r}")
    return out


def _numbers(a) -> list[float]:
    """The finite numbers of a (nested) numeric list, or [] when it holds anything else."""
    out = []
    for x in a:
        if isinstance(x, list):
            inner = _numbers(x)
            if not inner and x:
                return []
            out += inner
        elif isinstance(x, (int, float)) and not isinstance(x, bool):
            if math.isfinite(x):
                out.append(float(x))
        else:
            return []
    return out


#: parts of an artifact that are bookkeeping, not results (the optimizer's path)
IGNORED = ("optimizer",)


def check(loops=None, grids=GRIDS, rtol: float = 1e-6) -> dict[str, list[str]]:
    """Recompute the defaults and compare them with the shipped files:
    ``{file name: differences}`` (empty lists when they agree)."""
    report = {}
    for path, make in _artifacts(loops, grids):
        new = json.loads(_text(make().to_dict()))
        if not path.is_file():
            report[path.name] = ["not shipped"]
            continue
        old = json.loads(path.read_text())
        for key in IGNORED:
            old.pop(key, None)
            new.pop(key, None)
        report[path.name] = compare(old, new, rtol)
    return report


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python3 -m design.defaults",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true",
                        help="recompute and compare with the shipped files (exit 1 if not)")
    parser.add_argument("--loop", action="append", help="only this loop (repeatable)")
    parser.add_argument("--grid", action="append", choices=GRIDS, help="only this grid")
    parser.add_argument("--rtol", type=float, default=1e-6, help="relative tolerance")
    args = parser.parse_args(argv)
    grids = tuple(args.grid or GRIDS)
    if args.check:
        bad = 0
        for name, diffs in check(args.loop, grids, args.rtol).items():
            print(f"{name}: {'ok' if not diffs else f'{len(diffs)} differences'}")
            for line in diffs[:20]:
                print(f"  {line}")
            bad += bool(diffs)
        return 1 if bad else 0
    for path in write(args.loop, grids):
        print(f"wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
