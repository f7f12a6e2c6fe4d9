"""The report's metric table shows each metric in its display unit through the one unit
registry (no hand-written factor); the references are the conversions done by hand."""
import math

import pytest

from validation.loop_figures import METRIC_TEXT, metric_table_rows


def _row(metrics, words):
    return next(r for r in metric_table_rows(metrics) if r["metric"].startswith(words))


@pytest.mark.parametrize("key, si_value, shown, unit", [
    ("settling_time_s", 0.0123, 12.3, "ms"),
    ("rise_time_s", 0.004, 4.0, "ms"),
    ("load_error", 2.5e-4, 0.25, "mm"),
    ("steady_state_error", 0.0031, 0.31, "%"),
    ("phase_margin_deg", 61.0, 61.0, "deg"),
])
def test_metric_shown_in_display_unit(key, si_value, shown, unit):
    row = _row({key: si_value}, METRIC_TEXT[key][0])
    assert row["unit"] == unit
    assert math.isclose(row["value"], shown, rel_tol=1e-12)


def test_every_metric_declares_a_convertible_unit_pair():
    for key, (_words, si_unit, unit, _note) in METRIC_TEXT.items():
        row = _row({key: 1.0}, METRIC_TEXT[key][0])
        assert math.isfinite(row["value"]), key
        if unit == si_unit:
            assert row["value"] == 1.0, key


def test_infinite_margin_keeps_its_reason():
    row = _row({"gain_margin_db": math.inf}, "gain margin (gain increase)")
    assert row["value"] == "+inf" and "no crossing" in row["note"]
