"""Wiring shared by the commands: argument parsing with units, loading, and every output
(files checked up front, written atomically, strict JSON, provenance stamps)."""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import json
import math
import os
import shlex
import sys
from pathlib import Path

import plants
from plants.atmosphere import ENVELOPE_DAYS, AmbientDay, ambient_day
from plants.errors import ParameterError, SignalError
from plants.units import format_value, from_si, parse_typed_value
from validation.errors import OutputError
from validation.files import (
    atomic_path,
    atomic_write_text,
    check_output_file,
    check_output_folder,
)

from . import __version__

# Heavy imports (numpy, plants.ranges, validation.provenance and the stages' numerics,
# python-control, scipy, matplotlib) stay inside the functions that use them: `turboctl
# --help` loads every command module and this one, and must load none of them
# (tests/test_startup.py). `plants` and `plants.units` are light until first used.

__all__ = [
    "BadValue", "count_option",
    "add_range_option",
    "out_of_range",
    "range_context",
    "parse_assignments",
    "signal_value",
    "load_plant",
    "atomic_write_text",
    "atomic_path",
    "print_table",
    "response_csv",
    "dump_json",
    "strict_json",
    "write_json",
    "write_csv",
    "confirm_written",
    "stamp_comment",
    "save_figure",
    "PLOT_FORMATS",
    "output_file",
    "plot_file",
    "plot_folder",
    "output_folder",
    "check_outputs",
    "set_invocation",
    "provenance",
]


def add_allow_fail_option(p, what: str = "a check fails") -> None:
    """``--allow-fail``: the exit-code contract's one switch on every command that checks
    (exit 1 when ``what`` happens, 0 with the option)."""
    p.add_argument("--allow-fail", action="store_true", help=f"exit 0 even when {what}")


def add_range_option(p) -> None:
    """``--allow-out-of-range``: the explicit opt-out of the declared-range checks; every
    output of such a run is marked (see :func:`out_of_range`)."""
    p.add_argument("--allow-out-of-range", action="store_true",
                   help="accept values outside the declared ranges (a deliberate study); "
                   "the outputs are then marked 'out_of_range'")


def out_of_range(args) -> list[str]:
    """The out-of-range values this run let through (``--allow-out-of-range``), one
    message each; empty when every value was in range. Commands put them in their
    outputs (a JSON key ``"out_of_range"``, a CSV comment, a note line)."""
    return list(getattr(args, "out_of_range", None) or [])


@contextlib.contextmanager
def range_context(args):
    """Run a command with its ``--allow-out-of-range`` choice: without it the declared
    ranges are enforced; with it the values let through are collected in
    ``args.out_of_range`` and, after the command, a note line names them (on stdout,
    unless the command printed JSON there: then on stderr, the JSON carrying the key)."""
    if not getattr(args, "allow_out_of_range", False):
        yield
        return

    from plants.ranges import allow_out_of_range

    with allow_out_of_range() as allowed:
        args.out_of_range = allowed
        yield
    if allowed:
        out = sys.stderr if getattr(args, "json", None) is True else sys.stdout
        more = f" (and {len(allowed) - 1} more)" if len(allowed) > 1 else ""
        print(f"note: out_of_range: {allowed[0]}{more}; results outside the declared "
              f"ranges (--allow-out-of-range)", file=out)


def parse_assignments(items: list[str] | None, option: str) -> dict[str, str]:
    """``["a=1", "b=2 bar"]`` (or comma-separated) -> ``{"a": "1", "b": "2 bar"}``."""
    out: dict[str, str] = {}
    for item in items or []:
        for part in _split(item):
            if "=" not in part:
                raise SignalError(f"{option} {part[:60]!r}: expected name=value")
            k, v = part.split("=", 1)
            out[k.strip()] = v.strip()
    return out


def _split(item: str) -> list[str]:
    # commas separate assignments, but not inside a value like "1,5"; keep it simple:
    return [p for p in item.split(",") if p.strip()]


