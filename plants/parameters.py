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
from importlib import resources
from pathlib import Path
from types import SimpleNamespace

import casadi as ca
import numpy as np

from .errors import ParameterError
from .limits import MAX_TOML_BYTES
from .ranges import refuse_or_record
from .suggest import did_you_mean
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
    "NoParameters",
    "PROVENANCES",
    "read_toml",
    "parameter_table",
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
    range_reason: str = ""

    def check(self, value: float) -> str | None:
        """Return the reason ``value`` is not admissible, or None (bounds in the
        display unit, with the whole range)."""
        if not math.isfinite(value):
            return "value is not finite"
        for bound, is_open, above in ((self.low, self.low_open, True),
                                      (self.high, self.high_open, False)):
            if bound is None:
                continue
            if above:
                ok = value > bound if is_open else value >= bound
                rel = ">" if is_open else ">="
            else:
                ok = value < bound if is_open else value <= bound
                rel = "<" if is_open else "<="
            if not ok:
                return (f"must be {rel} {format_value(self._display(bound))} "
                        f"{self.display_unit}".rstrip()
                        + f" (range {self.range_text(display=True)})")
        return None

    def _display(self, value: float) -> float:
        return from_si(value, self.unit, self.display_unit)

    def range_text(self, display: bool = False) -> str:
        """``[lo, hi]`` (``(`` / ``)`` for strict bounds), in SI or, with ``display``,
        in the display unit followed by it."""
        conv = self._display if display else float
        lo = "" if self.low is None else ("(" if self.low_open else "[") + format_value(
            conv(self.low))
        hi = "" if self.high is None else format_value(conv(self.high)) + (
            ")" if self.high_open else "]")
        if not lo and not hi:
            return "any"
        text = f"{lo or '(-inf'}, {hi or 'inf)'}"
        return f"{text} {self.display_unit}".rstrip() if display else text


#: Ceilings of the parameters a declaration leaves unbounded, by SI unit: every
#: parameter has a finite range. Each is far beyond any value of the turboshaft's plants
#: (at least ten times the largest shipped one) yet finite, so a typing slip of several
#: orders of magnitude is refused; a declaration with its own bound keeps it. A bound
#: left open below is the negative ceiling.
CEILINGS: dict[str, tuple[float, str]] = {
    "": (1e6, "ratios, coefficients and Reynolds numbers (the largest, Re_crit, is 1000)"),
    "1/m": (1e4, "contour coefficients of mm-sized valves"),
    "1/m**4": (1e9, "over 1e4 times the recuperator's loss factor"),
    "1/rad**2": (100.0, "efficiency loss per rad^2: 100 loses everything in 0.1 rad"),
    "A": (1.0, "the current driver's limit, 1 A"),
    "J/(kg*K)": (2e4, "above the specific heat of any gas (hydrogen: 14,300)"),
    "J/kg": (1.5e8, "above any fuel's heating value (hydrogen: 120 MJ/kg)"),
    "K": (4000.0, "above any flame temperature"),
    "N": (1e5, "100 kN: over 20 times any force these actuators can produce"),
    "N*m": (1e5, "100 kN m: over 20 times the rated output torque"),
    "N*m*s/rad": (10.0, "bearing losses: 10 N m s/rad stalls a spool"),
    "N*s/m": (1e7, "damping: over 100 times the stiffest seat's"),
    "N/A": (1e4, "solenoid force gains: over 100 times the shipped 45 N/A"),
    "N/m": (1e11, "stiffnesses: above a steel-on-steel contact"),
    "Pa": (2e9, "20 kbar: above every pressure and every oil or fuel bulk modulus"),
    "Pa*s": (10.0, "viscosity of honey: 350 times the fuel's"),
    "V/m": (1e6, "LVDT gains: over 100 times the shipped 6 V/mm"),
    "kg": (1000.0, "masses: a tonne, beyond any moving part"),
    "kg*K**0.5/(s*Pa)": (1e-2, "flow capacities: over 25 times the largest turbine's"),
    "kg*m**2": (1000.0, "inertias: over 200 times the driven load's"),
    "kg/m**3": (2e4, "densities: above any liquid (mercury: 13,600)"),
    "kg/s": (100.0, "mass flows: over 20 times the engine's air flow"),
    "m": (10.0, "lengths: larger than the whole engine"),
    "m**2": (10.0, "areas: over 100 times the largest annulus"),
    "m**2/Pa": (1e-6, "area gradients: over 1e5 times the relief valve's"),
    "m**3": (10.0, "volumes: over 60 times the exhaust volume"),
    "m**3/(s*Pa)": (1e-6, "leakage conductances: over 1e5 times the pump's"),
    "rad": (2 * math.pi, "angles: a full turn"),
    "rad/s": (1e5, "speeds: over 20 times the HP overspeed limit"),
    "s": (10.0, "time constants: beyond any actuator lag"),
}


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
    range_reason: str = "",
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
    range_reason : str
        Why the range is what it is. A side left open gets the unit's ceiling from
        :data:`CEILINGS` (with its reason), so every parameter's range is finite.
    """
    if positive:
        low, low_open = 0.0, True
    if low is None or high is None:
        if unit not in CEILINGS:
            raise ParameterError(f"parameter of unit {unit!r}: declare its range (no "
                                 f"ceiling for this unit in plants.parameters.CEILINGS)")
        ceiling, why = CEILINGS[unit]
        range_reason = range_reason or why
        low = -ceiling if low is None else low
        high = ceiling if high is None else high
    spec = dict(
        unit=unit,
        description=description,
        display_unit=display or unit,
        low=low,
        high=high,
        low_open=low_open,
        high_open=high_open,
        range_reason=range_reason,
    )
    return field(metadata={"turboctl": spec})


def data_path(file_name: str) -> Path:
    """Path of a file shipped in ``plants/data``."""
    return Path(str(resources.files("plants") / "data" / file_name))


def read_toml(path: str | Path) -> dict:
    """Read a TOML file, turning syntax and IO errors into :class:`ParameterError`."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_TOML_BYTES + 1)
    except FileNotFoundError:
        raise ParameterError(f"{path}: no such parameter file") from None
    except IsADirectoryError:
        raise ParameterError(f"{path}: is a folder, not a parameter file") from None
    except OSError as exc:
        raise ParameterError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if len(data) > MAX_TOML_BYTES:
        raise ParameterError(f"{path}: larger than {MAX_TOML_BYTES} bytes, the limit of a "
                             f"parameter file (plants/limits.py)")
    try:
        return tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError:
        raise ParameterError(f"{path}: not UTF-8 text") from None
    except (tomllib.TOMLDecodeError, RecursionError) as exc:
        raise ParameterError(f"{path}: not valid TOML ({exc})") from None


