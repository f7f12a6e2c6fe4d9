"""Parameter sets: declared once, loaded from TOML with units, checked, frozen.

A plant's parameters are a frozen dataclass whose fields are declared with
:func:`parameter`: SI unit, display unit, description and admissible range. Values come
from TOML files shipped in ``plants/data`` (or the user's own), each value optionally
carrying a unit (``"37 bar"``) and a provenance (``seed``, ``public``, ``assumed``,
``derived``, ``calibrated``). The declaration is the single source of the documentation
tables, the ``turboctl params`` listing and the report.

File format::

    [meta]
    plant = "ehsa"
    description = "IGV electrohydraulic servo actuator"

    [parameters]
    supply_pressure = { value = "37 bar", provenance = "seed", source = "sec. 5.4, Figs 16-17" }
    piston_mass = "2.5 kg"          # provenance 'user' when none is given

A bare number is read in the field's SI unit.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from .errors import ParameterError
from .units import format_value, from_si, parse_quantity

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "parameter",
    "ParameterSpec",
    "ParameterSet",
    "CompositeParameters",
    "PROVENANCES",
    "read_toml",
    "data_path",
]

PROVENANCES = ("seed", "public", "assumed", "derived", "calibrated", "user")


@dataclass(frozen=True)
class ParameterSpec:
    """The declaration of one parameter (one dataclass field)."""

    name: str
    unit: str
    description: str
    display_unit: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False

    def check(self, value: float) -> str | None:
        """Return the reason ``value`` is not admissible, or None."""
        if not math.isfinite(value):
            return "value is not finite"
        if self.low is not None:
            if self.low_open and not value > self.low:
                return f"must be > {format_value(self.low)} {self.unit}"
            if not self.low_open and not value >= self.low:
                return f"must be >= {format_value(self.low)} {self.unit}"
        if self.high is not None:
            if self.high_open and not value < self.high:
                return f"must be < {format_value(self.high)} {self.unit}"
            if not self.high_open and not value <= self.high:
                return f"must be <= {format_value(self.high)} {self.unit}"
        return None

    def range_text(self) -> str:
        lo = "" if self.low is None else ("(" if self.low_open else "[") + format_value(self.low)
        hi = "" if self.high is None else format_value(self.high) + (")" if self.high_open else "]")
        if not lo and not hi:
            return "any"
        return f"{lo or '(-inf'}, {hi or 'inf)'}"


def parameter(
    unit: str,
    description: str,
    *,
    display: str | None = None,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    positive: bool = False,
):
    """Declare a parameter field of a :class:`ParameterSet`.

    Parameters
    ----------
    unit : str
        SI unit the value is stored in (pint syntax, e.g. ``"Pa"``, ``"m**3/s"``).
    description : str
        What the parameter is, in a few words.
    display : str, optional
        Unit shown in tables and accepted as the natural unit (default: ``unit``).
    low, high : float, optional
        Admissible range in SI; ``low_open``/``high_open`` make the bound strict.
    positive : bool
        Shorthand for ``low=0, low_open=True`` (volumes, masses, areas, stiffnesses).
    """
    if positive:
        low, low_open = 0.0, True
    spec = dict(
        unit=unit,
        description=description,
        display_unit=display or unit,
        low=low,
        high=high,
        low_open=low_open,
        high_open=high_open,
    )
    return field(metadata={"turboctl": spec})


def data_path(file_name: str) -> Path:
    """Path of a file shipped in ``plants/data``."""
    from importlib import resources

    return Path(str(resources.files("plants") / "data" / file_name))


def read_toml(path: str | Path) -> dict:
    """Read a TOML file, turning syntax and IO errors into :class:`ParameterError`."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ParameterError(f"{path}: no such parameter file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: not valid TOML ({exc})") from None


