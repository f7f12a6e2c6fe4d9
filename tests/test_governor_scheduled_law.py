"""The shipped governor's gains scheduled on corrected HP speed inside the limiter
selection (design.selection.GovernorGainSchedule in design.selection.selection_graph, the
discrete design.ecu_law.LimiterSelectionLaw).

References: the shipped schedule artifact's JSON read directly (design/data/
governor-full.schedule.json, not through the class under test), a plain-Python step of
the law written here from the equations of docs/design.md, and the fixed-gain law with
the gains design.governor.corrected_schedule_controller gives at a frozen point. A small
hand-made selection (governor + one TIT limiter that never selects, an HP-speed sensor)
keeps the file fast: no engine design.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from design.artifacts import default_artifact_path, schedule_from_dict
from design.ecu_law import LimiterSelectionLaw
from design.governor import (
    LimiterSelection,
    corrected_gain_factor,
    corrected_schedule_controller,
    shipped_governor_schedule,
)
from design.selection import STANDARD_TEMPERATURE, GovernorGainSchedule

DT = 1e-3
BIAS = 0.08
TT = 0.2
RPM = math.pi / 30.0
#: TIT limiter gains (it never selects here: its limit is far above the TIT)
TIT_GAINS = (2e-5, 1e-5, 1)


@pytest.fixture(scope="module")
def artifact():
    return json.loads(default_artifact_path("governor", "schedule").read_text())


@pytest.fixture(scope="module")
def table(artifact):
    return (np.asarray(artifact["axes"]["corrected_hp_speed"]),
            np.asarray(artifact["gains"]["kp"]), np.asarray(artifact["gains"]["ki"]))


def _selection(gov=None, fixed=(1e-4, 4e-5, 1)):
    return LimiterSelection({"governor": fixed, "tit_limiter": TIT_GAINS}, fuel_min=0.0,
                            fuel_max=0.2, bias=BIAS, tracking_time=TT,
                            signals={"governor": "pt_speed", "tit_limiter": "tit"},
                            sensors={"hp_speed": 0.01} if gov is not None else {},
                            governor_schedule=gov)


@pytest.fixture(scope="module")
def law():
    gov = shipped_governor_schedule()
    assert gov is not None
    return LimiterSelectionLaw(_selection(gov), DT, method="tustin")


def _inputs(law, *, ref, pt, hp, t1, tit=1200.0, tit_limit=2000.0):
    vals = {"pt_speed_reference": ref, "pt_speed": pt, "tit": tit, "hp_speed": hp,
            "T1": t1, "tit_limiter_limit": tit_limit}
    return np.array([vals[n] for n in law.input_names], dtype=float)


def _first_step(law, nc, t1, error=2.0, demand=None):
    """One step from rest (sensors at the measurements) with PT-speed error ``error``
    at corrected speed ``nc`` and ``T1``: (kp, ki) the law applied, solved from the
    demand and the governor's integrator."""
    hp = nc * math.sqrt(t1 / STANDARD_TEMPERATURE)
    u = _inputs(law, ref=2400.0, pt=2400.0 - error, hp=hp, t1=t1)
    x0 = law.initial_state(demand, dict(zip(law.input_names, u)))
    x1, w, sel = law.step(x0, u)
    assert sel == 0
    ki = (x1[0] - x0[0]) / (DT * error)
    kp = (w - BIAS - x0[0]) / error - 0.5 * DT * ki
    return kp, ki, w


def test_the_shipped_table_is_the_artifact(table):
    speeds, kp, ki = table
    gov = shipped_governor_schedule()
    assert np.array_equal(gov.speeds, speeds) and np.array_equal(gov.kp, kp)
    assert np.array_equal(gov.ki, ki) and "governor-full.schedule.json" in gov.source
    # the schedule covers the operating line's corrected speeds (36,000-46,000 rpm)
    assert speeds[0] == pytest.approx(36000 * RPM) and speeds[-1] == pytest.approx(46000 * RPM)


@pytest.mark.parametrize("t1", (288.15, 243.15, 323.15))
def test_gains_at_grid_points_are_the_schedules(law, table, t1):
    """At every breakpoint the law's kp, ki are the table's times 1/sqrt(theta)."""
    speeds, kp_t, ki_t = table
    f = 1.0 / math.sqrt(t1 / 288.15)
    for i, nc in enumerate(speeds):
        kp, ki, _ = _first_step(law, nc, t1)
        assert kp == pytest.approx(kp_t[i] * f, rel=1e-9)
        assert ki == pytest.approx(ki_t[i] * f, rel=1e-9)