#: the declarations of each parameter class (ParameterSet.specs)
_SPECS: dict = {}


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
        # a class's declarations do not change: read once (a Monte Carlo sample asks
        # for them several times)
        specs = _SPECS.get(cls)
        if specs is None:
            specs = _SPECS[cls] = tuple(
                ParameterSpec(name=f.name, **f.metadata["turboctl"])
                for f in dataclasses.fields(cls)
                if "turboctl" in f.metadata
            )
        return list(specs)

    @classmethod
    def names(cls) -> list[str]:
        return [s.name for s in cls.specs()]

    @classmethod
    def spec(cls, name: str) -> ParameterSpec:
        for s in cls.specs():
            if s.name == name:
                return s
        hint = did_you_mean(name, cls.names())
        raise ParameterError(f"unknown parameter {name!r} for {cls.__name__}{hint}")

    # --------------------------------------------------------------------- loading
    @classmethod
    def from_toml(cls, path: str | Path):
        """Load a complete parameter set from a TOML file."""
        doc = read_toml(path)
        return cls.from_mapping(parameter_table(doc, path, cls.names()), source=str(path),
                                complete=True)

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
            hint = did_you_mean(unknown[0], specs)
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
                refuse_or_record(f"{source}: key {name!r} = {raw!r}: {reason}", ParameterError,
                                 finite=math.isfinite(value))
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

    @classmethod
    def traced(cls):
        """The :meth:`symbolic` instance marked for a builder to use as its own symbols:
        a plant built from it (:class:`~plants.model.ModelBuilder`) has every numeric
        use of a parameter (nominal guesses, ranges, held values) as an expression of
        ``p`` (the "same graph, new numbers" template, :meth:`plants.model.Plant.
        with_values`)."""
        obj, vec = cls.symbolic()
        object.__setattr__(obj, "_traced_vector", vec)
        return obj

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



@dataclass(frozen=True, kw_only=True)
class NoParameters(ParameterSet):
    """The parameters of a block that has none (a controller law whose gains are numbers
    in its graph), so that it can be built with :class:`~plants.model.ModelBuilder` and
    connected like any plant."""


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
        unknown = sorted(set(doc) - set(cls.PARTS) - {"meta"})
        if unknown:
            raise ParameterError(f"{path}: unknown part {unknown[0]!r}"
                                 f"{did_you_mean(unknown[0], [*cls.PARTS, 'meta'])}; a "
                                 f"coupled plant's file has one table per part: "
                                 f"{', '.join(f'[{k}]' for k in cls.PARTS)}")
        bad = [k for k in cls.PARTS if k in doc and not isinstance(doc[k], Mapping)]
        if bad:
            raise ParameterError(f"{path}: '{bad[0]}' must be a table ([{bad[0]}])")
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


def parameter_table(doc: Mapping, path, names=()) -> Mapping:
    """The ``name -> value`` table of a parameter file: its ``[parameters]`` table, or
    (a flat file) every key but ``meta``. Any other table or key is refused with the
    closest known name: a misspelt ``[paramters]`` must never be silently ignored."""
    if "parameters" in doc:
        table = doc["parameters"]
        others = sorted(set(doc) - {"parameters", "meta"})
        if others:
            raise ParameterError(f"{path}: unknown table or key {others[0]!r}"
                                 f"{did_you_mean(others[0], ['parameters', 'meta'])}; a "
                                 f"parameter file has [meta] and [parameters]")
        if not isinstance(table, Mapping):
            raise ParameterError(f"{path}: 'parameters' must be a table ([parameters])")
        return table
    table = {k: v for k, v in doc.items() if k != "meta"}
    unknown = [k for k in table if names and k not in names]
    if unknown:
        raise ParameterError(f"{path}: unknown table or key {unknown[0]!r}"
                             f"{did_you_mean(unknown[0], ['parameters', 'meta', *names])}")
    return table
