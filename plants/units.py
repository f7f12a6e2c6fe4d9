"""Units at the edges: one pint registry, parsing and conversion to SI.

Inside turboctl every number is SI (Pa, m, m^3/s, kg/s, rad, rad/s, K, N, A). Parameter
files, the command line and the report accept and show engineering units; this module is
the only place that converts between the two.

The pint registry is built on first use (:func:`unit_registry`; ``ureg`` is the same
object): importing pint and parsing its definitions costs about 0.3 s, which a command
that converts no unit (``turboctl --help``) should not pay. The parsed definitions are
cached on disk (pint's own cache, in :func:`plants.cache.cache_folder`), which cuts the
build from about 0.15 s to 0.02 s. Beside it, the conversion factors pint has computed
for multiplicative units (``bar -> Pa``: 1e5) are kept on disk and reused by later
processes, which then convert the usual units without importing pint at all (a
conversion is ``value * factor`` in pint too, so the numbers are the same to the bit);
anything else (offset units such as degC, unknown units, dimension errors) goes through
pint. ``TURBOCTL_UNIT_CACHE=0`` turns both caches off.
"""

from __future__ import annotations

import atexit
import contextlib
import functools
import json
import math
import numbers
import os
import re
import shutil
import tempfile
import threading

from .limits import MAX_GRID_POINTS, MAX_LIST_TEXT, MAX_UNIT_EXPONENT, MAX_VALUE_TEXT

__all__ = ["ureg",  # noqa: F822 (built on first use, by __getattr__)
           "unit_registry", "DISPLAY_UNITS", "display_unit", "to_si", "from_si",
           "parse_quantity", "parse_typed_value", "parse_value_list", "parse_count",
           "check_unit_text", "format_value"]

#: The display-unit policy: the unit a signal is shown in (tables, CSV headers, plots,
#: the unit hint of a bare number) when its declaration names none, by its SI unit.
#: One quantity, one display unit: positions in mm, so velocities in mm/s; pressures in
#: bar; speeds in rpm; angles in deg; volume flows in L/min; powers in kW. A signal may
#: declare another where its scale asks for it (ambient pressure in kPa, fuel flow in
#: kg/h); SI units not listed are shown as they are (A, V, N, K, kg/s).
DISPLAY_UNITS = {"m": "mm", "m/s": "mm/s", "m**2": "mm**2", "Pa": "bar", "rad": "deg",
                 "rad/s": "rpm", "m**3/s": "L/min", "W": "kW"}


def display_unit(si_unit: str, declared: str | None = None) -> str:
    """The unit a signal of SI unit ``si_unit`` is shown in: ``declared`` if given, else
    the policy's (:data:`DISPLAY_UNITS`), else the SI unit itself."""
    return declared or DISPLAY_UNITS.get(si_unit, si_unit)


#: the options of turboctl's registry (also part of what pint's cache is keyed on)
_REGISTRY_OPTIONS = {"autoconvert_offset_to_baseunit": True}
_registry = None
_registry_lock = threading.Lock()


def unit_registry():
    """The one pint ``UnitRegistry`` of turboctl, built on the first call (thread-safe);
    the module attribute ``ureg`` is the same object."""
    global _registry
    if _registry is None:
        with _registry_lock:
            if _registry is None:
                _registry = _build_registry()
    return _registry


# --------------------------------------------------------------- conversion factors
_factors: dict | None = None
_factors_learned: dict = {}


def _factors_file():
    """The file of the known factors, named after pint's installation (its file and
    modification time) and turboctl's registry options, so that another pint (or other
    definitions) never reads them; None when switched off or pint is missing."""
    if os.environ.get("TURBOCTL_UNIT_CACHE", "1") == "0":
        return None
    import hashlib
    from importlib.util import find_spec

    try:
        spec = find_spec("pint")
        origin = spec.origin if spec is not None else None
        stamp = os.stat(origin).st_mtime_ns if origin else None
    except (OSError, ValueError):
        return None
    if stamp is None:
        return None
    from .cache import cache_folder

    key = hashlib.sha256(repr((origin, stamp, sorted(_REGISTRY_OPTIONS.items()),
                               _DEFINITIONS)).encode()).hexdigest()[:16]
    return cache_folder() / f"unit-factors-{key}.json"


def _known_factors() -> dict:
    global _factors
    if _factors is None:
        _factors = {}
        path = _factors_file()
        if path is not None:
            try:
                data = json.loads(path.read_text(encoding="utf-8"))
                _factors = {k: float(v) for k, v in data.items()
                            if isinstance(k, str) and isinstance(v, float)
                            and math.isfinite(v) and v != 0.0}
            except (OSError, ValueError, AttributeError, TypeError):
                _factors = {}
    return _factors


