"""Result objects of the validation stage: named checks, curves, figures, sections.

Everything the report shows is one of these, computed here; ``turboctl report`` only
renders them (HTML, ``summary.json``, one CSV per curve).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from plants.errors import TurboctlError

__all__ = ["Check", "Curve", "FigureSpec", "Table", "Section", "check_le", "check_ge",
           "check_between", "check_true", "guarded"]


@dataclass(frozen=True)
class Check:
    """One pass/fail check: ``value`` against ``limit`` (``relation`` says how)."""

    name: str
    passed: bool
    value: float | None
    limit: float | str | None
    unit: str
    relation: str = ""
    detail: str = ""
    reason: str = ""   # why ``value`` is None (see :attr:`value_reason`)

    @property
    def value_reason(self) -> str:
        """Why the check has no value ("" when it has one): the reason given, else a
        yes/no check's nature, else the failure its detail names."""
        if self.value is not None and math.isfinite(float(self.value)):
            return ""
        if self.reason:
            return self.reason
        if self.value is not None:
            return _nonfinite_reason(self.value)
        if self.relation == "is true":
            return ("a yes/no check: the condition holds" if self.passed
                    else "a yes/no check: the condition does not hold")
        return f"not computed: {self.detail}" if self.detail else "not computed"

    def as_dict(self) -> dict:
        def clean(v):
            if isinstance(v, (float, np.floating)):
                return float(v) if math.isfinite(v) else None
            return v

        out = {"name": self.name, "passed": bool(self.passed), "value": clean(self.value),
               "limit": clean(self.limit), "unit": self.unit, "relation": self.relation,
               "detail": self.detail}
        if out["value"] is None:
            out["reason"] = self.value_reason
        return out


def _nonfinite_reason(value) -> str:
    """The reason a non-finite value is reported without a number."""
    if value is None:
        return "no value computed"
    v = float(value)
    if math.isnan(v):
        return "the value is not a number (nan): the quantity could not be evaluated"
    return (f"the value is {'+' if v > 0 else '-'}inf: unbounded, or a time whose event "
            f"never came within the run")


def _finite(value) -> bool:
    return value is not None and math.isfinite(float(value))


def check_le(name: str, value: float, limit: float, unit: str = "", detail: str = "") -> Check:
    """Passes when ``value <= limit`` (a NaN value fails)."""
    ok = _finite(value) and float(value) <= limit
    return Check(name, ok, float(value) if _finite(value) else None, limit, unit, "<=", detail,
                 "" if _finite(value) else _nonfinite_reason(value))


def check_ge(name: str, value: float, limit: float, unit: str = "", detail: str = "") -> Check:
    """Passes when ``value >= limit`` (a NaN value fails)."""
    ok = _finite(value) and float(value) >= limit
    return Check(name, ok, float(value) if _finite(value) else None, limit, unit, ">=", detail,
                 "" if _finite(value) else _nonfinite_reason(value))


def check_between(name: str, value: float, low: float, high: float, unit: str = "",
                  detail: str = "") -> Check:
    ok = _finite(value) and low <= float(value) <= high
    return Check(name, ok, float(value) if _finite(value) else None, f"[{low:g}, {high:g}]",
                 unit, "in", detail, "" if _finite(value) else _nonfinite_reason(value))


def check_true(name: str, condition: bool, detail: str = "") -> Check:
    return Check(name, bool(condition), None, None, "", "is true", detail)


@dataclass
class Curve:
    """Data of one plotted curve family, written as CSV: a shared x column and y columns."""

    name: str
    x_label: str
    x: np.ndarray
    columns: dict[str, np.ndarray]

    def csv(self) -> str:
        header = [self.x_label] + list(self.columns)
        rows = [",".join(header)]
        data = [np.asarray(self.x)] + [np.asarray(c) for c in self.columns.values()]
        for k in range(len(self.x)):
            rows.append(",".join(f"{col[k]:.10g}" for col in data))
        return "\n".join(rows) + "\n"


@dataclass
class FigureSpec:
    """A figure to render: a callable drawing into a matplotlib Figure, and its caption."""

    name: str
    caption: str
    draw: Callable | None = None  # draw(fig) -> None
    figure: object = None  # or a finished matplotlib Figure


@dataclass
class Table:
    title: str
    columns: Sequence[str]
    rows: list[dict]


@dataclass
class Section:
    """A report section: text, checks, tables, figures, curves and subsections."""

    key: str
    title: str
    text: str = ""
    checks: list[Check] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    figures: list[FigureSpec] = field(default_factory=list)
    curves: list[Curve] = field(default_factory=list)
    subsections: list[Section] = field(default_factory=list)

    def all_checks(self) -> list[Check]:
        out = list(self.checks)
        for sub in self.subsections:
            out.extend(sub.all_checks())
        return out

    def all_curves(self) -> list[tuple[str, Curve]]:
        out = [(self.key, c) for c in self.curves]
        for sub in self.subsections:
            out.extend((f"{self.key}/{k}", c) for k, c in sub.all_curves())
        return out

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.all_checks())


def guarded(key: str, title: str, fn: Callable[[], Section | list[Section]]) -> list[Section]:
    """Run ``fn``; if it raises one of turboctl's errors (or a numerical one), return a
    section with one failed check naming the error, so that one broken part never hides
    the others and is never skipped silently."""
    try:
        result = fn()
    except (TurboctlError, ArithmeticError, ValueError, RuntimeError) as exc:
        return [Section(key, title, checks=[Check(f"{title}: computed", False, None, None, "",
                                                  "", f"{type(exc).__name__}: {exc}")])]
    return result if isinstance(result, list) else [result]
