"""Units at the edges: one pint registry, parsing and conversion to SI.

Inside turboctl every number is SI (Pa, m, m^3/s, kg/s, rad, rad/s, K, N, A). Parameter
files, the command line and the report accept and show engineering units; this module is
the only place that converts between the two.
"""

from __future__ import annotations

import math

import pint

__all__ = ["ureg", "to_si", "from_si", "parse_quantity", "parse_typed_value", "parse_value_list",
           "format_value"]

ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
ureg.define("percent_stroke = 0.01 = pct_stroke")


def _unit(unit: str):
    try:
        return ureg.Unit(unit)
    except Exception as exc:  # pint raises several types for a bad unit string
        raise ValueError(f"unknown unit {unit!r}") from exc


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
    """
    target = _unit(si_unit)
    if isinstance(text, bool):
        raise ValueError(f"expected a number or a quantity, got {text!r}")
    if isinstance(text, (int, float)):
        value = float(text)
    elif isinstance(text, str) and _is_number(text):
        value = float(text)
    elif isinstance(text, str):
        try:
            quantity = ureg.Quantity(text.strip())
        except Exception as exc:
            raise ValueError(f"cannot read {text!r} as a quantity") from exc
        if isinstance(quantity, (int, float)):
            value = float(quantity)
        else:
            if quantity.dimensionality != target.dimensionality:
                raise ValueError(
                    f"{text!r} has dimension {quantity.dimensionality}, "
                    f"expected that of {si_unit} ({target.dimensionality})"
                )
            value = float(quantity.to(target).magnitude)
    else:
        raise ValueError(f"expected a number or a quantity, got {text!r}")
    if not math.isfinite(value):
        raise ValueError(f"{text!r} is not a finite number")
    return value


def to_si(value: float, unit: str, si_unit: str) -> float:
    """Convert ``value`` given in ``unit`` to ``si_unit``."""
    return float(ureg.Quantity(value, _unit(unit)).to(_unit(si_unit)).magnitude)


def from_si(value: float, si_unit: str, unit: str) -> float:
    """Convert an SI ``value`` in ``si_unit`` to the display ``unit``."""
    return float(ureg.Quantity(value, _unit(si_unit)).to(_unit(unit)).magnitude)


def format_value(value: float, digits: int = 6) -> str:
    """Compact engineering formatting used by tables and the command line."""
    if value == 0:
        return "0"
    return f"{value:.{digits}g}"


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def parse_typed_value(text: str | float, si_unit: str, display_unit: str) -> float:
    """A value a person typed, in SI: like :func:`parse_quantity`, but a bare number is
    refused where the natural unit is not the SI one (``15`` for a pressure shown in bar
    would silently mean 15 Pa); raises ``ValueError`` saying which unit to give."""
    if isinstance(text, str) and _is_number(text.strip()) and display_unit != si_unit:
        raise ValueError(f"give a unit, e.g. '{text.strip()} {display_unit}'")
    return parse_quantity(text.strip() if isinstance(text, str) else text, si_unit)


def parse_value_list(spec: str, convert) -> list[float]:
    """``"start:stop:count"`` (evenly spaced) or ``"v1;v2;..."`` -> values, each text
    converted by ``convert(text)``; raises ``ValueError`` naming what is wrong."""
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise ValueError("a range is start:stop:count")
        try:
            count = int(parts[2])
        except ValueError:
            raise ValueError(f"count {parts[2]!r} is not an integer") from None
        if count < 1:
            raise ValueError("count must be >= 1")
        lo, hi = (convert(p.strip()) for p in parts[:2])
        return [lo] if count == 1 else [lo + (hi - lo) * k / (count - 1) for k in range(count)]
    values = [convert(p.strip()) for p in spec.split(";") if p.strip()]
    if not values:
        raise ValueError("no values")
    return values