@pytest.mark.parametrize("rpm", (37000.0, 39500.0, 41234.5, 45900.0, 30000.0, 52000.0))
def test_gains_interpolate_between_and_clamp_outside(law, table, rpm):
    """Linear between breakpoints; held at the end values outside (off-grid, clamped)."""
    speeds, kp_t, ki_t = table
    nc = rpm * RPM
    c = min(max(nc, speeds[0]), speeds[-1])
    j = min(int(np.searchsorted(speeds, c, side="right")) - 1, len(speeds) - 2)
    t = (c - speeds[j]) / (speeds[j + 1] - speeds[j])
    want_kp = (1 - t) * kp_t[j] + t * kp_t[j + 1]
    want_ki = (1 - t) * ki_t[j] + t * ki_t[j + 1]
    kp, ki, _ = _first_step(law, nc, 288.15)
    assert kp == pytest.approx(want_kp, rel=1e-9) and ki == pytest.approx(want_ki, rel=1e-9)
    assert GovernorGainSchedule(tuple(speeds), tuple(kp_t), tuple(ki_t)).clamped(nc) == (
        nc != c)


def test_no_demand_jump_when_the_corrected_speed_crosses_a_breakpoint(law, table):
    """Bumpless: the demand is continuous in N_c across a breakpoint (the interpolated
    gains are), and with a held integral and zero error a jump of N_c across the whole
    table leaves the demand exactly where it was (the integral state is the fuel
    contribution, so a gain change does not move it)."""
    speeds = table[0]
    for bp in speeds[1:-1]:
        below = _first_step(law, bp - 1e-6, 288.15, error=3.0, demand=0.06)[2]
        above = _first_step(law, bp + 1e-6, 288.15, error=3.0, demand=0.06)[2]
        assert abs(above - below) < 1e-12
    # at rest at 0.06 kg/s at 37,000 rpm corrected, then N_c steps to 45,000 rpm
    t1 = 288.15
    u = _inputs(law, ref=2400.0, pt=2400.0, hp=37000 * RPM, t1=t1)
    x = law.initial_state(0.06, dict(zip(law.input_names, u)))
    demands = []
    for k in range(200):
        hp = (37000 if k < 50 else 45000) * RPM
        x, w, sel = law.step(x, _inputs(law, ref=2400.0, pt=2400.0, hp=hp, t1=t1))
        demands.append(w)
        assert sel == 0
    assert np.max(np.abs(np.asarray(demands) - 0.06)) < 1e-15


def test_ramp_across_breakpoints_has_no_step(law, table):
    """A steady error with N_c ramping over three breakpoints: no sample's demand change
    exceeds what the continuous law allows (the steepest gain slope of the table times
    the ramp's step, plus the integral's step): a jump anywhere would."""
    speeds, kp_t, ki_t = table
    t1, err = 300.0, 2.0
    s = math.sqrt(t1 / STANDARD_TEMPERATURE)
    f = 1.0 / s
    n = 800
    nc = np.linspace(38500, 44500, n) * RPM
    u0 = _inputs(law, ref=2400.0, pt=2400.0 - err, hp=nc[0] * s, t1=t1)
    x = law.initial_state(0.06, dict(zip(law.input_names, u0)))
    ws = []
    for k in range(n):
        x, w, _ = law.step(x, _inputs(law, ref=2400.0, pt=2400.0 - err, hp=nc[k] * s,
                                      t1=t1))
        ws.append(w)
    step = nc[1] - nc[0]
    slope_kp = np.max(np.abs(np.diff(kp_t) / np.diff(speeds)))
    slope_ki = np.max(np.abs(np.diff(ki_t) / np.diff(speeds)))
    bound = f * err * (slope_kp * step + 0.5 * DT * slope_ki * step + DT * np.max(ki_t))
    dw = np.abs(np.diff(ws))
    assert np.max(dw) <= 1.05 * bound
    assert np.max(dw) > 0.3 * bound   # the bound is not loose enough to hide a jump


def _python_step(gov, q, ys, u, names):
    """One sample of the scheduled law, by hand (docs/design.md; the governor selected,
    nothing saturated): sensor, N_c, gains, demand, integrators."""
    m = dict(zip(names, u))
    ys = ys + (1 - math.exp(-DT / 0.01)) * (m["hp_speed"] - ys)
    theta = m["T1"] / 288.15
    nc = ys / math.sqrt(theta)
    c = min(max(nc, gov.speeds[0]), gov.speeds[-1])
    kp = np.interp(c, gov.speeds, gov.kp) / math.sqrt(theta)
    ki = np.interp(c, gov.speeds, gov.ki) / math.sqrt(theta)
    e0 = m["pt_speed_reference"] - m["pt_speed"]
    e1 = m["tit_limiter_limit"] - m["tit"]
    w0 = BIAS + kp * e0 + q[0] + 0.5 * DT * ki * e0
    q0 = q[0] + DT * ki * e0
    q1 = q[1] + DT * (TIT_GAINS[1] * e1 + (w0 - BIAS - q[1]) / TT)
    return np.array([q0, q1]), ys, w0