def _factor(unit: str, target: str) -> float | None:
    """pint's factor from ``unit`` to ``target`` if a process has computed it before."""
    return _known_factors().get(f"{unit}\x00{target}")


def _learn(unit: str, target: str) -> None:
    """Remember pint's factor ``unit -> target`` if the conversion is multiplicative
    (``0 -> 0`` and ``2 -> 2 x factor``): offset units are never kept."""
    try:
        reg = unit_registry()
        a, b = _unit(unit), _unit(target)
        one, zero, two = (float(reg.Quantity(v, a).to(b).magnitude) for v in (1.0, 0.0, 2.0))
    except Exception:
        return
    if zero == 0.0 and two == 2.0 * one and math.isfinite(one) and one != 0.0:
        key = f"{unit}\x00{target}"
        if key not in _known_factors():
            _known_factors()[key] = one
            if not _factors_learned:
                atexit.register(_save_factors)
            _factors_learned[key] = one


def _save_factors() -> None:
    """Merge the factors learned by this process into the file (written whole under a
    temporary name, then renamed); any failure leaves the file as it was."""
    path = _factors_file()
    if path is None or not _factors_learned:
        return
    tmp = None
    try:
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
            old = old if isinstance(old, dict) else {}
        except (OSError, ValueError):
            old = {}
        old.update(_factors_learned)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".unit-factors-")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(old, fh)
        os.replace(tmp, path)
        tmp = None
    except Exception:
        pass
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def _convert(value: float, unit: str, target: str) -> float:
    """``value`` in ``unit`` converted to ``target`` (pint's numbers, pint only when no
    process has computed the factor before)."""
    factor = _factor(unit, target)
    if factor is not None:
        return float(value * factor)
    result = float(unit_registry().Quantity(value, _unit(unit)).to(_unit(target)).magnitude)
    _learn(unit, target)
    return result


#: turboctl's own definitions, added to pint's
_DEFINITIONS = ("percent_stroke = 0.01 = pct_stroke",)


def _build_registry():
    import pint

    folder = _definitions_cache(pint)
    registry = None
    if folder is not None:
        try:
            registry = pint.UnitRegistry(cache_folder=folder, **_REGISTRY_OPTIONS)
        except Exception:  # an unreadable cache: build from the definitions, as without
            registry = None
    if registry is None:
        registry = pint.UnitRegistry(**_REGISTRY_OPTIONS)
    for definition in _DEFINITIONS:
        registry.define(definition)
    return registry


def _definitions_cache(pint):
    """The folder of pint's parsed definitions, filled whole before anyone reads it:
    pint writes its cache files in place, so a second process could read a half-written
    one; here the folder is filled under a temporary name and renamed into place once.
    ``None`` (build without a cache) when switched off or the folder cannot be written."""
    if os.environ.get("TURBOCTL_UNIT_CACHE", "1") == "0":
        return None
    from .cache import cache_folder

    folder = cache_folder() / f"pint-{pint.__version__}"
    if folder.is_dir():
        return folder
    tmp = None
    try:
        folder.parent.mkdir(parents=True, exist_ok=True)
        tmp = tempfile.mkdtemp(dir=folder.parent, prefix=".pint-")
        pint.UnitRegistry(cache_folder=tmp, **_REGISTRY_OPTIONS)
        os.replace(tmp, folder)
        tmp = None
    except Exception:  # no writable cache, or another process renamed its copy first
        pass
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    return folder if folder.is_dir() else None


def __getattr__(name):
    # ``plants.units.ureg``: the registry, built on first use
    if name == "ureg":
        return unit_registry()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@functools.lru_cache(maxsize=512)
def _unit(unit: str):
    check_unit_text(unit)
    try:
        return unit_registry().Unit(unit)
    except Exception as exc:  # pint raises several types for a bad unit string
        raise ValueError(f"unknown unit {unit!r}") from exc


# A number as Python's float() reads it, without nan/inf and without underscores.
_NUMBER = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")
_LEADING_NUMBER = re.compile(r"\s*(" + _NUMBER.pattern + r")\s*")
_NONFINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
# Tokens of a unit expression: names (letters, degree and micro signs, percent), the
# operators pint reads, and numbers (only as exponents, or the 1 of "1/s").
_UNIT_TOKEN = re.compile(r"\s*(?:(?P<pow>\*\*|\^)|(?P<op>[*/()])|(?P<sign>[+-])"
                         r"|(?P<num>\d+(?:\.\d*)?|\.\d+)|(?P<name>[^\W\d][\w]*|°\w*|%))")


