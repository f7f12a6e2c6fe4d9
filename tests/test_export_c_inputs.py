"""The exported C laws on invalid inputs (design.c_export): a defined behaviour, never a
NaN out.

A step whose measurement, setpoint or (governor) limit is not finite or not plausible
(design.c_export.input_checks) computes nothing: it returns the last valid command and
leaves the state as it was, with ``s->status`` saying which kind of input failed; a
setpoint outside its declared range is clamped to it (``SETPOINT_CLAMPED``).

The references are the Python discrete laws of design.ecu_law (the single source), fed
the same sequence with the invalid samples left out and the setpoints clipped: holding
means exactly that the law did not advance, so the C's commands on the valid samples
must be the Python law's on that shorter sequence (to 1e-12 relative in double, as on
valid vectors: measured bit-identical for the position loops), and on an invalid sample
exactly the command of the last valid one. The status words are compared with
design.c_export.guarded_outputs (the same rule written in Python around the law).
"""

from __future__ import annotations

import numpy as np
import pytest

from design import c_export as ce

pytestmark = pytest.mark.skipif(ce.compiler() is None, reason="no C compiler")

POSITION = ("igv", "pts", "fcu")
#: the governor's design is shared per process with the engine studies of the quick
#: report's worker (validation.engine_closed_loop.engine_design): grouped onto it
governor_group = pytest.mark.xdist_group("quick_report")

NAN, INF = float("nan"), float("inf")


@pytest.fixture(scope="module")
def governor():
    from validation.engine_closed_loop import engine_design

    _engine, outer = engine_design()
    ecu = outer["designs"]["governor"].loop.ecu
    return ce.governor_law(outer["selection"], outer["limits"], ecu.sample_time,
                           ecu.discretization)


