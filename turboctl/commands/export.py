"""turboctl export: the designed ECU controller as C (``--loop``), a plant as an FMU
(``--plant ... --fmu FILE``)."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from plants.errors import TurboctlError

from ..common import add_allow_fail_option, output_file, output_folder

# heavy imports (design, validation, casadi) stay inside the functions: `turboctl --help`
# loads every command module

#: the loops ``--loop`` takes (design.c_export.LOOPS)
LOOPS = ("igv", "pts", "fcu", "governor")
#: the plants ``--plant`` takes (plants.fmu)
FMU_PLANTS = ("igv", "pts", "fcu", "engine", "turboshaft")
#: the format tag of an export folder's export.json (design.c_export.EXPORT_FORMAT)
EXPORT_FORMAT = "turboctl-export/1"
#: the marker rule, as the refusal message states it
EXPORT_MARKER = f'export.json with "format": "{EXPORT_FORMAT}" listing every file'


class ExportError(TurboctlError, RuntimeError):
    """An export that cannot be made (no FMU support in this build, no compiler)."""


def is_export_folder(path) -> bool:
    """Whether ``path`` is a folder ``turboctl export`` wrote and nobody added to: its
    ``export.json`` carries :data:`EXPORT_FORMAT` and lists every file it holds."""
    from validation.files import folder_files

    folder = Path(path)
    try:
        data = json.loads((folder / "export.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    if not isinstance(data, dict) or data.get("format") != EXPORT_FORMAT:
        return False
    listed = data.get("files")
    if not isinstance(listed, list):
        return False
    return set(folder_files(folder)) <= {str(f) for f in listed}


def register(sub):
    p = sub.add_parser(
        "export", help="export the ECU controller as C99 or a plant as an FMU",
        description="--loop L --out DIR: write the discrete ECU law of loop L (the shipped "
        "design artifact, or --design FILE) as a portable C99 library (turboctl_L.c/.h), "
        "a README with the signals, units and sample time, and back-to-back test vectors "
        "(vectors.csv) from the Python law. DIR must be new, empty or a folder turboctl "
        "exported into that nobody added files to (its export.json carries \"format\": "
        f"\"{EXPORT_FORMAT}\" and lists every file). --verify compiles it with gcc "
        "(-std=c99 -Wall -Wextra -Werror -pedantic -O2) and replays the vectors; exit 1 "
        "if they do not match (1e-12 relative; --float: 1e-5 of the command range), "
        "unless --allow-fail. --plant P --fmu FILE: the plant as an FMI 2.0 FMU.")
    p.add_argument("--loop", choices=LOOPS, help="the ECU loop to export as C")
    p.add_argument("--out", metavar="DIR", type=output_folder(is_export_folder, EXPORT_MARKER),
                   help="output folder of the C export")
    p.add_argument("--design", metavar="FILE",
                   help="the design to export: a design or schedule artifact ('design "
                   "--json', 'schedule --json'), or for the governor a governor.selection."
                   "json of an earlier export (default: the shipped artifact; the "
                   "governor as design.engine_outer_loop designs it)")
    p.add_argument("--float", action="store_true",
                   help="the library builds as float unless -DTURBOCTL_DOUBLE (default "
                   "double unless -DTURBOCTL_FLOAT)")
    p.add_argument("--samples", type=int, default=2000, metavar="N",
                   help="samples of the test vectors (default 2000)")
    p.add_argument("--verify", action="store_true",
                   help="compile with gcc and replay the test vectors through ctypes")
    add_allow_fail_option(p, "--verify finds a mismatch")
    p.add_argument("--plant", metavar="NAME", help=f"plant to export as an FMU "
                   f"({', '.join(FMU_PLANTS)})")
    p.add_argument("--fmu", metavar="FILE", type=output_file, help="the FMU file to write")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="with --plant: a parameter of the FMU (its start value)")
    p.add_argument("--opt-level", type=int, choices=(0, 1, 2), default=None, metavar="N",
                   help="with --plant: gcc's optimization level of the plant's generated C "
                   "(0, 1, 2; default 1: as fast as 2, compiled in a third of the time; 0 "
                   "compiles the engine's in seconds and runs at half the speed)")
    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def run(args):
    if args.plant is not None or args.fmu is not None:
        if args.loop is not None or args.out is not None:
            raise ExportError("give either --loop L --out DIR (C) or --plant P --fmu FILE "
                              "(FMU), not both")
        return run_fmu(args)
    if args.loop is None or args.out is None:
        raise ExportError("give --loop L --out DIR (the controller as C) or --plant P "
                          "--fmu FILE (a plant as an FMU)")
    if args.set:
        raise ExportError("--set is for --plant (an FMU's parameters)")
    if args.opt_level is not None:
        raise ExportError("--opt-level is for --plant (the FMU's compilation)")
    if not 10 <= args.samples <= 200000:
        raise ExportError(f"--samples {args.samples}: give 10 .. 200000")
    from design import c_export

    if args.verify and c_export.compiler() is None:
        raise ExportError("--verify: no C compiler found (gcc, cc or $CC)")
    if args.design is not None and not os.path.isfile(args.design):
        raise ExportError(f"--design {args.design}: no such file")
    law = _law(args.loop, args.design)
    files = c_export.export_files(law, args.samples, float_default=args.float)
    from validation.files import atomic_folder

    with atomic_folder(args.out, is_export_folder, "--out", EXPORT_MARKER) as tmp:
        for name, text in files.items():
            Path(tmp, name).write_text(text, encoding="utf-8")
    out = Path(args.out)
    print(f"export: {args.loop} -> {out}  ({', '.join(sorted(files))})", file=sys.stderr)
    for name in sorted(files):
        print(out / name)
    if not args.verify:
        return 0
    result = c_export.verify(law, files, float_build=args.float)
    ok = result["met"]
    print(f"verify: gcc {' '.join(c_export.CFLAGS)}{' -DTURBOCTL_FLOAT' if args.float else ''}"
          f": {result['samples']} samples, max {result['measure']} {result['error']:.3g} "
          f"(tolerance {result['tolerance']:g}), flags differ on {result['flag_mismatches']}"
          f" -> {'PASS' if ok else 'FAIL'}")
    return 0 if ok or args.allow_fail else 1


def _law(loop: str, design_file):
    from design import c_export

    if loop != "governor":
        return c_export.position_law(loop, design_file)
    if design_file is not None:
        from design.errors import DesignError

        try:
            data = json.loads(Path(design_file).read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise DesignError(f"--design {design_file}: cannot read it as JSON ({exc})") \
                from None
        return c_export.selection_from_dict(data, str(design_file))
    from validation.engine_closed_loop import engine_design

    print("export: designing the governor and its limiters (design.engine_outer_loop, "
          "about 15 s; --design governor.selection.json of an export skips it)",
          file=sys.stderr)
    _engine, outer = engine_design()
    ecu = outer["designs"]["governor"].loop.ecu
    return c_export.governor_law(outer["selection"], outer["limits"], ecu.sample_time,
                                 ecu.discretization)


def run_fmu(args):
    if args.plant is None or args.fmu is None:
        raise ExportError("an FMU export needs both --plant P and --fmu FILE")
    if args.plant not in FMU_PLANTS:
        raise ExportError(f"--plant {args.plant}: no FMU export; known: "
                          f"{', '.join(FMU_PLANTS)}")
    try:
        from plants.fmu import write_fmu
    except ImportError:
        raise ExportError("--fmu: this turboctl has no FMU export (the module plants.fmu "
                          "is missing)") from None
    parameters = _si_parameters(args.plant, args.set)
    kwargs = {} if args.opt_level is None else {"optimization": f"-O{args.opt_level}"}
    path = write_fmu(args.plant, args.fmu, parameters or None, **kwargs)
    print(f"export: {args.plant} -> {path}", file=sys.stderr)
    print(path)
    return 0


def _si_parameters(plant: str, items) -> dict:
    """``--set`` pairs checked like every command's (unit, range) and converted to SI."""
    if not items:
        return {}
    import plants
    from plants.units import parse_typed_value

    from ..common import load_plant, parameter_overrides

    raw = parameter_overrides(plant, items)
    load_plant(plant, items)  # ranges and consistency, one error naming the key
    params = plants.default_parameters(plant)
    out = {}
    for k, v in raw.items():
        spec = params.spec(k)
        out[k] = float(parse_typed_value(v, spec.unit, spec.display_unit))
    return out