def check_unit_text(unit: str) -> None:
    """Refuse a unit expression that is not names, ``*``, ``/``, parentheses and small
    exponents (``m**3``, ``K**0.5``, ``1/s``), before pint evaluates it: pint computes
    ``**`` on Python integers, so ``bar**10**10`` would never finish. Raises
    ``ValueError`` naming what is wrong."""
    if len(unit) > MAX_VALUE_TEXT:
        raise ValueError(f"unit of {len(unit)} characters (at most {MAX_VALUE_TEXT})")
    pos, prev, depth = 0, None, 0
    text = unit.rstrip()
    while pos < len(text):
        m = _UNIT_TOKEN.match(text, pos)
        if not m:
            raise ValueError(f"unit {unit!r}: unexpected {text[pos:].strip()[:20]!r}")
        kind, tok = m.lastgroup, m.group(m.lastgroup)
        if kind == "num":
            if prev in ("pow", "sign_exp"):
                if abs(float(tok)) > MAX_UNIT_EXPONENT:
                    raise ValueError(f"unit {unit!r}: exponent {tok} is larger than "
                                     f"{MAX_UNIT_EXPONENT}")
                kind = "exp"
            elif not (tok == "1" and prev in (None, "(")):
                raise ValueError(f"unit {unit!r}: a number inside the unit (write the "
                                 f"magnitude in front, e.g. '1e5 Pa')")
        elif kind == "sign":
            if prev != "pow":
                raise ValueError(f"unit {unit!r}: unexpected {tok!r}")
            kind = "sign_exp"
        elif kind == "pow":
            if prev == "exp":
                raise ValueError(f"unit {unit!r}: nested exponents are not accepted")
            if prev not in ("name", ")"):
                raise ValueError(f"unit {unit!r}: an exponent needs a unit before it")
        elif kind == "op" and tok in "()":
            depth += 1 if tok == "(" else -1
            if depth < 0 or depth > 5:
                raise ValueError(f"unit {unit!r}: unbalanced or too deep parentheses")
            kind = tok
        prev = kind
        pos = m.end()
    if prev in ("pow", "sign_exp"):
        raise ValueError(f"unit {unit!r}: an exponent is missing")


def _split_quantity(text: str) -> tuple[float, str]:
    """``" 37 bar"`` -> ``(37.0, "bar")``: the magnitude read as a float (never as a
    Python integer, so ``1e999`` is inf, never an OverflowError), the unit checked by
    :func:`check_unit_text`."""
    if len(text) > MAX_VALUE_TEXT:
        raise ValueError(f"a value of {len(text)} characters (at most {MAX_VALUE_TEXT})")
    stripped = text.strip()
    head = stripped.split(None, 1)[0] if stripped else ""
    if _NONFINITE.fullmatch(head):
        raise ValueError(f"{stripped!r} is not a finite number")
    m = _LEADING_NUMBER.match(text)
    if not m:
        raise ValueError(f"cannot read {stripped!r} as a quantity: expected a number, "
                         f"optionally followed by a unit ('37 bar')")
    unit = text[m.end():].strip()
    if unit.startswith(("**", "^")):
        raise ValueError(f"{stripped!r}: write the number as a decimal (e.g. 1e5), not as "
                         f"a power")
    value = float(m.group(1))
    if not math.isfinite(value):
        raise ValueError(f"{stripped!r} is not a finite number")
    if unit:
        check_unit_text(unit)
    return value, unit


def parse_quantity(text: str | float | int, si_unit: str) -> float:
    """Parse ``"37 bar"`` (or a bare number, read in ``si_unit``) into an SI magnitude.

    Parameters
    ----------
    text : str or float
        A number, or a number followed by a unit that pint understands.
    si_unit : str
        The SI unit the value must be expressible in (its dimension is checked).

    Returns
    -------
    float
        The magnitude in ``si_unit``.

    Raises
    ------
    ValueError
        If the text is not a quantity, its dimension differs from ``si_unit``'s,
        or the value is not finite.

    Notes
    -----
    The work is bounded whatever the text: at most :data:`~plants.limits.MAX_VALUE_TEXT`
    characters; the magnitude is read as a float (``1e999`` is refused as not finite,
    never an ``OverflowError``); the unit is checked by :func:`check_unit_text` (small,
    non-nested exponents, no numbers) before pint sees it, so ``10**400 bar`` or
    ``1 bar**10**10`` are refused at once.
    """
    if isinstance(text, bool) or not isinstance(text, (numbers.Real, str)):
        raise ValueError(f"expected a number or a quantity, got {text!r}")
    if isinstance(text, numbers.Real):
        try:
            value = float(text)
        except OverflowError:
            raise ValueError("the number is not finite (too large)") from None
        if not math.isfinite(value):
            raise ValueError(f"{text!r} is not a finite number")
        return value
    magnitude, unit = _split_quantity(text)
    if not unit:
        return magnitude
    factor = _factor(unit, si_unit)
    if factor is not None:  # a conversion pint made before: same dimension, same factor
        value = magnitude * factor
        if not math.isfinite(value):
            raise ValueError(f"{text.strip()!r} is not a finite number in {si_unit}")
        return value
    target = _unit(si_unit)
    given = _unit(unit)
    if given.dimensionality != target.dimensionality:
        raise ValueError(
            f"{text.strip()!r} has dimension {given.dimensionality}, "
            f"expected that of {si_unit} ({target.dimensionality})"
        )
    try:
        value = float(unit_registry().Quantity(magnitude, given).to(target).magnitude)
    except (OverflowError, ZeroDivisionError):
        value = math.inf
    except Exception as exc:  # pint: offset units in a product (degC/s) and the like
        raise ValueError(f"cannot convert {text.strip()!r} to {si_unit} ({exc})") from None
    if not math.isfinite(value):
        raise ValueError(f"{text.strip()!r} is not a finite number in {si_unit}")
    _learn(unit, si_unit)
    return value