def _faults(law, inputs):
    """``inputs`` with faults injected: the row -> (column, value) of each (the first
    row among them: a fault before any valid sample), and the setpoints put outside
    their range."""
    low, high = ce.setpoint_range(law)
    checks = ce.input_checks(law)
    bad = inputs.copy()
    n = len(bad)
    where = {0: (1, NAN), n // 7: (0, NAN), n // 5: (1, INF), n // 3: (0, -INF)}
    # a run of bad samples while the law is busy (a dropout)
    for k in range(n // 2, n // 2 + 6):
        where[k] = (1, NAN)
    for c in checks[1:]:  # each measurement (and limit) once non-finite, once implausible
        k = (c.column * 37) % (n - 20) + 10
        while k in where:
            k += 1
        where[k] = (c.column, NAN)
        if np.isfinite(c.low) or np.isfinite(c.high):
            k2 = k + 3
            while k2 in where:
                k2 += 1
            where[k2] = (c.column, (c.low - 1.0 - abs(c.low)) if np.isfinite(c.low)
                         else (c.high + 1.0 + abs(c.high)))
    for row, (col, value) in where.items():
        bad[row, col] = value
    clamp_rows = [k for k in range(n // 4, n // 4 + 20) if k not in where]
    for j, k in enumerate(clamp_rows):
        bad[k, 0] = high + (high - low) if j % 2 else low - 0.5 * (high - low)
    return bad, sorted(where), clamp_rows


def _check(law, name, samples):
    inputs = ce.test_vectors(law, samples)
    bad, invalid, clamp_rows = _faults(law, inputs)
    files = ce.generate(law)
    clib = ce.CLaw(law, ce.build_library(files, name))
    clib.init()
    cmds, statuses = [], []
    for row in bad:
        u, _flag = clib.step(row)
        cmds.append(u)
        statuses.append(clib.status)
    cmds, statuses = np.array(cmds), np.array(statuses)
    assert np.all(np.isfinite(cmds))
    # the Python law on the valid samples, setpoints clipped
    valid = np.array([k not in set(invalid) for k in range(len(bad))])
    low, high = ce.setpoint_range(law)
    clean = bad[valid].copy()
    clean[:, 0] = np.clip(clean[:, 0], low, high)
    py, _ = ce.law_outputs(law, clean)
    assert ce.match_error(cmds[valid], py) <= ce.DOUBLE_TOLERANCE
    # an invalid sample returns the last valid command (the held one before any)
    last = ce.held_command(law)
    for k in range(len(bad)):
        if valid[k]:
            last = cmds[k]
        else:
            assert cmds[k] == last, k
    # the status words, and the rule in Python
    bits = ce.STATUS_BITS
    assert np.all(statuses[~valid] & (bits["INVALID_MEASUREMENT"] | bits["INVALID_SETPOINT"]
                                      | bits["INVALID_LIMIT"]))
    assert np.all(statuses[clamp_rows] == bits["SETPOINT_CLAMPED"])
    assert np.count_nonzero(statuses[valid]) == len(clamp_rows)
    g_cmds, _g_flags, g_status = ce.guarded_outputs(law, bad)
    assert ce.match_error(cmds, g_cmds) <= ce.DOUBLE_TOLERANCE
    assert np.array_equal(g_status, statuses)
    # the float build holds and clamps alike
    single = ce.CLaw(law, ce.build_library(files, name, float_build=True), True)
    single.init()
    f_cmds = np.array([single.step(row)[0] for row in bad])
    assert np.all(np.isfinite(f_cmds))
    assert np.max(np.abs(f_cmds - cmds)) <= 1e-5 * ce.command_range(law)
    return invalid


@pytest.mark.parametrize("loop", POSITION)
def test_position_loop_holds_on_invalid_input_and_clamps_the_setpoint(loop):
    law = ce.position_law(loop)
    invalid = _check(law, loop, 400)
    assert len(invalid) >= 10


@governor_group
def test_governor_holds_on_invalid_input_and_clamps_the_setpoint(governor):
    invalid = _check(governor, "governor", 800)
    assert len(invalid) >= 15


@governor_group
def test_governor_a_cold_T1_of_zero_kelvin_is_refused_not_a_nan(governor):
    """T1 = 0 K (a broken thermocouple) would make the corrected speed infinite and the
    demand NaN: the step holds instead, flagging the measurement."""
    clib = ce.CLaw(governor, ce.build_library(ce.generate(governor), "governor"))
    row = ce.test_vectors(governor, 10)[0].copy()
    clib.init()
    first, _ = clib.step(row)
    names = ce.input_names(governor)
    row[names.index("T1")] = 0.0
    held, _ = clib.step(row)
    assert held == first and clib.status == ce.STATUS_BITS["INVALID_MEASUREMENT"]


def test_the_ranges_are_the_declared_ones():
    """The setpoint ranges come from the plants' declarations: the IGV stroke, the FCU's
    metering contour end, the engine's PT overspeed limit."""
    import plants

    igv = plants.load("igv")
    assert ce.setpoint_range(ce.position_law("igv")) == (0.0, igv.signal(
        "piston_position").high)
    fcu = plants.load("fcu")
    assert ce.setpoint_range(ce.position_law("fcu")) == (0.0, fcu.params.metering_contour_end)
    lvdt = ce.input_checks(ce.position_law("igv"))[1]
    assert lvdt.low < -3.0 and lvdt.high > 3.0  # +-3 V over the stroke, plus the margin


def test_readme_states_the_behaviour_and_every_check():
    law = ce.position_law("igv")
    text = ce.readme(law, 100)
    assert "## Invalid inputs: defined behaviour" in text
    for c in ce.input_checks(law):
        assert f"| {c.name} |" in text and f"IGV_STATUS_{c.status}" in text
    h = ce.generate(law)["turboctl_igv.h"]
    for k, v in ce.STATUS_BITS.items():
        if k != "INVALID_LIMIT":
            assert f"#define IGV_STATUS_{k} {v}" in h
    assert "#define IGV_SETPOINT_HIGH 0.06" in h
