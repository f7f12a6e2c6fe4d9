"""The operating-point words every command shares.

``design --at stroke_fraction=0.5`` names a loop's scheduling variable
(:class:`design.registry.SchedulingVariable`); the plant commands (``trim --fix``,
``linearize``/``bode``/``step --at``, ``static --fix``) accept the same words for the same
plant, each read through the variable's own map to the plant signal it fixes
(``stroke_fraction`` -> ``piston_position = value * stroke``, ``valve_fraction`` ->
``metering_valve_position = value * metering_contour_end``), so one word means one thing
on every command. A plant signal's own name always wins; a percentage of a signal with a
rated value (``shaft_power=70 %``) is the signal's business (:func:`turboctl.common.signal_value`).
"""

from __future__ import annotations

import math
import re

from plants.errors import SignalError

__all__ = ["point_words", "word_value"]

_PERCENT = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*%\s*")


def point_words(plant) -> dict:
    """``{word: SchedulingVariable}``: the scheduling variables of the registered loops on
    ``plant`` (by its name) that fix one of its signals and are not themselves one."""
    from design.registry import loop_definitions

    names = set(plant.state_names) | set(plant.input_names) | set(plant.output_names)
    out = {}
    for d in loop_definitions():
        if d.plant != plant.name:
            continue
        for var in d.scheduling:
            if var.signal in names and var.name not in names and var.kind in ("state",
                                                                                "input"):
                out.setdefault(var.name, var)
    return out


def word_value(plant, name: str, text: str, option: str) -> tuple[str, float] | None:
    """``(signal, SI value)`` for an operating-point word ``name=text`` of ``plant``, or
    None when ``name`` is no such word. A fraction is typed bare (``0.3``) or in percent
    (``30 %``); refused (SignalError, naming the word): not a number, outside the
    variable's interval or outside the declared range of the signal it fixes."""
    var = point_words(plant).get(name)
    if var is None:
        return None
    m = _PERCENT.fullmatch(text) if not var.unit else None
    try:
        if m is not None:
            value = float(m.group(1)) / 100.0
        else:
            from plants.units import parse_typed_value

            si = var.unit or "dimensionless"
            value = parse_typed_value(text, si, var.display_unit or si)
    except ValueError as exc:
        raise SignalError(f"{option} {name}={text[:60]}: {exc}") from None
    if not math.isfinite(value):
        raise SignalError(f"{option} {name}={text[:60]}: not a finite number")
    from design.errors import DesignError

    try:
        var.check(plant, value, plant.name)
    except DesignError as exc:
        raise SignalError(f"{option} {exc}") from None
    return var.signal, var.to_signal(plant, value)