def to_si(value: float, unit: str, si_unit: str) -> float:
    """Convert ``value`` given in ``unit`` to ``si_unit``."""
    return _convert(value, unit, si_unit)


def from_si(value: float, si_unit: str, unit: str) -> float:
    """Convert an SI ``value`` in ``si_unit`` to the display ``unit``."""
    return _convert(value, si_unit, unit)


def format_value(value: float, digits: int = 6) -> str:
    """Compact engineering formatting used by tables and the command line."""
    if value == 0:
        return "0"
    return f"{value:.{digits}g}"


def _is_number(text: str) -> bool:
    """Whether ``text`` is a bare number (nan and inf count: they are then refused as not
    finite, with the value named)."""
    text = text.strip()
    return bool(_NUMBER.fullmatch(text) or _NONFINITE.fullmatch(text))


def parse_typed_value(text: str | float, si_unit: str, display_unit: str) -> float:
    """A value a person typed, in SI: like :func:`parse_quantity`, but a bare number is
    refused where the natural unit is not the SI one (``15`` for a pressure shown in bar
    would silently mean 15 Pa); raises ``ValueError`` saying which unit to give."""
    if isinstance(text, str) and _is_number(text.strip()) and display_unit != si_unit:
        _split_quantity(text)  # a non-finite or overlong number is named as such first
        # both readings named: the display unit a person usually types, and the SI
        # unit the number would be in a file or a script (pt_speed=2356.2 is rad/s)
        number = text.strip()
        si = f" or '{number} {si_unit}' (SI)" if si_unit and si_unit != "dimensionless" \
            else ""
        raise ValueError(f"give a unit, e.g. '{number} {display_unit}'{si}; a bare "
                         f"number is ambiguous here")
    return parse_quantity(text.strip() if isinstance(text, str) else text, si_unit)


def parse_value_list(spec: str, convert, max_count: int | None = None) -> list[float]:
    """``"start:stop:count"`` (evenly spaced) or ``"v1;v2;..."`` -> values, each text
    converted by ``convert(text)``; raises ``ValueError`` naming what is wrong.

    ``max_count`` (default :data:`~plants.limits.MAX_GRID_POINTS`) caps the count, checked
    before any value is made; the text is at most :data:`~plants.limits.MAX_LIST_TEXT`
    characters.
    """
    limit = MAX_GRID_POINTS if max_count is None else max_count
    if len(spec) > MAX_LIST_TEXT:
        raise ValueError(f"a value list of {len(spec)} characters (at most {MAX_LIST_TEXT})")
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise ValueError("a range is start:stop:count")
        count = parse_count(parts[2])
        if count > limit:
            raise ValueError(f"count {count} is more than the limit of {limit} "
                             f"(plants/limits.py)")
        lo, hi = (convert(p.strip()) for p in parts[:2])
        return [lo] if count == 1 else [lo + (hi - lo) * k / (count - 1) for k in range(count)]
    texts = [p.strip() for p in spec.split(";") if p.strip()]
    if len(texts) > limit:
        raise ValueError(f"{len(texts)} values, more than the limit of {limit} "
                         f"(plants/limits.py)")
    values = [convert(p) for p in texts]
    if not values:
        raise ValueError("no values")
    return values


def parse_count(text: str) -> int:
    """A count typed as a whole number >= 1 (at most 18 digits, so no huge integer is
    ever made); raises ``ValueError``."""
    text = text.strip()
    if not re.fullmatch(r"\+?\d{1,18}", text):
        raise ValueError(f"count {text[:40]!r} is not an integer")
    count = int(text)
    if count < 1:
        raise ValueError("count must be >= 1")
    return count
