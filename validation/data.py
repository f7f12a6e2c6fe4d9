"""Measured data in: records of time, inputs and outputs read from CSV (or any table
pandas reads), in SI, checked against a plant's signals.

A record is one test run: a time column, one column per measured input of the plant and
one per measured output, each named after the plant's signal with its unit in the header.
Constant test conditions (a supply pressure held by the rig) may be given as comment lines
instead of columns. Every problem is a :class:`~validation.errors.DataError` naming the file,
the column and the line.

File format (CSV; ``,``, ``;`` or tab separated; ``#`` starts a comment line)::

    # record: igv_37bar_0.1A_run01
    # group: igv_37bar_0.1A
    # supply_pressure: 37 bar
    time [s],current [A],piston_position [mm],pressure_a [bar]
    0.000,0.300,30.02,14.1
    0.002,0.300,29.98,14.2
    ...

- ``record`` names the record (default: the file's stem); ``group`` puts repeats of one
  test together (default: records whose inputs agree, see :func:`group_repeats`); any
  other ``key: value`` comment whose key is an input of the plant is a constant input
  (a quantity with its unit); other keys are kept as metadata.
- Header cells are ``name [unit]``: ``time`` and the names of the plant's inputs and
  outputs. The unit is required (``[]`` or ``[1]`` for a dimensionless signal) and is
  converted with pint; its dimension must be that of the signal.
- At least one input (column or comment) and one output; time strictly increasing; every
  cell a finite number; at least :data:`MIN_SAMPLES` rows.
"""

from __future__ import annotations

import codecs
import csv
import io
import itertools
import math
import os
import re
from array import array
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from plants.limits import MAX_RECORD_BYTES, MAX_RECORD_ROWS
from plants.ranges import check_value
from plants.suggest import did_you_mean
from plants.units import check_unit_text, from_si, parse_quantity, unit_registry

from .errors import DataError
from .files import atomic_write_text

__all__ = [
    "MIN_SAMPLES",
    "Record",
    "read_record",
    "read_records",
    "record_from_table",
    "write_record",
    "record_csv",
    "synthetic_record",
    "group_repeats",
    "noise_std",
]

#: Fewest samples a record may have.
MIN_SAMPLES = 10

_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[(.*)\])?\s*$")
_PANDAS_READERS = {".xlsx": "read_excel", ".xls": "read_excel", ".ods": "read_excel",
                   ".parquet": "read_parquet", ".feather": "read_feather",
                   ".json": "read_json", ".h5": "read_hdf", ".hdf5": "read_hdf",
                   ".pkl": "read_pickle", ".pickle": "read_pickle"}
_TEXT_SUFFIXES = (".csv", ".txt", ".dat", ".tsv", "")


@dataclass(frozen=True, eq=False)
class Record:
    """One measured test run, in SI.

    Attributes
    ----------
    name : str
        Record name (``# record:`` comment, or the file's stem).
    source : str
        Where it came from (path), for messages.
    time : ndarray
        Sample times [s], strictly increasing (not necessarily from 0).
    inputs : dict of str to ndarray
        Measured inputs of the plant, one value per sample (SI). Constant conditions
        given as comments are expanded to arrays.
    outputs : dict of str to ndarray
        Measured outputs (SI).
    units : dict of str to str
        The unit each column was given in (for tables and plots).
    metadata : dict of str to str
        Other ``key: value`` comments (``group`` among them).
    """

    name: str
    source: str
    time: np.ndarray
    inputs: Mapping[str, np.ndarray]
    outputs: Mapping[str, np.ndarray]
    units: Mapping[str, str] = field(default_factory=dict)
    metadata: Mapping[str, str] = field(default_factory=dict)

    @property
    def n_samples(self) -> int:
        return int(self.time.size)

    @property
    def duration(self) -> float:
        return float(self.time[-1] - self.time[0])

    @property
    def group(self) -> str | None:
        """The ``group`` comment, if the file gave one."""
        return self.metadata.get("group")

    def step_index(self) -> int:
        """Index of the first sample at which an input has moved away from its first value
        by more than 10 % of its range over the record (0 if no input moves): the instant
        of the test's step."""
        first = self.n_samples
        for values in self.inputs.values():
            span = float(np.max(values) - np.min(values))
            if span <= 1e-12 * max(1.0, float(np.max(np.abs(values)))):
                continue
            moved = np.flatnonzero(np.abs(values - values[0]) > 0.1 * span)
            if moved.size:
                first = min(first, int(moved[0]))
        return 0 if first == self.n_samples else first

    def step_time(self) -> float:
        """Time of :meth:`step_index` [s]."""
        return float(self.time[self.step_index()])

    def rest_value(self, output: str) -> float:
        """The output's value before the step: the mean of the samples before
        :meth:`step_index` (the first sample if the step is at the start). Averaging the
        rest window keeps measurement noise out of the initial condition."""
        y = self.outputs[output]
        k = self.step_index()
        return float(np.mean(y[:k])) if k > 0 else float(y[0])

    def __repr__(self):
        return (f"<Record {self.name!r}: {self.n_samples} samples over {self.duration:.4g} s; "
                f"inputs {', '.join(self.inputs)}; outputs {', '.join(self.outputs)}>")