@dataclass(frozen=True, kw_only=True)
class ParameterSet:
    """Base class of every plant's parameter dataclass.

    Subclasses are ``@dataclass(frozen=True, kw_only=True)`` with fields declared by
    :func:`parameter`. Instances are immutable; :meth:`replace` returns a modified copy.
    """

    provenance: Mapping[str, tuple[str, str]] = field(
        default_factory=dict, compare=False, repr=False
    )

    # ----------------------------------------------------------------- declaration
    @classmethod
    def specs(cls) -> list[ParameterSpec]:
        """The declared parameters, in declaration order."""
        return [
            ParameterSpec(name=f.name, **f.metadata["turboctl"])
            for f in dataclasses.fields(cls)
            if "turboctl" in f.metadata
        ]

    @classmethod
    def names(cls) -> list[str]:
        return [s.name for s in cls.specs()]

    @classmethod
    def spec(cls, name: str) -> ParameterSpec:
        for s in cls.specs():
            if s.name == name:
                return s
        raise ParameterError(f"unknown parameter {name!r} for {cls.__name__}")

    # --------------------------------------------------------------------- loading
    @classmethod
    def from_toml(cls, path: str | Path):
        """Load a complete parameter set from a TOML file."""
        doc = read_toml(path)
        return cls.from_mapping(_parameter_table(doc, path), source=str(path), complete=True)

    @classmethod
    def from_mapping(cls, mapping: Mapping, source: str = "<mapping>", complete: bool = True,
                     base: ParameterSet | None = None):
        """Build a parameter set from ``name -> value`` (values may carry units).

        Parameters
        ----------
        mapping : Mapping
            ``name -> value``, where value is a number (SI), a quantity string, or a
            table ``{value = ..., provenance = ..., source = ...}``.
        source : str
            Name of the file or origin, used in error messages.
        complete : bool
            Whether every declared parameter must be given (False with ``base``).
        base : ParameterSet, optional
            Values not in ``mapping`` are taken from here.
        """
        specs = {s.name: s for s in cls.specs()}
        unknown = [k for k in mapping if k not in specs]
        if unknown:
            close = _closest(unknown[0], specs)
            hint = f" (did you mean {close!r}?)" if close else ""
            raise ParameterError(f"{source}: unknown parameter {unknown[0]!r}{hint}")
        values: dict[str, float] = {}
        provenance: dict[str, tuple[str, str]] = dict(base.provenance) if base else {}
        for name, raw in mapping.items():
            spec = specs[name]
            prov, note = ("user", source)
            if isinstance(raw, Mapping):
                extra = set(raw) - {"value", "provenance", "source"}
                if "value" not in raw or extra:
                    raise ParameterError(
                        f"{source}: key {name!r}: a table needs 'value' and may have only "
                        f"'provenance' and 'source'"
                    )
                prov = str(raw.get("provenance", "user"))
                note = str(raw.get("source", ""))
                if prov not in PROVENANCES:
                    raise ParameterError(
                        f"{source}: key {name!r}: provenance {prov!r} is not one of "
                        f"{', '.join(PROVENANCES)}"
                    )
                raw = raw["value"]
            try:
                value = parse_quantity(raw, spec.unit)
            except ValueError as exc:
                raise ParameterError(f"{source}: key {name!r}: {exc}") from None
            reason = spec.check(value)
            if reason:
                raise ParameterError(
                    f"{source}: key {name!r} = {raw!r}: {reason}"
                )
            values[name] = value
            provenance[name] = (prov, note)
        if base is not None:
            for name in specs:
                values.setdefault(name, getattr(base, name))
        missing = [n for n in specs if n not in values]
        if missing and complete:
            raise ParameterError(f"{source}: missing parameter {missing[0]!r}"
                                 + (f" and {len(missing) - 1} more" if len(missing) > 1 else ""))
        obj = cls(provenance=provenance, **values)
        obj._check_consistency(source)
        return obj

    def _check_consistency(self, source: str) -> None:
        """Cross-parameter checks; subclasses raise ParameterError naming the keys."""

    def replace(self, overrides: Mapping | None = None, source: str = "<overrides>", **kw):
        """A copy with some values replaced (values may carry units)."""
        merged = dict(overrides or {})
        merged.update(kw)
        return type(self).from_mapping(merged, source=source, complete=False, base=self)

    # ------------------------------------------------------------------ numerics
    def vector(self) -> np.ndarray:
        """Values in declaration order, SI."""
        return np.array([getattr(self, n) for n in self.names()], dtype=float)

    @classmethod
    def symbolic(cls):
        """An instance whose fields are CasADi symbols, and the stacked symbol vector."""
        names = cls.names()
        vec = ca.SX.sym("p", len(names))
        obj = object.__new__(cls)
        for i, n in enumerate(names):
            object.__setattr__(obj, n, vec[i])
        object.__setattr__(obj, "provenance", {})
        return obj, vec

    # ------------------------------------------------------------------- listing
    def table(self) -> list[dict]:
        """One row a parameter: name, value (display unit), unit, provenance, source."""
        rows = []
        for s in self.specs():
            value = getattr(self, s.name)
            prov, note = self.provenance.get(s.name, ("user", ""))
            rows.append(
                dict(
                    name=s.name,
                    value=from_si(value, s.unit, s.display_unit),
                    unit=s.display_unit,
                    si_value=value,
                    si_unit=s.unit,
                    provenance=prov,
                    source=note,
                    description=s.description,
                    range=s.range_text(),
                )
            )
        return rows