def test_casadi_law_equals_the_python_law(law):
    """The CasADi graph (LimiterSelectionLaw) and a plain-Python step agree over a
    random sequence sweeping N_c beyond both ends of the table on three days."""
    rng = np.random.default_rng(13)
    gov = law.selection.governor_schedule
    n = 600
    t1 = np.repeat([243.15, 288.15, 323.15], n // 3)
    nc = np.concatenate([np.linspace(34000, 48000, n // 3)] * 3) * RPM
    hp = nc * np.sqrt(t1 / 288.15)
    pt = 2400.0 + 5.0 * np.sin(np.arange(n) / 37.0) + 0.5 * rng.standard_normal(n)
    rows = [_inputs(law, ref=2400.0, pt=p, hp=h, t1=t) for p, h, t in zip(pt, hp, t1)]
    x = law.initial_state(0.07, dict(zip(law.input_names, rows[0])))
    q, ys = x[:2].copy(), x[2]
    for u in rows:
        x, w, sel = law.step(x, u)
        q, ys, w_py = _python_step(gov, q, ys, u, law.input_names)
        assert sel == 0
        assert w == pytest.approx(w_py, rel=1e-12)
        assert x[:2] == pytest.approx(q, rel=1e-12, abs=1e-15)


def test_frozen_point_is_the_designs_corrected_controller(law, artifact):
    """At a frozen corrected speed and T1 the scheduled law is the fixed-gain law with
    the gains of design.governor.corrected_schedule_controller (the design's reading of
    its schedule), sample for sample."""
    gs = schedule_from_dict(artifact)
    for rpm, t1 in ((38700.0, 250.0), (43100.0, 318.15)):
        nc = rpm * RPM
        ctrl = corrected_schedule_controller(gs, nc, t1, warn=False)
        fixed = LimiterSelectionLaw(_selection(None, (ctrl.gains["kp"], ctrl.gains["ki"],
                                                      1)), DT)
        assert fixed.selection.governor_schedule is None
        hp = nc * math.sqrt(t1 / 288.15)
        pt = 2400.0 - 4.0 * np.cos(np.arange(300) / 20.0)
        w_s, k_s, _ = law.run([_inputs(law, ref=2400.0, pt=p, hp=hp, t1=t1) for p in pt])
        # the fixed law measures neither hp_speed nor T1: its own input vector
        w_f, k_f, _ = fixed.run([_inputs(fixed, ref=2400.0, pt=p, hp=hp, t1=t1)
                                 for p in pt])
        np.testing.assert_allclose(w_s, w_f, rtol=1e-12)
        assert np.array_equal(k_s, k_f)
    assert corrected_gain_factor(318.15) == pytest.approx(1 / math.sqrt(318.15 / 288.15))


def test_continuous_block_and_fixed_law_stay_available(table):
    """The continuous LimiterSelection with the schedule is at rest at rest; without
    one (None) the fixed gains act, and replaced() keeps or drops the table."""
    gov = GovernorGainSchedule(*(tuple(v) for v in table))
    sel = _selection(gov)
    assert "hp_speed" in sel.input_names and "T1" in sel.input_names
    u = np.array([2400.0, 2400.0, 1200.0, 4300.0, 288.15, 2000.0])
    assert list(sel.input_names) == ["pt_speed_reference", "pt_speed", "tit", "hp_speed",
                                     "T1", "tit_limiter_limit"]
    x0 = sel.initial_state(0.07, dict(zip(sel.input_names, u)))
    dx, y = sel.function()(x0, u)
    # the governor (selected) and the HP sensor at rest (the TIT limiter tracks)
    assert abs(float(dx[0])) < 1e-12 and abs(float(dx[2])) < 1e-12
    assert float(y[0]) == pytest.approx(0.07)
    assert sel.replaced().governor_schedule is gov
    assert sel.replaced(governor_schedule=None).governor_schedule is None
    plain = _selection(None)
    assert "hp_speed" not in plain.input_names
    with pytest.raises(ValueError):
        GovernorGainSchedule((1.0, 1.0), (1.0, 2.0), (1.0, 2.0))


def test_the_defaults_regenerate_the_governor_table():
    """python3 -m design.defaults --loop governor rewrites the shipped table (the full
    grid only; the other loops' artifacts are not touched)."""
    from design.defaults import _artifacts

    paths = [p.name for p, _ in _artifacts(["governor"], ("full", "quick"))]
    assert paths == ["governor-full.schedule.json"]
    assert not _artifacts(["governor"], ("quick",))
    assert "governor-full.schedule.json" in [p.name for p, _ in _artifacts(None, ("full",))]
