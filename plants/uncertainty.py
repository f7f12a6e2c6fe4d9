"""Parameter uncertainty as data: what varies between the units built and the days flown.

A plant's uncertainty file (``plants/data/<plant>.uncertainty.toml``, or the user's own)
lists what varies, each entry with a distribution, units and a provenance (like the
parameter files, :mod:`plants.parameters`), in three tables:

``[parameters]``
    Plant parameters directly: manufacturing tolerances, coefficients known to a band.
``[drivers]``
    Physical drivers that move several parameters through a law: the oil (or fuel)
    temperature (viscosity by ASTM D341's Walther relation, bulk modulus by an
    exponential temperature coefficient), entrained air (effective bulk modulus of the
    mixture), engine health (component efficiency deltas, flow-capacity deltas).
``[operating]``
    Operating conditions the loop is used at: supply pressure, stroke, pump speed,
    ambient; the caller names which ones exist and their units and ranges (a loop's
    scheduling variables), so a scheduled loop sees each sample's own values.
``[signals]``
    Sensor and ECU imperfections (:data:`SIGNAL_SOURCES`): LVDT noise (rms) and
    quantisation step, ECU delay jitter; returned with the operating conditions.

Each entry is a table::

    discharge_coefficient = { distribution = "normal", sigma = 0.03,
                              provenance = "assumed", source = "..." }
    piston_diameter = { distribution = "tolerance", tolerance = "0.05 mm", ... }
    piston_damping = { distribution = "uniform", low = "600 N*s/m", high = "1000 N*s/m" }

- ``normal``: ``sigma`` (with the value's unit, or ``relative_sigma``, a fraction of the
  nominal), truncated to ``range = [lo, hi]`` (default: +-3 sigma), always inside the
  parameter's declared range.
- ``uniform``: ``low`` .. ``high``.
- ``tolerance``: ``tolerance`` (or ``relative_tolerance``): a manufacturing tolerance
  +-t read as a process with capability Cp = 1, a normal with 3 sigma = t truncated at
  +-t.

The nominal is the shipped parameter value (``nominal = ...`` may be given for drivers
and operating conditions). Every number is parsed with its unit
(:func:`plants.units.parse_quantity`), checked against the declared range, and an
unknown table, key or parameter is refused with the closest known name
(:func:`plants.suggest.did_you_mean`), all as :class:`~plants.errors.ParameterError`.

Sampling is by the inverse distribution function of a uniform draw, so a sample is a
deterministic function of a point of the unit cube (the Monte Carlo draws it from
``numpy``'s generator seeded by ``(seed, index)``; the worst-case search moves in it).
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.special import ndtr, ndtri

from .errors import ParameterError
from .fluid import (
    bulk_modulus_temperature_ratio,
    effective_bulk_modulus,
    walther_viscosity_ratio,
)
from .parameters import PROVENANCES, data_path, read_toml
from .suggest import did_you_mean
from .units import format_value, from_si, parse_quantity

__all__ = ["Distribution", "Uncertain", "UncertaintySet", "load_uncertainty",
           "uncertainty_path", "sample_unit", "walther_viscosity_ratio",
           "bulk_modulus_temperature_ratio", "effective_bulk_modulus", "DRIVER_KINDS",
           "OperatingVariable", "SIGNAL_SOURCES"]

DISTRIBUTIONS = ("normal", "uniform", "tolerance")
TABLES = ("meta", "parameters", "drivers", "operating", "signals")
#: the ``[signals]`` entries: sensor and ECU imperfections evaluated on the linear loop
#: (name -> SI unit, display unit, admissible range)
SIGNAL_SOURCES = {
    "lvdt_noise": ("V", "mV", (0.0, 1.0)),             # rms, white at the ECU rate
    "lvdt_quantisation": ("V", "mV", (0.0, 1.0)),      # ADC step: q^2/12 of white noise
    "ecu_delay_jitter": ("s", "ms", (0.0, 0.01)),      # extra delay at worst
}


# --------------------------------------------------------------------- distributions
@dataclass(frozen=True)
class Distribution:
    """A distribution truncated to ``[low, high]`` (also the worst-case box)."""

    kind: str
    nominal: float
    low: float
    high: float
    sigma: float | None = None

    def ppf(self, u: float) -> float:
        """The value at cumulative probability ``u`` in [0, 1] of the truncated law."""
        u = min(max(float(u), 0.0), 1.0)
        if self.kind == "uniform" or not self.sigma:
            return self.low + u * (self.high - self.low)
        a = ndtr((self.low - self.nominal) / self.sigma)
        b = ndtr((self.high - self.nominal) / self.sigma)
        x = self.nominal + self.sigma * float(ndtri(a + u * (b - a)))
        return min(max(x, self.low), self.high)

    def cdf(self, x: float) -> float:
        """Inverse of :meth:`ppf`."""
        if self.high == self.low:
            return 0.5
        if self.kind == "uniform" or not self.sigma:
            return (x - self.low) / (self.high - self.low)
        a = ndtr((self.low - self.nominal) / self.sigma)
        b = ndtr((self.high - self.nominal) / self.sigma)
        return float((ndtr((x - self.nominal) / self.sigma) - a) / (b - a))

    def describe(self, unit: str, display: str) -> str:
        def d(v):
            return format_value(from_si(v, unit, display), 4)

        box = f"[{d(self.low)}, {d(self.high)}] {display}".rstrip()
        if self.kind == "uniform":
            return f"uniform {box}"
        return f"{self.kind} sigma {d(self.sigma)} {display}".rstrip() + f" in {box}"


@dataclass(frozen=True)
class OperatingVariable:
    """What the caller declares an ``[operating]`` entry may be: SI unit, display unit,
    admissible range and nominal value (a loop's scheduling variable)."""

    name: str
    unit: str
    display_unit: str
    low: float
    high: float
    nominal: float


#: the driver kinds: SI unit, admissible range, display unit, the keys each needs
DRIVER_KINDS: dict[str, dict] = {
    "fluid_temperature": {"unit": "K", "display": "degC", "range": (200.0, 450.0),
                          "keys": ("viscosity_points", "bulk_modulus_coefficient")},
    "entrained_air": {"unit": "", "display": "", "range": (0.0, 0.2),
                      "keys": ("air_pressure", "polytropic_index")},
    "efficiency_delta": {"unit": "", "display": "", "range": (-0.2, 0.2),
                         "keys": ("applies_to",)},
    "capacity_delta": {"unit": "", "display": "", "range": (-0.3, 0.3),
                       "keys": ("applies_to",)},
}


@dataclass(frozen=True)
class Uncertain:
    """One uncertain quantity: a parameter, a driver or an operating condition."""

    name: str
    section: str
    unit: str
    display_unit: str
    distribution: Distribution
    provenance: str = "assumed"
    source: str = ""
    kind: str | None = None            # drivers
    options: Mapping = field(default_factory=dict)

    @property
    def nominal(self) -> float:
        return self.distribution.nominal

    @property
    def box(self) -> tuple[float, float]:
        return self.distribution.low, self.distribution.high

    def row(self) -> dict:
        return {"name": self.name, "section": self.section, "unit": self.display_unit,
                "nominal": from_si(self.nominal, self.unit, self.display_unit),
                "distribution": self.distribution.describe(self.unit, self.display_unit),
                "provenance": self.provenance, "source": self.source}


def sample_unit(seed: int, index: int, size: int) -> np.ndarray:
    """The unit-cube point of sample ``index`` of a run seeded ``seed``: a draw of
    ``numpy``'s default generator seeded by ``SeedSequence(seed, spawn_key=(index,))``
    (the ``index``-th child of ``SeedSequence(seed).spawn``), so each sample depends only
    on ``(seed, index)``, never on which worker ran it or in what order."""
    ss = np.random.SeedSequence(int(seed), spawn_key=(int(index),))
    return np.random.default_rng(ss).random(size)


class UncertaintySet:
    """The uncertain quantities of a plant, in file order (the sample vector's order)."""

    def __init__(self, plant: str, entries: Sequence[Uncertain], source: str,
                 digest: str, description: str = ""):
        self.plant = plant
        self.entries = tuple(entries)
        self.source = source
        self.digest = digest
        self.description = description

    @property
    def names(self) -> list[str]:
        return [e.name for e in self.entries]

    def __len__(self) -> int:
        return len(self.entries)

    def nominal(self) -> np.ndarray:
        return np.array([e.nominal for e in self.entries])

    def box(self) -> tuple[np.ndarray, np.ndarray]:
        return (np.array([e.box[0] for e in self.entries]),
                np.array([e.box[1] for e in self.entries]))

    def from_unit(self, u) -> np.ndarray:
        """Values (SI) at the unit-cube point ``u`` (inverse distribution functions)."""
        return np.array([e.distribution.ppf(x) for e, x in zip(self.entries, u)])

    def sample(self, seed: int, index: int) -> np.ndarray:
        """Sample ``index`` of a run seeded ``seed`` (see :func:`sample_unit`)."""
        return self.from_unit(sample_unit(seed, index, len(self.entries)))

    def as_dict(self, values) -> dict[str, float]:
        return {e.name: float(v) for e, v in zip(self.entries, values)}

    def display(self, values) -> dict[str, float]:
        """``name -> value`` in each entry's display unit."""
        return {e.name: from_si(float(v), e.unit, e.display_unit)
                for e, v in zip(self.entries, values)}

    def realize(self, values, params) -> tuple[dict[str, float], dict[str, float]]:
        """The plant parameter overrides (SI) and the operating conditions of a sample.

        ``params`` is the plant's shipped :class:`~plants.parameters.ParameterSet` (the
        nominal values the drivers scale). A driver acts on a parameter relative to the
        driver's nominal, so the nominal sample reproduces the shipped set exactly."""
        vals = self.as_dict(values)
        overrides = {e.name: vals[e.name] for e in self.entries if e.section == "parameters"}
        operating = {e.name: vals[e.name] for e in self.entries
                     if e.section in ("operating", "signals")}

        def current(name):
            return overrides.get(name, float(getattr(params, name)))

        drivers = [e for e in self.entries if e.section == "drivers"]
        for e in drivers:
            x, x0 = vals[e.name], e.nominal
            if e.kind == "fluid_temperature":
                (t1, nu1), (t2, nu2) = e.options["viscosity_points"]
                overrides["dynamic_viscosity"] = current("dynamic_viscosity") * \
                    walther_viscosity_ratio(x, x0, t1, nu1, t2, nu2)
                overrides["bulk_modulus"] = current("bulk_modulus") * \
                    bulk_modulus_temperature_ratio(x, x0, e.options["bulk_modulus_coefficient"])
            elif e.kind in ("efficiency_delta", "capacity_delta"):
                for name in e.options["applies_to"]:
                    v = current(name)
                    overrides[name] = v + (x - x0) if e.kind == "efficiency_delta" \
                        else v * (1.0 + x) / (1.0 + x0)
        for e in drivers:  # air acts last: on the liquid modulus the others left
            if e.kind == "entrained_air":
                p, n = e.options["air_pressure"], e.options["polytropic_index"]
                k = current("bulk_modulus")
                # the shipped modulus holds the nominal air: take it out, put the sample's in
                liquid = 1.0 / ((1.0 / k - e.nominal / (n * p)) / (1.0 - e.nominal))
                overrides["bulk_modulus"] = effective_bulk_modulus(liquid, vals[e.name], p, n)
        return overrides, operating

    def table(self) -> list[dict]:
        return [e.row() for e in self.entries]

    def subset(self, names) -> UncertaintySet:
        keep = [e for e in self.entries if e.name in set(names)]
        return UncertaintySet(self.plant, keep, self.source, self.digest, self.description)


def uncertainty_path(plant: str) -> Path:
    """The shipped uncertainty file of ``plant``."""
    return data_path(f"{plant}.uncertainty.toml")


# --------------------------------------------------------------------------- loading
def _quantity(raw, unit: str, where: str) -> float:
    try:
        return parse_quantity(raw, unit)
    except (ValueError, TypeError) as exc:
        raise ParameterError(f"{where}: {exc}") from None


def _check_keys(table: Mapping, allowed: Sequence[str], where: str) -> None:
    for k in table:
        if k not in allowed:
            raise ParameterError(f"{where}: unknown key {k!r}{did_you_mean(k, allowed)}")


def _distribution(entry: Mapping, unit: str, nominal: float, low: float, high: float,
                  where: str, display: str, declared: str = "") -> Distribution:
    kind = entry.get("distribution")
    if kind not in DISTRIBUTIONS:
        raise ParameterError(f"{where}: distribution {kind!r} is not one of "
                             f"{', '.join(DISTRIBUTIONS)}{did_you_mean(str(kind), DISTRIBUTIONS)}")

    def q(key):
        return _quantity(entry[key], unit, f"{where}: {key}")

    def spread(abs_key, rel_key):
        if (abs_key in entry) == (rel_key in entry):
            raise ParameterError(f"{where}: a {kind} entry needs one of {abs_key!r} or "
                                 f"{rel_key!r}")
        if abs_key in entry:
            s = q(abs_key)
        else:
            s = _quantity(entry[rel_key], "", f"{where}: {rel_key}") * abs(nominal)
        if not (math.isfinite(s) and s > 0):
            raise ParameterError(f"{where}: {abs_key} must be > 0")
        return s

    sigma = None
    if kind == "uniform":
        for k in ("low", "high"):
            if k not in entry:
                raise ParameterError(f"{where}: a uniform entry needs 'low' and 'high'")
        lo, hi = q("low"), q("high")
    elif kind == "normal":
        sigma = spread("sigma", "relative_sigma")
        lo, hi = nominal - 3 * sigma, nominal + 3 * sigma
        if "range" in entry:
            rng = entry["range"]
            if not (isinstance(rng, list) and len(rng) == 2):
                raise ParameterError(f"{where}: range must be [low, high]")
            lo, hi = (_quantity(r, unit, f"{where}: range") for r in rng)
    else:
        tol = spread("tolerance", "relative_tolerance")
        sigma = tol / 3.0
        lo, hi = nominal - tol, nominal + tol
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ParameterError(f"{where}: empty range [{lo:g}, {hi:g}]")
    if kind == "uniform" and not lo <= nominal <= hi:
        shown = format_value(from_si(nominal, unit, display))
        raise ParameterError(f"{where}: the nominal {shown} {display} lies outside "
                             f"[low, high]".replace("  ", " "))
    # truncated to the declared range: a sample is always a valid value; bounds typed
    # in the file (uniform, an explicit range) must lie inside it
    typed = kind == "uniform" or "range" in entry
    if lo < low or hi > high:
        if typed or lo > high or hi < low:
            declared = declared or (f"[{format_value(from_si(low, unit, display))}, "
                                    f"{format_value(from_si(high, unit, display))}] {display}")
            raise ParameterError(
                f"{where}: the range [{format_value(from_si(lo, unit, display))}, "
                f"{format_value(from_si(hi, unit, display))}] {display} must lie inside the "
                f"declared range {declared.rstrip()}".replace("  ", " "))
        lo, hi = max(lo, low), min(hi, high)
    return Distribution(kind, nominal, lo, hi, sigma)


_ENTRY_KEYS = ("distribution", "sigma", "relative_sigma", "range", "low", "high", "tolerance",
               "relative_tolerance", "nominal", "provenance", "source")


def _provenance(entry: Mapping, where: str) -> tuple[str, str]:
    prov = str(entry.get("provenance", "user"))
    if prov not in PROVENANCES:
        raise ParameterError(f"{where}: provenance {prov!r} is not one of {', '.join(PROVENANCES)}")
    return prov, str(entry.get("source", ""))


def _parameter_entry(name, entry, pclass, params, where) -> Uncertain:
    specs = {s.name: s for s in pclass.specs()}
    if name not in specs:
        raise ParameterError(f"{where}: unknown parameter {name!r}{did_you_mean(name, specs)}")
    spec = specs[name]
    _check_keys(entry, [k for k in _ENTRY_KEYS if k != "nominal"], where)
    nominal = float(getattr(params, name))
    lo = spec.low if spec.low is not None else -math.inf
    hi = spec.high if spec.high is not None else math.inf
    if spec.low_open:
        lo = np.nextafter(lo, math.inf)
    if spec.high_open:
        hi = np.nextafter(hi, -math.inf)
    dist = _distribution(entry, spec.unit, nominal, lo, hi, where, spec.display_unit,
                         spec.range_text(display=True))
    prov, source = _provenance(entry, where)
    return Uncertain(name, "parameters", spec.unit, spec.display_unit, dist, prov, source)


def _driver_entry(name, entry, pclass, params, where) -> Uncertain:
    kind = entry.get("kind")
    if kind not in DRIVER_KINDS:
        raise ParameterError(f"{where}: kind {kind!r} is not one of {', '.join(DRIVER_KINDS)}"
                             f"{did_you_mean(str(kind), DRIVER_KINDS)}")
    info = DRIVER_KINDS[kind]
    _check_keys(entry, [*_ENTRY_KEYS, "kind", *info["keys"]], where)
    missing = [k for k in info["keys"] if k not in entry]
    if missing:
        raise ParameterError(f"{where}: a {kind} driver needs {missing[0]!r}")
    unit, display = info["unit"], info["display"]
    names = set(pclass.names())
    options: dict = {}
    if kind == "fluid_temperature":
        pts = entry["viscosity_points"]
        if not (isinstance(pts, list) and len(pts) == 2
                and all(isinstance(p, list) and len(p) == 2 for p in pts)):
            raise ParameterError(f"{where}: viscosity_points must be two [temperature, "
                                 f"kinematic viscosity] pairs")
        pairs = tuple((_quantity(t, "K", f"{where}: viscosity_points"),
                       _quantity(v, "m**2/s", f"{where}: viscosity_points")) for t, v in pts)
        if not (pairs[0][0] != pairs[1][0] and all(v > 0 and t > 0 for t, v in pairs)):
            raise ParameterError(f"{where}: viscosity_points need two different temperatures "
                                 f"and positive viscosities")
        options["viscosity_points"] = pairs
        options["bulk_modulus_coefficient"] = _quantity(entry["bulk_modulus_coefficient"],
                                                        "1/K", f"{where}: bulk_modulus_coefficient")
        needed = ["dynamic_viscosity", "bulk_modulus"]
    elif kind == "entrained_air":
        options["air_pressure"] = _quantity(entry["air_pressure"], "Pa", f"{where}: air_pressure")
        options["polytropic_index"] = _quantity(entry["polytropic_index"], "",
                                                f"{where}: polytropic_index")
        if not options["air_pressure"] > 0 or not 1.0 <= options["polytropic_index"] <= 1.4:
            raise ParameterError(f"{where}: air_pressure must be > 0 (absolute) and "
                                 f"polytropic_index in [1, 1.4]")
        needed = ["bulk_modulus"]
    else:
        applies = entry["applies_to"]
        if not (isinstance(applies, list) and applies and all(isinstance(a, str) for a in applies)):
            raise ParameterError(f"{where}: applies_to must be a list of parameter names")
        options["applies_to"] = tuple(applies)
        needed = list(applies)
    for n in needed:
        if n not in names:
            raise ParameterError(f"{where}: acts on parameter {n!r}, which {pclass.__name__} "
                                 f"does not have{did_you_mean(n, names)}")
    lo, hi = info["range"]
    nominal = _quantity(entry.get("nominal", 0.0), unit, f"{where}: nominal")
    if not lo <= nominal <= hi:
        raise ParameterError(f"{where}: nominal outside the driver's range")
    dist = _distribution(entry, unit, nominal, lo, hi, where, display)
    prov, source = _provenance(entry, where)
    return Uncertain(name, "drivers", unit, display, dist, prov, source, kind, options)


def _operating_entry(name, entry, variables, where) -> Uncertain:
    if name not in variables:
        raise ParameterError(f"{where}: unknown operating condition {name!r}"
                             f"{did_you_mean(name, variables)}; this loop's are "
                             f"{', '.join(variables) or 'none'}")
    var = variables[name]
    _check_keys(entry, _ENTRY_KEYS, where)
    nominal = (_quantity(entry["nominal"], var.unit, f"{where}: nominal") if "nominal" in entry
               else var.nominal)
    if not var.low <= nominal <= var.high:
        raise ParameterError(f"{where}: nominal outside the range "
                             f"[{var.low:g}, {var.high:g}] {var.unit}".rstrip())
    dist = _distribution(entry, var.unit, nominal, var.low, var.high, where, var.display_unit)
    prov, source = _provenance(entry, where)
    return Uncertain(name, "operating", var.unit, var.display_unit, dist, prov, source)


def _signal_entry(name, entry, where) -> Uncertain:
    if name not in SIGNAL_SOURCES:
        raise ParameterError(f"{where}: unknown signal source {name!r}"
                             f"{did_you_mean(name, SIGNAL_SOURCES)}; one of "
                             f"{', '.join(SIGNAL_SOURCES)}")
    unit, display, (lo, hi) = SIGNAL_SOURCES[name]
    _check_keys(entry, _ENTRY_KEYS, where)
    nominal = _quantity(entry.get("nominal", 0.0), unit, f"{where}: nominal")
    dist = _distribution(entry, unit, nominal, lo, hi, where, display)
    prov, source = _provenance(entry, where)
    return Uncertain(name, "signals", unit, display, dist, prov, source)


def load_uncertainty(plant, path: str | Path | None = None, *,
                     operating: Mapping[str, OperatingVariable] | None = None) -> UncertaintySet:
    """Read and check an uncertainty file (default: the plant's shipped one).

    Parameters
    ----------
    plant : Plant
        The plant (``plants.load(name)``): its parameter declarations and shipped values.
    path : path, optional
        The file; default ``plants/data/<plant>.uncertainty.toml``.
    operating : mapping, optional
        The ``[operating]`` entries allowed (name -> :class:`OperatingVariable`); an
        ``[operating]`` entry not in it is refused.

    Raises
    ------
    ParameterError
        Naming the file, the entry and what is wrong.
    """
    path = Path(path) if path is not None else uncertainty_path(plant.name)
    doc = read_toml(path)
    for k in doc:
        if k not in TABLES:
            raise ParameterError(f"{path}: unknown table {k!r}{did_you_mean(k, TABLES)}; an "
                                 f"uncertainty file has {', '.join(f'[{t}]' for t in TABLES)}")
        if not isinstance(doc[k], Mapping):
            raise ParameterError(f"{path}: {k!r} must be a table ([{k}])")
    meta = doc.get("meta", {})
    if "plant" in meta and meta["plant"] != plant.name:
        raise ParameterError(f"{path}: an uncertainty file of plant {meta['plant']!r}, not "
                             f"{plant.name!r}")
    pclass, params = type(plant.params), plant.params
    variables = dict(operating or {})
    entries: list[Uncertain] = []
    for section in ("parameters", "drivers", "operating", "signals"):
        for name, entry in doc.get(section, {}).items():
            where = f"{path}: [{section}] {name}"
            if not isinstance(entry, Mapping):
                raise ParameterError(f"{where}: must be a table {{distribution = ..., ...}}")
            if section == "parameters":
                entries.append(_parameter_entry(name, entry, pclass, params, where))
            elif section == "drivers":
                entries.append(_driver_entry(name, entry, pclass, params, where))
            elif section == "operating":
                entries.append(_operating_entry(name, entry, variables, where))
            else:
                entries.append(_signal_entry(name, entry, where))
    if not entries:
        raise ParameterError(f"{path}: no uncertain entry ([parameters], [drivers] or "
                             f"[operating])")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    return UncertaintySet(plant.name, entries, str(path), digest,
                          str(meta.get("description", "")))