class CompositeParameters:
    """The parameters of a coupled plant: one :class:`ParameterSet` per named part.

    Subclasses set :attr:`PARTS`, ``part name -> (ParameterSet class, shipped file)``.
    A TOML file for a composite has one table per part; each table overrides that part's
    shipped set (``[fcu] pump_displacement = "2 cm^3"``). Keys elsewhere are addressed
    as ``part.name`` (``replace({"igv.supply_pressure": "15 bar"})``).
    """

    PARTS: dict[str, tuple[type[ParameterSet], str]] = {}

    def __init__(self, parts: Mapping[str, ParameterSet]):
        missing = [k for k in self.PARTS if k not in parts]
        if missing:
            raise ParameterError(f"{type(self).__name__}: missing part {missing[0]!r}")
        self.parts = {k: parts[k] for k in self.PARTS}

    def __getattr__(self, name):
        parts = self.__dict__.get("parts", {})
        if name in parts:
            return parts[name]
        raise AttributeError(name)

    @classmethod
    def defaults(cls):
        return cls({k: pcls.from_toml(data_path(f)) for k, (pcls, f) in cls.PARTS.items()})

    @classmethod
    def from_toml(cls, path: str | Path):
        doc = read_toml(path)
        unknown = set(doc) - set(cls.PARTS) - {"meta"}
        if unknown:
            raise ParameterError(f"{path}: unknown part {sorted(unknown)[0]!r}; parts: "
                                 f"{', '.join(cls.PARTS)}")
        base = cls.defaults()
        return cls({k: base.parts[k].replace(doc.get(k, {}), source=f"{path} [{k}]")
                    for k in cls.PARTS})

    def _split_key(self, key: str) -> tuple[str, str]:
        part, _, name = key.partition(".")
        if not name or part not in self.parts:
            raise ParameterError(f"parameter {key!r}: address a coupled plant's parameters as "
                                 f"part.name with part one of {', '.join(self.parts)}")
        return part, name

    def spec(self, key: str) -> ParameterSpec:
        part, name = self._split_key(key)
        return type(self.parts[part]).spec(name)

    def names(self) -> list[str]:
        return [f"{k}.{n}" for k, pset in self.parts.items() for n in pset.names()]

    def replace(self, overrides: Mapping | None = None, source: str = "<overrides>", **kw):
        merged = dict(overrides or {})
        merged.update(kw)
        grouped: dict[str, dict] = {k: {} for k in self.parts}
        for key, value in merged.items():
            part, name = self._split_key(key)
            grouped[part][name] = value
        return type(self)({k: (pset.replace(grouped[k], source=source) if grouped[k] else pset)
                           for k, pset in self.parts.items()})

    def vector(self) -> np.ndarray:
        return np.concatenate([pset.vector() for pset in self.parts.values()])

    def symbolic(self):
        """A namespace of symbolic parts and the stacked symbol vector."""
        from types import SimpleNamespace

        syms, vecs = {}, []
        for k, pset in self.parts.items():
            obj, vec = type(pset).symbolic()
            syms[k] = obj
            vecs.append(vec)
        return SimpleNamespace(**syms), ca.vertcat(*vecs)

    def table(self) -> list[dict]:
        rows = []
        for k, pset in self.parts.items():
            for row in pset.table():
                rows.append(dict(row, name=f"{k}.{row['name']}"))
        return rows


def _parameter_table(doc: Mapping, path) -> Mapping:
    if "parameters" in doc:
        table = doc["parameters"]
        others = set(doc) - {"parameters", "meta"}
        if others:
            raise ParameterError(f"{path}: unknown top-level key {sorted(others)[0]!r}")
        return table
    return {k: v for k, v in doc.items() if k != "meta"}


def _closest(name: str, candidates) -> str | None:
    import difflib

    match = difflib.get_close_matches(name, list(candidates), n=1)
    return match[0] if match else None