def signal_value(plant, name: str, text: str, check: bool = True) -> float:
    """A value typed on the command line for a signal, in SI.

    A bare number is accepted only where the signal's display unit is its SI unit (a
    current in A); otherwise a unit must be given (``15 bar``), so that ``15`` can never
    silently mean 15 Pa. With ``check`` (default) a state's or input's value must lie in
    its declared range (:mod:`plants.ranges`; ``--allow-out-of-range`` lets it through,
    marked); ``check=False`` is for differences (a step amplitude, a noise level).
    """
    sig = plant.signal(name)
    percent = _percent_of_rated(name, sig, text)
    try:
        value = percent if percent is not None else parse_typed_value(text, sig.unit,
                                                                      sig.display_unit)
    except ValueError as exc:
        raise SignalError(f"{name}={text[:60]}: {exc}") from None
    return plant.check_value(name, value) if check else value


def _percent_of_rated(name: str, sig, text: str) -> float | None:
    """``70 %`` as 70 % of the signal's rated value (SI), where it declares one
    (:attr:`plants.model.Signal.rated`); ``None`` for any other text. A percentage of a
    signal without a rated value (and not itself in %) is refused."""
    import math
    import re

    m = re.fullmatch(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*%\s*", text)
    if m is None:
        return None
    if sig.rated is None:
        if sig.display_unit == "%" or sig.unit == "%":
            return None
        raise SignalError(f"{name}={text[:60]}: {name} declares no rated value, so a "
                          f"percentage means nothing; give a value in {sig.display_unit}")
    value = float(m.group(1))
    if not math.isfinite(value):
        raise SignalError(f"{name}={text[:60]}: not a finite percentage")
    return value / 100.0 * sig.rated


def parameter_overrides(plant_name: str, items: list[str] | None) -> dict[str, str]:
    """``--set key=value`` pairs, with the same bare-number rule as :func:`signal_value`."""
    raw = parse_assignments(items, "--set")
    if not raw:
        return {}
    params = plants.default_parameters(plant_name)
    out = {}
    for k, v in raw.items():
        spec = params.spec(k)  # a plain or a coupled plant's parameter set
        try:
            parse_typed_value(v, spec.unit, spec.display_unit)
        except ValueError as exc:
            raise SignalError(f"--set {k}={v[:60]}: {exc}") from None
        out[k] = v
    return out


def load_plant(name: str, set_items: list[str] | None = None, params_file: str | None = None):
    """Load a plant with ``--params FILE`` and ``--set key=value`` overrides."""
    plant = plants.load(name, params_file) if params_file else plants.load(name)
    overrides = parameter_overrides(name, set_items)
    if overrides:
        plant = plant.with_params(overrides)
    return plant


def print_table(rows: list[dict], columns: list[str], out=None) -> None:
    """Plain aligned text table."""
    out = out or sys.stdout
    cells = [[str(r.get(c, "")) for c in columns] for r in rows]
    widths = [max([len(c)] + [len(row[i]) for row in cells]) for i, c in enumerate(columns)]
    out.write("  ".join(c.ljust(w) for c, w in zip(columns, widths)).rstrip() + "\n")
    out.write("  ".join("-" * w for w in widths) + "\n")
    for row in cells:
        out.write("  ".join(v.ljust(w) for v, w in zip(row, widths)).rstrip() + "\n")


def response_csv(plant, response, outputs: list[str] | None = None) -> str:
    """CSV text of a simulation: time, inputs, states, outputs in display units (named in
    the headers); with ``outputs``, time, the inputs and those outputs only."""
    buf = io.StringIO()
    writer = csv.writer(buf)
    columns = [("time", "s", response.time)]
    groups = ((plant.inputs, response.inputs), (plant.states, response.states),
              (plant.outputs, response.outputs))
    if outputs is not None:
        groups = (groups[0], groups[2])
    for group, data in groups:
        for k, sig in enumerate(group):
            if outputs is not None and group is plant.outputs and sig.name not in outputs:
                continue
            columns.append((sig.name, sig.display_unit,
                            [from_si(v, sig.unit, sig.display_unit) for v in data[k]]))
    seen, header, series = set(), [], []
    for name, unit, values in columns:
        label = name if name not in seen else f"{name}_out"
        seen.add(name)
        header.append(f"{label} [{unit}]")
        series.append(values)
    writer.writerow(header)
    for row in zip(*series):
        writer.writerow([f"{v:.10g}" for v in row])
    return buf.getvalue()


# ------------------------------------------------------------------------ provenance
_INVOCATION: dict = {"command": None, "files": [], "seed": None}


def set_invocation(argv: list[str] | None, args=None) -> None:
    """Record the command line being run (``turboctl.cli.main`` calls this), for the
    provenance stamps: the command, the ``--params``/``--data`` files, ``--seed``."""
    files: list[str] = []
    if args is not None:
        for key in ("params", "data"):
            value = getattr(args, key, None)
            files.extend(value if isinstance(value, list) else [value] if value else [])
    _INVOCATION.update(
        command=None if argv is None else "turboctl " + shlex.join(argv),
        files=[str(f) for f in files], seed=getattr(args, "seed", None))


def provenance() -> dict:
    """The provenance stamp of this run (:func:`validation.provenance.provenance_stamp`
    with the invocation recorded by :func:`set_invocation`)."""
    from validation.provenance import provenance_stamp

    return provenance_stamp(_INVOCATION["command"], _INVOCATION["files"],
                            seed=_INVOCATION["seed"], version=__version__)


def stamp_comment(stamp: dict | None = None) -> str:
    """The provenance stamp (default: :func:`provenance`) as one leading comment line of
    a CSV or TOML file: ``# turboctl-provenance: {...}`` (one line of JSON; the record
    reader, :mod:`validation.data`, skips it like any comment that is not
    ``key: value``)."""
    stamp = provenance() if stamp is None else stamp
    return ("# turboctl-provenance: "
            + json.dumps(stamp, separators=(", ", ": "), allow_nan=False) + "\n")


# ---------------------------------------------------------------------- strict JSON
_NONFINITE_TEXT = {"inf": "+inf", "+inf": "+inf", "infinity": "+inf", "+infinity": "+inf",
                   "-inf": "-inf", "-infinity": "-inf", "nan": "nan"}


def _pointer_token(key: str) -> str:
    return key.replace("~", "~0").replace("/", "~1")


def strict_json(obj) -> tuple[object, dict[str, str]]:
    """``obj`` made strict-JSON-ready, and the map of what became ``null``.

    numpy arrays and scalars become lists and Python numbers; a non-finite float, or a
    string that spells one (``"inf"``, ``"-inf"``, ``"nan"``, as some result objects
    write them), becomes ``None``. The map takes the JSON Pointer (RFC 6901) of each such
    value to its reason: ``"+inf"``, ``"-inf"`` or ``"nan"``.
    """
    nulls: dict[str, str] = {}

    def walk(v, ptr: str):
        if isinstance(v, dict):
            return {str(k): walk(x, f"{ptr}/{_pointer_token(str(k))}") for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [walk(x, f"{ptr}/{k}") for k, x in enumerate(v)]
        if not isinstance(v, (str, int, float, bool)) and hasattr(v, "tolist"):
            return walk(v.tolist(), ptr)  # numpy array or scalar
        if isinstance(v, float) and not math.isfinite(v):
            nulls[ptr] = "nan" if math.isnan(v) else ("+inf" if v > 0 else "-inf")
            return None
        if isinstance(v, str) and v.strip().lower() in _NONFINITE_TEXT:
            nulls[ptr] = _NONFINITE_TEXT[v.strip().lower()]
            return None
        if isinstance(v, os.PathLike):
            return os.fspath(v)
        return v

    return walk(obj, ""), nulls


def dump_json(obj, stamp: bool | dict = True) -> str:
    """Strict JSON text of ``obj``: the one JSON writer of turboctl (every command and
    the report's ``summary.json``). Never ``Infinity`` or ``NaN`` (see
    :func:`strict_json`): a dict gains ``"nulls": {pointer: reason}`` when a value was
    not finite, and ``"provenance"``: the stamp ``stamp`` if a dict, that of
    :func:`provenance` if true."""
    data, nulls = strict_json(obj)
    if isinstance(data, dict):
        if nulls:
            data["nulls"] = nulls
        if stamp:
            data["provenance"] = stamp if isinstance(stamp, dict) else provenance()
    return json.dumps(data, indent=2, sort_keys=False, allow_nan=False)


def confirm_written(path, what: str = "") -> None:
    """The one confirmation of a file written: ``wrote PATH`` on stderr (stdout carries
    the results, so that ``design --json > file`` stays clean)."""
    print(f"wrote {path}" + (f" ({what})" if what else ""), file=sys.stderr)


def write_json(path, obj, option: str = "--json", confirm: bool = True) -> Path:
    """Write :func:`dump_json` of ``obj`` to ``path`` atomically (confirmed on stderr)."""
    out = atomic_write_text(path, dump_json(obj) + "\n", option=option)
    if confirm:
        confirm_written(path)
    return out


def write_csv(path, text: str, option: str = "--csv", confirm: bool = True) -> Path:
    """Write CSV ``text`` to ``path`` atomically, after the provenance comment line
    (confirmed on stderr)."""
    out = atomic_write_text(path, stamp_comment() + text, option=option)
    if confirm:
        confirm_written(path)
    return out


# --------------------------------------------------------------------------- figures
#: Figure formats ``--plot FILE`` writes, by suffix.
PLOT_FORMATS = {".png": "png", ".pdf": "pdf", ".svg": "svg"}


def plot_format(path, option: str = "--plot") -> str:
    """The figure format the suffix of ``path`` names; anything else is refused."""
    suffix = Path(os.fspath(path)).suffix.lower()
    if suffix not in PLOT_FORMATS:
        raise OutputError(f"{option} {path}: unknown figure format "
                          f"{suffix or '(no suffix)'!r}; name the file .png, .pdf or .svg")
    return PLOT_FORMATS[suffix]


def save_figure(fig, path, option: str = "--plot", dpi: int = 110,
                confirm: bool = True) -> Path:
    """Save a matplotlib figure to ``path`` atomically, in the format its suffix names
    (:data:`PLOT_FORMATS`), and close it (confirmed on stderr)."""
    fmt = plot_format(path, option)
    try:
        with atomic_path(path, option=option) as tmp:
            fig.savefig(tmp, format=fmt, dpi=dpi)
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)
    if confirm:
        confirm_written(path)
    return Path(path)


# ------------------------------------------------------------- outputs, up front
class BadValue(argparse.ArgumentTypeError, ValueError):
    """A refused option value: argparse shows its message (one line, exit 2)."""


def count_option(text: str, *, low: int = 1, high: int | None = None) -> int:
    """An option's whole count (``--jobs``, ``--samples``), refused with one line when it
    is not a whole number from ``low`` to ``high``."""
    from plants.units import parse_count

    try:
        n = parse_count(text)
    except ValueError as exc:
        raise BadValue(str(exc)) from None
    if n < low or (high is not None and n > high):
        raise BadValue(f"{n}: give {low} to {high}" if high is not None else
                       f"{n}: give at least {low}")
    return n


class OutputPath(str):
    """An output path typed on the command line (an argparse ``type``): a ``str`` that
    knows how to check itself before any computation (:func:`check_outputs`)."""

    kind = "file"

    def check(self, option: str) -> Path:
        """Check the path for ``option``; returns it resolved (raises OutputError)."""
        if self.kind == "plot":
            plot_format(self, option)
        if self.kind in ("file", "plot"):
            return check_output_file(self, option).resolve()
        if self.kind == "plot-folder":
            if os.path.lexists(self) and not Path(self).is_dir():
                raise OutputError(f"{option} {self}: is a file, not a folder; give a "
                                  f"folder for the figures")
            check_output_file(Path(self) / "x.png", option)
            return Path(self).resolve()
        return check_output_folder(self, self.is_ours, option, self.marker)

    @staticmethod
    def is_ours(path: Path) -> bool:  # overridden by output_folder
        return False

    marker = "turboctl's marker"


def _typed(text: str, kind: str) -> OutputPath:
    p = OutputPath(text)
    p.kind = kind
    return p


def output_file(text: str) -> OutputPath:
    """argparse ``type`` of a file output (``--csv``, ``--json FILE``, ``fit --out``)."""
    return _typed(text, "file")


def plot_file(text: str) -> OutputPath:
    """argparse ``type`` of a figure output (``--plot FILE``): .png, .pdf or .svg."""
    return _typed(text, "plot")


def plot_folder(text: str) -> OutputPath:
    """argparse ``type`` of a folder that receives figure files (``compare --plot``)."""
    return _typed(text, "plot-folder")


def output_folder(is_ours, marker: str):
    """argparse ``type`` of an output folder replaced only when ``is_ours(folder)``."""

    def typed(text: str) -> OutputPath:
        p = _typed(text, "folder")
        p.is_ours = is_ours
        p.marker = marker
        return p

    return typed


def check_outputs(args) -> None:
    """Check every output path of a parsed command line before anything is computed:
    each as its kind requires, no two the same, none a ``--data`` record (measured
    records are irreplaceable; a ``--params`` file may be refined in place).

    Raises
    ------
    OutputError
        For the first bad path, naming its option.
    """
    data = getattr(args, "data", None) or []
    inputs = {Path(v).resolve(): f"--data {v}" for v in data if isinstance(v, str)}
    seen: dict[Path, str] = {}
    for dest, value in vars(args).items():
        for v in (value if isinstance(value, list) else [value]):
            if not isinstance(v, OutputPath):
                continue
            option = "--" + dest.replace("_", "-")
            where = v.check(option)
            if where in inputs:
                raise OutputError(f"{option} {v}: is the input {inputs[where]}; give the "
                                  f"output another name")
            if where in seen:
                raise OutputError(f"{option} {v}: also given to {seen[where]}; give each "
                                  f"output its own path")
            seen[where] = f"{option} {v}"


# ---------------------------------------------------------------- shared by commands


class DefaultsHelpFormatter(argparse.HelpFormatter):
    """``--help`` with each option's default: ``(default: X)`` appended where argparse
    holds a default (not None, not a flag's False, not an empty list) and the help text
    does not already state it; defaults computed later are stated in the help texts."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if ("default" in text or default in (None, False, argparse.SUPPRESS)
                or default == [] or not action.option_strings):
            return text
        return f"{text} (default: %(default)s)"


def with_defaults(parser):
    """Set :class:`DefaultsHelpFormatter` on a command's parser (its ``register``)."""
    parser.formatter_class = DefaultsHelpFormatter
    return parser



def add_plant_arguments(p) -> None:
    """--plant, --params, --set and --allow-out-of-range."""
    p.add_argument("--plant", required=True, help="plant name (igv, pts, fcu, ...)")
    p.add_argument("--params", metavar="FILE",
                   help="TOML file of parameter overrides (default: the shipped set, "
                   "plants/data)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a parameter (repeatable; default: none)")
    add_range_option(p)


def add_point_arguments(p) -> None:
    """The plant arguments and an operating point: --at, --free, --hold, --initial, and
    the ambient (:func:`add_ambient_arguments`)."""
    add_plant_arguments(p)
    p.add_argument("--at", action="append", metavar="NAME=VALUE",
                   help="fix a state, input or output (repeatable), or a loop's "
                   "operating-point word as on design --at (EHSA stroke_fraction=0.5, FCU "
                   "valve_fraction=60%%); a rated signal also in %% (shaft_power=70%%)")
    p.add_argument("--free", action="append", metavar="NAME",
                   help="input to solve for (default: the best-conditioned choice)")
    p.add_argument("--hold", action="store_true",
                   help="hold the plant's held states and drop their equations")
    add_initial_option(p)
    add_ambient_arguments(p)


def add_initial_option(p) -> None:
    p.add_argument("--initial", metavar="FILE",
                   help="start the solve from this operating point (the JSON of trim "
                   "--json for the same plant); far targets are reached by continuation")


def initial_point(plant, path: str | None):
    """The ``(x, u)`` start of ``--initial FILE`` (a ``trim --json`` operating point of
    ``plant``), or None; a clear SignalError for a missing, unreadable or foreign file."""
    if path is None:
        return None
    import numpy as np

    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SignalError(f"--initial {path}: cannot read an operating point "
                          f"({type(exc).__name__}: {str(exc)[:80]})") from None
    if not isinstance(data, dict) or not isinstance(data.get("states"), dict) or \
            not isinstance(data.get("inputs"), dict):
        raise SignalError(f"--initial {path}: not an operating point (expected the JSON "
                          f"of trim --json, with 'states' and 'inputs')")
    if data.get("plant") != plant.name:
        raise SignalError(f"--initial {path}: an operating point of plant "
                          f"{data.get('plant')!r}, not {plant.name!r}")
    out = []
    for kind, names in (("states", plant.state_names), ("inputs", plant.input_names)):
        values = []
        for name in names:
            v = data[kind].get(name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or \
                    not math.isfinite(v):
                raise SignalError(f"--initial {path}: {kind[:-1]} {name!r} missing or not "
                                  f"a finite number")
            values.append(float(v))
        out.append(np.array(values))
    return out[0], out[1]


def add_data_arguments(p) -> None:
    """The plant, measured records and initial condition: the arguments of compare and fit."""
    p.add_argument("--plant", required=True, help="plant name (igv, pts, fcu, ...)")
    p.add_argument("--data", required=True, nargs="+", metavar="FILE",
                   help="measured records: CSV with 'name [unit]' headers (or a table "
                   "pandas reads)")
    p.add_argument("--output", action="append", metavar="NAME",
                   help="output to compare (repeatable; default: every measured output)")
    p.add_argument("--ignore", action="append", default=[], metavar="COLUMN",
                   help="data column to skip (repeatable)")
    p.add_argument("--initial", choices=("fixed", "free"), default="fixed",
                   help="initial condition: inputs as measured with the piston creeping "
                   "(fixed, default) or the current that holds it still (free)")
    p.add_argument("--params", metavar="FILE",
                   help="TOML file of parameter overrides (default: the shipped set, "
                   "plants/data)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a parameter (repeatable; default: none)")
    p.add_argument("--plot", metavar="DIR", type=plot_folder,
                   help="write overlay figures (PNG) into DIR")
    add_range_option(p)


def values(plant, items, option: str, check: bool = True) -> dict[str, float]:
    """``name=value`` items as SI numbers (units and range checks per
    :func:`turboctl.common.signal_value`; ``check=False`` for differences).

    A name given twice with different values (``--fix current=0.3 --fix current=0.4``) is
    a contradiction and refused; twice with the same value is accepted."""
    from .vocabulary import word_value

    out: dict[str, float] = {}
    typed: dict[str, str] = {}
    for item in items or []:
        for part in item.split(","):
            if not part.strip():
                continue
            for k, v in parse_assignments([part], option).items():
                # an operating-point word of the loops (stroke_fraction=0.5) names the
                # signal it fixes, with the same meaning as on design --at
                word = word_value(plant, k, v, option) if check else None
                if word is not None:
                    k, v, value = word[0], f"{k}={v}", plant.check_value(word[0], word[1])
                else:
                    value = signal_value(plant, k, v, check)
                if k in out and out[k] != value:
                    raise SignalError(f"{option} {k} is given twice with different values "
                                      f"({typed[k]!r} and {v!r}); give it once")
                out[k], typed[k] = value, v
    return out


def operating_point(plant, args):
    """The operating point that --at/--free/--hold/--initial (and the ambient options,
    :func:`with_ambient`) ask for."""
    from linearize import operating_point_at

    at = with_ambient(plant, args, values(plant, args.at, "--at"), "--at")
    initial = initial_point(plant, getattr(args, "initial", None))
    kw = {"initial": initial} if initial is not None else {}
    return operating_point_at(plant, at, free=args.free, hold=args.hold, **kw)


# ---------------------------------------------------------------------------- ambient
#: the plant inputs an ambient day sets (through the ISA, plants.atmosphere)
AMBIENT_INPUTS = ("ambient_pressure", "ambient_temperature")
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def add_ambient_arguments(p, all_days: bool = False) -> None:
    """``--day NAME`` or ``--altitude`` with ``--ambient-temperature`` / ``--isa-offset``:
    the ambient, set on the plant's ``ambient_pressure`` and ``ambient_temperature``
    inputs through the ISA (:mod:`plants.atmosphere`). ``all_days``: ``--day all`` too
    (the studies that run every envelope day)."""
    names = [d.name for d in ENVELOPE_DAYS] + (["all"] if all_days else [])
    g = p.add_argument_group("ambient (ISA; sets ambient_pressure and ambient_temperature; "
                             "default: the plant's nominal inputs, ISA sea level)")
    g.add_argument("--day", choices=names,
                   help="a named envelope day: cold (-30 C), isa (+15 C), hot (+50 C) at "
                   "sea level, isa_3000m" + ("; all: the four" if all_days else ""))
    g.add_argument("--altitude", metavar="VALUE",
                   help="altitude 0-3000 m (ISA pressure; the ISA temperature unless one "
                   "of the next two is given), e.g. 3000, '1.5 km'")
    g.add_argument("--ambient-temperature", metavar="VALUE",
                   help="ambient temperature -30 C .. +50 C, e.g. '-30 C', '243.15 K'")
    g.add_argument("--isa-offset", metavar="VALUE",
                   help="temperature deviation from ISA at the altitude, e.g. '+20 K', "
                   "'-10 C'")


def _ambient_number(text: str, option: str, celsius_offset: float | None) -> float:
    """A temperature (``celsius_offset`` 273.15) or a temperature difference (0) typed
    with ``C`` or a pint unit (bare: K)."""
    import re

    m = re.fullmatch(rf"\s*({_NUMBER})\s*(?:C|°C|degC|deg_C|celsius)\s*", text, re.I)
    if m is not None:
        value = float(m.group(1)) + celsius_offset
    elif celsius_offset == 0.0 and re.fullmatch(rf"\s*{_NUMBER}\s*K?\s*", text):
        value = float(text.strip().rstrip("Kk"))  # a difference: 10 K = 10 C
    else:
        try:
            value = parse_typed_value(text, "K", "K")
        except ValueError as exc:
            raise SignalError(f"{option} {text[:60]}: {exc}") from None
    if not math.isfinite(value):
        raise SignalError(f"{option} {text[:60]}: not a finite temperature")
    return value


def ambient_from_args(args):
    """The ambient the command line asks for: an :class:`~plants.atmosphere.AmbientDay`,
    the tuple of every envelope day (``--day all``), or None (no ambient option: the
    plant's nominal inputs, ISA sea level). Checked before any computation.

    Raises
    ------
    plants.errors.SignalError
        A contradiction (``--day`` with ``--altitude``..., a temperature and an offset),
        a value out of the modelled 0-3000 m, -30..+50 C, a bad unit.
    """
    if hasattr(args, "_ambient"):
        return args._ambient
    day = getattr(args, "day", None)
    alt, temp, off = (getattr(args, k, None) for k in ("altitude", "ambient_temperature",
                                                         "isa_offset"))
    given = [o for o, v in (("--altitude", alt), ("--ambient-temperature", temp),
                            ("--isa-offset", off)) if v is not None]
    result = None
    if day is not None and given:
        raise SignalError(f"--day {day} and {given[0]}: give a named day or the altitude "
                          f"and temperature, not both")
    if day == "all":
        result = tuple(ENVELOPE_DAYS)
    elif day is not None:
        result = next(d for d in ENVELOPE_DAYS if d.name == day)
    elif given:
        if temp is not None and off is not None:
            raise SignalError("--ambient-temperature and --isa-offset: give the "
                              "temperature or its offset from ISA, not both")
        altitude = 0.0
        if alt is not None:
            try:
                altitude = parse_typed_value(alt, "m", "m")
            except ValueError as exc:
                raise SignalError(f"--altitude {alt[:60]}: {exc}") from None
        kw = {}
        if temp is not None:
            kw["temperature"] = _ambient_number(temp, "--ambient-temperature", 273.15)
        if off is not None:
            kw["offset"] = _ambient_number(off, "--isa-offset", 0.0)
        try:
            result = ambient_day("custom", altitude=altitude, **kw)
        except ParameterError as exc:
            raise SignalError(f"{' '.join(given)}: {exc}") from None
    args._ambient = result
    return result


def with_ambient(plant, args, fixed: dict, option: str) -> dict:
    """``fixed`` (SI values of ``option``) with the ambient inputs of the ambient options
    added; unchanged without one. Refused (SignalError): a plant without ambient inputs,
    ``--day all`` outside a study, and an ambient input also given in ``option``."""
    amb = ambient_from_args(args)
    if amb is None:
        return fixed
    if not isinstance(amb, AmbientDay):
        raise SignalError("--day all: only the studies run every day (static --study); "
                          "give one day")
    if not all(n in plant.input_names for n in AMBIENT_INPUTS):
        raise SignalError(f"ambient options: plant {plant.name!r} has no ambient inputs "
                          f"({', '.join(AMBIENT_INPUTS)})")
    both = [n for n in AMBIENT_INPUTS if n in fixed]
    if both:
        raise SignalError(f"{option} {both[0]}=... and the ambient options both set the "
                          f"ambient; give it once")
    return {**fixed, **amb.inputs()}


def ambient_json(plant, op, args) -> dict:
    """``{"ambient": {...}}`` for a plant with ambient inputs: the day (name, altitude,
    ISA offset) when an ambient option gave one, and the ambient pressure [Pa] and
    temperature [K] of the operating point ``op``; ``{}`` for other plants."""
    if not all(n in plant.input_names for n in AMBIENT_INPUTS):
        return {}
    amb = ambient_from_args(args)
    out = {"day": None, "altitude_m": None, "isa_offset_K": None}
    if isinstance(amb, AmbientDay):
        out = {"day": amb.name, "altitude_m": amb.altitude, "isa_offset_K": amb.offset}
    out.update(pressure_Pa=float(op.input("ambient_pressure")),
               temperature_K=float(op.input("ambient_temperature")))
    return {"ambient": out}


def marks(args) -> dict:
    """``{"out_of_range": [...]}`` when --allow-out-of-range let values through."""
    marks = out_of_range(args)
    return {"out_of_range": marks} if marks else {}


def marked(data: dict, args) -> dict:
    """``data`` with ``"out_of_range"`` when --allow-out-of-range let values through."""
    marks = out_of_range(args)
    return dict(data, out_of_range=marks) if marks else data


def point_json(plant, op) -> dict:
    """An operating point as JSON (SI), with its units."""
    d = op.as_dict()
    d["units"] = {s.name: s.unit for s in (*plant.states, *plant.inputs, *plant.outputs)}
    return d


def model_json(plant, sys, op) -> dict:
    """A linear model as JSON: A, B, C, D, signal names, operating point, units (SI)."""
    import numpy as np

    pt = point_json(plant, op)
    return {
        "plant": plant.name,
        "A": np.asarray(sys.A).tolist(),
        "B": np.asarray(sys.B).tolist(),
        "C": np.asarray(sys.C).tolist(),
        "D": np.asarray(sys.D).tolist(),
        "states": list(sys.state_labels),
        "inputs": list(sys.input_labels),
        "outputs": list(sys.output_labels),
        "operating_point": {k: pt[k] for k in ("states", "inputs", "outputs", "derivatives",
                                                "residual_norm", "iterations", "method")},
        "units": pt["units"],
    }


def cell(v, digits=4) -> str:
    """A table cell: ``v`` to ``digits`` significant digits, ``-`` for None."""
    return "-" if v is None else format_value(v, digits)


def print_fits(result) -> None:
    """Tables of a :class:`validation.compare.Comparison`."""
    rows = [{
        "record": r["record"], "output": r["output"], "unit": r["unit"],
        "NRMSE %": cell(r["nrmse_percent"], 3), "dev %": cell(r["deviation_percent"], 3),
        "speed meas": cell(r["speed_measured"]), "speed sim": cell(r["speed_simulated"]),
        "speed err %": cell(r["speed_error_percent"], 3),
        "settle meas s": cell(r["settling_measured"]),
        "settle sim s": cell(r["settling_simulated"]),
    } for r in result.fit_rows()]
    print(f"{result.plant.name} ({result.label}) against {len(result.records)} record(s); "
          f"speed in unit/s")
    print_table(rows, ["record", "output", "unit", "NRMSE %", "dev %", "speed meas",
                       "speed sim", "speed err %", "settle meas s", "settle sim s"])
    reps = result.repeat_rows()
    if reps:
        print("\nrepeats (pooled s_r; repeatability = t(0.975, n-1) s_r; ISO 5725 limit "
              "r = 2.77 s_r)")
        print_table([{
            "group": r["group"], "output": r["output"], "n": r["repeats"], "unit": r["unit"],
            "std": cell(r["std"]), "repeatability": cell(r["repeatability"]),
            "limit r": cell(r["repeatability_limit"]),
            "std % travel": cell(r["std_percent_travel"], 3)} for r in reps],
            ["group", "output", "n", "unit", "std", "repeatability", "limit r",
             "std % travel"])


def save_figures(figures, directory):
    """Save ``(stem, figure)`` pairs as PNG files in ``directory`` (atomically)."""
    for stem, fig in figures:
        save_figure(fig, Path(directory) / f"{stem}.png", confirm=False)
    confirm_written(directory, f"{len(figures)} figure(s)")