# ------------------------------------------------------------------------- reading
def read_record(source, plant, *, name: str | None = None, ignore: Iterable[str] = (),
                min_samples: int = MIN_SAMPLES) -> Record:
    """Read one record for ``plant`` from a CSV file (or a table pandas reads).

    Parameters
    ----------
    source : str, Path or pandas.DataFrame
        A CSV/text file (read with the csv module); a file pandas reads (``.xlsx``,
        ``.parquet``, ``.feather``, ``.json``...; needs pandas); or a DataFrame whose
        column labels are ``name [unit]``.
    plant : plants.model.Plant
        The plant whose signals the columns name.
    name : str, optional
        Record name (default: the ``# record:`` comment, else the file's stem).
    ignore : iterable of str
        Column names (without unit) to skip, e.g. a rig temperature channel.
    min_samples : int
        Fewest rows accepted.

    Returns
    -------
    Record

    Raises
    ------
    DataError
        Naming the file, the column and the line: missing ``time``, input or output
        column; unknown or repeated column; missing, unknown or wrong-dimension unit;
        a cell that is not a finite number; non-increasing time; too few samples.
    """
    if _is_dataframe(source):
        label = name or "<DataFrame>"
        header = [str(c) for c in source.columns]
        rows = [list(r) for r in source.itertuples(index=False, name=None)]
        return record_from_table(plant, header, rows, source=label, name=name,
                                 ignore=ignore, min_samples=min_samples, first_line=None)
    path = Path(source)
    suffix = path.suffix.lower()
    if suffix in _PANDAS_READERS or suffix not in _TEXT_SUFFIXES:
        frame = _pandas_read(path, suffix)
        header = [str(c) for c in frame.columns]
        rows = [list(r) for r in frame.itertuples(index=False, name=None)]
        return record_from_table(plant, header, rows, source=str(path),
                                 name=name or path.stem, ignore=ignore,
                                 min_samples=min_samples, first_line=None)
    try:
        with open(path, "rb") as fh:
            # streamed: the rows become numbers as they are read, column by column, so a
            # long record never exists as a table of strings (docs/measured-data.md)
            meta, header, rows, first_line = _parse_csv_lines(_text_lines(fh, path),
                                                              str(path))
    except FileNotFoundError:
        raise DataError(f"{path}: no such data file") from None
    except IsADirectoryError:
        raise DataError(f"{path}: is a folder, not a data file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise DataError(f"{path}: cannot read ({exc})") from None
    return record_from_table(plant, header, rows, source=str(path),
                             name=name or meta.get("record") or path.stem, ignore=ignore,
                             min_samples=min_samples, first_line=first_line, metadata=meta)


def read_records(sources: Sequence, plant, **kw) -> list[Record]:
    """Read several records (repeats, conditions); see :func:`read_record`.

    Raises
    ------
    DataError
        As :func:`read_record`, and if no source is given or two records share a name.
    """
    if not sources:
        raise DataError("no data file given")
    records = [read_record(s, plant, **kw) for s in sources]
    seen: dict[str, str] = {}
    for r in records:
        if r.name in seen:
            raise DataError(f"{r.source}: record name {r.name!r} is also that of "
                            f"{seen[r.name]}; give each record its own '# record:' name")
        seen[r.name] = r.source
    return records


def _is_dataframe(obj) -> bool:
    return type(obj).__name__ == "DataFrame" and hasattr(obj, "columns")


def _pandas_read(path: Path, suffix: str):
    try:
        import pandas
    except ImportError:
        raise DataError(f"{path}: reading {suffix or 'this'} files needs pandas "
                        f"(pip install pandas), or save the table as CSV") from None
    reader = getattr(pandas, _PANDAS_READERS.get(suffix, "read_table"))
    if not path.exists():
        raise DataError(f"{path}: no such data file")
    try:
        return reader(path)
    except Exception as exc:  # pandas raises many types
        raise DataError(f"{path}: pandas cannot read it ({exc})") from None


#: bytes read from a record file at a time
_READ_BLOCK = 1 << 20


def _text_lines(fh, path):
    """The lines of a record file (binary ``fh``, UTF-8 with or without a byte-order
    mark), without their line breaks, read a block at a time: the lines ``str.splitlines``
    gives of the whole text. The size limit :data:`MAX_RECORD_BYTES` is checked before
    anything is read (a regular file) and while reading (anything else)."""
    try:
        size = os.fstat(fh.fileno()).st_size
    except (OSError, AttributeError, io.UnsupportedOperation):
        size = 0
    if size > MAX_RECORD_BYTES:
        raise DataError(f"{path}: larger than {MAX_RECORD_BYTES} bytes, the limit of a "
                        f"record file (plants/limits.py)")
    decoder = codecs.getincrementaldecoder("utf-8-sig")()
    carry, total = "", 0
    while True:
        block = fh.read(_READ_BLOCK)
        total += len(block)
        if total > MAX_RECORD_BYTES:
            raise DataError(f"{path}: larger than {MAX_RECORD_BYTES} bytes, the limit of a "
                            f"record file (plants/limits.py)")
        text = carry + decoder.decode(block, final=not block)
        if not block:
            yield from text.splitlines()
            return
        lines = text.splitlines(keepends=True)
        carry = ""
        # the last line may go on in the next block (and a "\r" be half of a "\r\n")
        if lines and (len(lines[-1].splitlines()[0]) == len(lines[-1])
                      or lines[-1].endswith("\r")):
            carry = lines.pop()
        for line in lines:
            yield line.splitlines()[0]


def _parse_csv_lines(lines, source: str):
    """Split comment metadata, header and rows of the lines of a CSV file; the rows are
    returned as :class:`_NumberColumns` (numbers by column, with the file line of every
    row for messages), so that a long record is never held as strings."""
    lines = iter(lines)
    meta: dict[str, str] = {}
    k = 0
    line = next(lines, None)
    while line is not None and (not line.strip() or line.lstrip().startswith("#")):
        body = line.lstrip().lstrip("#").strip()
        m = re.match(r"^([A-Za-z_][A-Za-z0-9_ ]*?)\s*[:=]\s*(.*)$", body)
        if m:
            meta[m.group(1).strip()] = m.group(2).strip()
        k += 1
        line = next(lines, None)
    if line is None:
        raise DataError(f"{source}: no header line (expected e.g. 'time [s],current [A],...')")
    header_line = line
    delimiter = max(",;\t", key=header_line.count)
    if header_line.count(delimiter) == 0:
        delimiter = ","
    reader = csv.reader(itertools.chain([header_line], lines), delimiter=delimiter)
    try:
        header = [c.strip() for c in next(reader)]
    except csv.Error as exc:
        raise DataError(f"{source}: line {k + 1}: not CSV ({exc})") from None
    table = _NumberColumns(len(header))
    for j, row in enumerate(_rows(reader, source, k)):
        line = k + 2 + j
        if not row or all(not c.strip() for c in row) or row[0].lstrip().startswith("#"):
            continue
        if len(row) != len(header):
            raise DataError(f"{source}: line {line}: {len(row)} cells for {len(header)} "
                            f"columns")
        table.add(row, line)
        if len(table) > MAX_RECORD_ROWS:
            raise DataError(f"{source}: more than {MAX_RECORD_ROWS} rows, the limit of a "
                            f"record (plants/limits.py)")
    return meta, header, table, table.lines


class _NumberColumns:
    """The rows of a CSV file as numbers, column by column (8 bytes a cell instead of a
    string object): each column's values, its first cell that is not a finite number
    (``(row, cell text, value or None)``, reported only if the column is used, as the
    table of strings would be) and the file line of every row."""

    def __init__(self, ncols: int):
        self.columns = [array("d") for _ in range(ncols)]
        self.first_bad: list = [None] * ncols
        self.lines = array("q")

    def __len__(self) -> int:
        return len(self.lines)

    def add(self, row, line: int) -> None:
        j = len(self.lines)
        self.lines.append(line)
        for c, cell in enumerate(row):
            try:
                v = float(cell.strip())
            except ValueError:
                v = None
            if v is None or not math.isfinite(v):
                if self.first_bad[c] is None:
                    self.first_bad[c] = (j, cell, v)
                v = math.nan
            self.columns[c].append(v)

    def column(self, c: int) -> tuple[np.ndarray, tuple | None]:
        return np.frombuffer(self.columns[c], dtype=float).copy(), self.first_bad[c]


def _rows(reader, source: str, k: int):
    """The rows of a csv reader, a malformed line named (rows are read one at a time, so
    the row limit is checked before the table is held)."""
    while True:
        try:
            yield next(reader)
        except StopIteration:
            return
        except csv.Error as exc:
            raise DataError(f"{source}: line {k + 1 + reader.line_num}: not CSV ({exc})") \
                from None


def record_from_table(plant, header: Sequence[str], rows: Sequence[Sequence], *,
                      source: str, name: str | None = None, ignore: Iterable[str] = (),
                      min_samples: int = MIN_SAMPLES, first_line=None,
                      metadata: Mapping[str, str] | None = None) -> Record:
    """Build a :class:`Record` from a header of ``name [unit]`` cells and rows of cells.

    ``first_line`` is the list of file line numbers of the rows (for messages), or None
    for a table without lines (rows are then named by their 0-based index).
    """
    ignore = set(ignore)
    meta = dict(metadata or {})

    def where(j: int) -> str:
        if first_line is None:
            return f"row {j}"
        return f"line {first_line[j]}"

    columns: list[tuple[int, str, str, str]] = []  # (index, name, kind, unit)
    seen: set[str] = set()
    for c, cell in enumerate(header):
        m = _HEADER.match(cell)
        if not m:
            raise DataError(f"{source}: column {c + 1} header {cell!r} is not 'name [unit]'")
        col, unit = m.group(1), m.group(2)
        if col in ignore:
            continue
        if col in seen:
            raise DataError(f"{source}: column {col!r} appears twice")
        seen.add(col)
        kind, sig_unit = _column_kind(plant, col, source)
        unit = _check_unit(col, unit, sig_unit, source)
        columns.append((c, col, kind, unit))
    if not any(kind == "time" for _, _, kind, _ in columns):
        raise DataError(f"{source}: missing column 'time' (header e.g. 'time [s]')")
    constants = {}
    for key, value in list(meta.items()):
        if key in plant.input_names:
            if key in seen:
                raise DataError(f"{source}: input {key!r} is given both as a column and as "
                                f"a '# {key}:' comment")
            sig = plant.inputs[plant.input_index(key)]
            try:
                constants[key] = parse_quantity(value, sig.unit)
            except ValueError as exc:
                raise DataError(f"{source}: comment '# {key}: {value[:60]}': {exc}") from None
            check_value(key, constants[key], sig.low, sig.high, sig.unit, sig.display_unit,
                        kind="input", where=f"{source}: comment '# {key}'", error=DataError)
            meta.pop(key)
    if not any(kind == "output" for _, _, kind, _ in columns):
        raise DataError(f"{source}: missing output column: give at least one of the "
                        f"plant's outputs ({', '.join(plant.output_names[:6])}, ...)")
    if not constants and not any(kind == "input" for _, _, kind, _ in columns):
        raise DataError(f"{source}: missing input column: give at least one of "
                        f"{', '.join(plant.input_names)} (a column or a '# name: value' "
                        f"comment)")
    n = len(rows)
    if n < min_samples:
        raise DataError(f"{source}: {n} samples, at least {min_samples} needed")
    # the replay and the fit stream a record in chunks (validation.compare.REPLAY_CHUNK
    # samples), so what a row costs is its own columns, not the plant's signals
    if n > MAX_RECORD_ROWS:
        raise DataError(f"{source}: {n} samples; at most {MAX_RECORD_ROWS} rows of a "
                        f"record (plants/limits.py)")
    values: dict[str, np.ndarray] = {}
    for c, col, _kind, unit in columns:
        if isinstance(rows, _NumberColumns):  # a CSV file, read as numbers already
            raw, bad = rows.column(c)
            if bad is not None:
                j, cell, v = bad
                if v is None:
                    raise DataError(f"{source}: column {col!r}, {where(j)}: {cell!r} is "
                                    f"not a number")
                raise DataError(f"{source}: column {col!r}, {where(j)}: value is "
                                f"{'missing (NaN)' if np.isnan(v) else 'infinite'}")
        else:
            raw = np.empty(n)
            for j, row in enumerate(rows):
                cell = row[c]
                try:
                    v = float(cell.strip()) if isinstance(cell, str) else float(cell)
                except (TypeError, ValueError):
                    raise DataError(f"{source}: column {col!r}, {where(j)}: {cell!r} is "
                                    f"not a number") from None
                if not np.isfinite(v):
                    raise DataError(f"{source}: column {col!r}, {where(j)}: value is "
                                    f"{'missing (NaN)' if np.isnan(v) else 'infinite'}")
                raw[j] = v
        values[col] = _to_si_array(raw, unit, _column_kind(plant, col, source)[1])
        if not np.all(np.isfinite(values[col])):
            j = int(np.flatnonzero(~np.isfinite(values[col]))[0])
            raise DataError(f"{source}: column {col!r}, {where(j)}: {raw[j]:.6g} {unit} is "
                            f"not finite in SI")
        if _kind == "input":
            _check_input_range(plant, col, values[col], source, where)
    t = values.pop("time")
    steps = np.diff(t)
    if np.any(steps <= 0):
        j = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise DataError(f"{source}: column 'time', {where(j)}: time {t[j]:.6g} s does not "
                        f"increase (previous {t[j - 1]:.6g} s)")
    inputs = {k: values[k] for _, k, kind, _ in columns if kind == "input"}
    for k, v in constants.items():
        inputs[k] = np.full(n, v)
    outputs = {k: values[k] for _, k, kind, _ in columns if kind == "output"}
    units = {k: u for _, k, _, u in columns}
    for k in constants:
        units[k] = plant.inputs[plant.input_index(k)].display_unit
    return Record(name=name or Path(source).stem, source=source, time=t, inputs=inputs,
                  outputs=outputs, units=units, metadata=meta)


def _check_input_range(plant, col: str, values: np.ndarray, source: str, where) -> None:
    """A measured input must lie in its declared range (a record with 50 A for a 0-1 A
    driver is refused, naming the line), unless a deliberate study lets it through
    (:func:`plants.ranges.allow_out_of_range`)."""
    sig = plant.inputs[plant.input_index(col)]
    lo = -np.inf if sig.low is None else sig.low
    hi = np.inf if sig.high is None else sig.high
    out = (values < lo) | (values > hi)
    if out.any():
        j = int(np.flatnonzero(out)[0])
        check_value(col, float(values[j]), sig.low, sig.high, sig.unit, sig.display_unit,
                    kind="input", where=f"{source}: column {col!r}, {where(j)}",
                    error=DataError)


def _column_kind(plant, col: str, source: str) -> tuple[str, str]:
    if col == "time":
        return "time", "s"
    if col in plant.input_names:
        return "input", plant.inputs[plant.input_index(col)].unit
    if col in plant.output_names:
        return "output", plant.outputs[plant.output_index(col)].unit
    names = ["time"] + plant.input_names + plant.output_names
    hint = did_you_mean(col, names)
    raise DataError(f"{source}: unknown column {col!r}{hint}; columns are 'time', the "
                    f"plant's inputs ({', '.join(plant.input_names)}) and outputs "
                    f"({', '.join(plant.output_names[:6])}, ...), or skip it with ignore")


def _check_unit(col: str, unit: str | None, si_unit: str, source: str) -> str:
    dimensionless = unit_registry().Unit(si_unit).dimensionless if si_unit else True
    if unit is None:
        if dimensionless:
            return ""
        raise DataError(f"{source}: column {col!r}: give its unit in the header, e.g. "
                        f"'{col} [{si_unit}]'")
    unit = unit.strip()
    try:
        check_unit_text(unit)
    except ValueError as exc:
        raise DataError(f"{source}: column {col!r}: {exc}") from None
    if unit in ("", "1", "-"):
        if dimensionless:
            return ""
        raise DataError(f"{source}: column {col!r}: unit [{unit}] is dimensionless, "
                        f"expected a unit of {si_unit}")
    try:
        parse_quantity(f"1 {unit}", si_unit or "dimensionless")
    except ValueError as exc:
        reason = str(exc).replace("'1 ", "'")
        raise DataError(f"{source}: column {col!r}: unit [{unit}]: {reason}") from None
    return unit


def _to_si_array(values: np.ndarray, unit: str, si_unit: str) -> np.ndarray:
    if not unit or unit == si_unit:
        return values.astype(float)
    with np.errstate(over="ignore", invalid="ignore"):
        ureg = unit_registry()
        return np.asarray(ureg.Quantity(values, ureg.Unit(unit)).to(
            ureg.Unit(si_unit)).magnitude, dtype=float)


# ------------------------------------------------------------------------- writing
def record_csv(record: Record, plant) -> str:
    """CSV text of ``record`` in the format :func:`read_record` reads: metadata comments,
    time in s, every signal in the plant's display unit."""
    buf = io.StringIO()
    buf.write(f"# record: {record.name}\n")
    for k, v in record.metadata.items():
        if k != "record":
            buf.write(f"# {k}: {v}\n")
    cols = [("time", "s", record.time)]
    for k, v in record.inputs.items():
        sig = plant.inputs[plant.input_index(k)]
        cols.append((k, sig.display_unit, _from_si_array(v, sig.unit, sig.display_unit)))
    for k, v in record.outputs.items():
        sig = plant.outputs[plant.output_index(k)]
        cols.append((k, sig.display_unit, _from_si_array(v, sig.unit, sig.display_unit)))
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow([f"{k} [{u}]" for k, u, _ in cols])
    for row in zip(*[c[2] for c in cols]):
        writer.writerow([f"{v:.10g}" for v in row])
    return buf.getvalue()


def write_record(path, record: Record, plant) -> Path:
    """Write ``record`` as CSV (see :func:`record_csv`), atomically: a failure leaves no
    half-written file."""
    return atomic_write_text(path, record_csv(record, plant))


def _from_si_array(values, si_unit: str, unit: str) -> np.ndarray:
    if unit == si_unit:
        return np.asarray(values, dtype=float)
    return np.array([from_si(float(v), si_unit, unit) for v in values])


# ---------------------------------------------------------------------- synthetic
def synthetic_record(plant, t, inputs: Mapping, *, x0=None, outputs: Sequence[str] = (),
                     noise: Mapping[str, float] | None = None, seed: int | None = 0,
                     name: str = "synthetic", metadata: Mapping[str, str] | None = None
                     ) -> Record:
    """A record produced by ``plant`` itself: simulate, then add white measurement noise.

    For tests and examples (a "rig" whose truth is known): build the plant with
    perturbed parameters, give the step inputs, and read the record back like a measured
    one.

    Parameters
    ----------
    plant : plants.model.Plant
    t : array_like
        Sample times [s].
    inputs : mapping
        ``input name -> constant or array over t`` (SI); these are the record's inputs.
    x0 : optional
        Initial state or operating point (see :meth:`plants.model.Plant.simulate`).
    outputs : sequence of str
        Outputs to record (default: the first output).
    noise : mapping, optional
        ``output name -> standard deviation`` (SI) of Gaussian noise added to it.
    seed : int, optional
        Random seed (reproducible records).
    name : str
    metadata : mapping, optional

    Returns
    -------
    Record
    """
    t = np.asarray(t, dtype=float)
    outputs = list(outputs) or [plant.output_names[0]]
    response = plant.simulate(t, inputs=dict(inputs), x0=x0)
    rng = np.random.default_rng(seed)
    measured = {}
    for k in outputs:
        y = response.outputs[plant.output_index(k)].copy()
        sigma = float((noise or {}).get(k, 0.0))
        if sigma > 0:
            y = y + rng.normal(0.0, sigma, y.size)
        measured[k] = y
    ins = {k: np.broadcast_to(np.asarray(v, dtype=float), t.shape).copy()
           for k, v in inputs.items()}
    for k in (noise or {}):
        if k not in outputs:
            raise DataError(f"synthetic record {name!r}: noise given for {k!r}, which is not "
                            f"among the recorded outputs")
    units = {"time": "s"}
    units.update({k: plant.inputs[plant.input_index(k)].display_unit for k in ins})
    units.update({k: plant.outputs[plant.output_index(k)].display_unit for k in measured})
    return Record(name=name, source=f"<synthetic {name}>", time=t, inputs=ins,
                  outputs=measured, units=units, metadata=dict(metadata or {}))


# ------------------------------------------------------------------------ repeats
def group_repeats(records: Sequence[Record], rtol: float = 0.02) -> dict[str, list[Record]]:
    """Group repeats of one test.

    Records with a ``group`` comment are grouped by it. The others are grouped when they
    measure the same signals and their inputs agree, before and after the step, within
    ``rtol`` of each input's range (or of its magnitude); such a group is named after its
    first record.

    Returns
    -------
    dict of str to list of Record
        Group name -> its records, in the order given; single records form groups of one.
    """
    groups: dict[str, list[Record]] = {}
    signatures: list[tuple[str, tuple, np.ndarray, np.ndarray]] = []
    for r in records:
        if r.group:
            groups.setdefault(r.group, []).append(r)
            continue
        keys = (tuple(sorted(r.inputs)), tuple(sorted(r.outputs)))
        first = np.array([r.inputs[k][0] for k in keys[0]])
        last = np.array([r.inputs[k][-1] for k in keys[0]])
        for gname, gkeys, gfirst, glast in signatures:
            tol = rtol * np.maximum(np.maximum(np.abs(gfirst), np.abs(glast)), 1e-12)
            if (gkeys == keys and np.all(np.abs(first - gfirst) <= tol)
                    and np.all(np.abs(last - glast) <= tol)):
                groups[gname].append(r)
                break
        else:
            signatures.append((r.name, keys, first, last))
            groups[r.name] = [r]
    return groups


def noise_std(values: np.ndarray) -> float:
    """Standard deviation of white measurement noise on a sampled signal, estimated
    robustly from second differences.

    Notes
    -----
    For white noise of variance :math:`\\sigma^2` the second difference
    :math:`d_k = y_{k+1} - 2y_k + y_{k-1}` has variance :math:`6\\sigma^2`, while a
    smooth signal sampled finely contributes almost nothing; the median absolute
    deviation makes the estimate insensitive to the few samples at a step or a seat
    impact: :math:`\\hat\\sigma = 1.4826\\,\\mathrm{MAD}(d)/\\sqrt 6`.
    """
    y = np.asarray(values, dtype=float)
    if y.size < 5:
        return 0.0
    d = y[2:] - 2.0 * y[1:-1] + y[:-2]
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / np.sqrt(6.0))


def measured_outputs(records, outputs=None) -> list[str]:
    """The outputs measured by any of ``records`` (in order of appearance), or ``outputs``
    checked against them (a :class:`DataError` names one no record measures)."""
    have = []
    for r in records:
        for k in r.outputs:
            if k not in have:
                have.append(k)
    if outputs is None:
        return have
    for k in outputs:
        if k not in have:
            raise DataError(f"output {k!r} is not measured by any record; measured: "
                            f"{', '.join(have)}")
    return list(outputs)
