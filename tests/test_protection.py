"""Acceleration / deceleration schedules (design.protection), their data file, the FCU
authority check, and the extended limiter selection (schedules, sensors, PT limiter)."""

import math

import casadi as ca
import numpy as np
import pytest

import plants
from design.ecu_law import LimiterSelectionLaw
from design.governor import LimiterSelection
from design.protection import (
    DEFAULT_PATH,
    EngineSchedules,
    check_schedules,
    fcu_authority,
    fcu_max_delivery,
    load_schedules,
    main,
    write_schedules,
)
from linearize import nominal_operating_point, trim
from plants.errors import ParameterError
from plants.integration import scaled_integrator

RPM = math.pi / 30


@pytest.fixture(scope="module")
def engine():
    return plants.load("engine")


@pytest.fixture(scope="module")
def shipped():
    return load_schedules()


# ------------------------------------------------------------------ the data file
def test_shipped_schedules_load_in_si_and_bracket_the_steady_line(shipped):
    n = np.asarray(shipped.accel_speed)
    assert np.all(np.diff(n) > 0)
    # 68 % (below idle, 70-73 % with the vanes scheduled) to 115 % of the design
    # corrected HP speed, 44,500 rpm
    assert n[0] / RPM == pytest.approx(0.68 * 44500, rel=2e-3)
    assert n[-1] / RPM == pytest.approx(1.15 * 44500, rel=2e-3)
    acc, dec = np.asarray(shipped.accel_ratio), np.asarray(shipped.decel_ratio)
    steady = np.asarray(shipped.design["acceleration"]["steady_hpc_surge_margin"])
    assert steady.size == n.size
    # Wf/P3 in kg/(s Pa): the design point's 0.0804 kg/s over 1.41 MPa is 5.7e-8
    assert 3e-8 < acc[8] < 1e-7
    assert np.all(dec < acc)
    assert shipped.design["hpc_surge_margin_min"] == 0.1
    assert shipped.design["lpc_surge_margin_min"] == 0.08


def _edit(text, section, key, fn):
    """``text`` with the list ``key = [...]`` of table ``[section]`` replaced by
    ``fn(list of its items as text)``."""
    out, current = [], None
    for line in text.split("\n"):
        if line.startswith("["):
            current = line.strip("[]")
        elif current == section and line.startswith(f"{key} = ["):
            items = line[len(key) + 4:-1].split(", ")
            line = f"{key} = [{', '.join(fn(items))}]"
        out.append(line)
    return "\n".join(out)


def _write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("edit,match", [
    (lambda t: t.replace("[design]", "[design]\nhpc_surge_margn = 0.1"),
     r"unknown key \[design\] 'hpc_surge_margn' \(did you mean 'hpc_surge_margin_min'"),
    (lambda t: t.replace("[meta]", "[metas]\n[meta]"), r"unknown key 'metas'.*'meta'"),
    (lambda t: t.replace('fuel_ratio_unit = "kg/(h*kPa)"', 'fuel_ratio_unit = "kg/h"', 1),
     r"\[acceleration\] fuel_ratio_unit = 'kg/h' is not a unit of kg/\(s\*Pa\)"),
    (lambda t: _edit(t, "acceleration", "fuel_ratio", lambda v: ["nan"] + v[1:]),
     r"\[acceleration\] fuel_ratio' has a value that is not finite"),
    (lambda t: _edit(t, "deceleration", "corrected_hp_speed",
                     lambda v: [v[1], v[0]] + v[2:]),
     r"\[deceleration\] corrected_hp_speed must increase \(breakpoint 2\)"),
    (lambda t: _edit(t, "deceleration", "fuel_ratio", lambda v: ["0.5"] + v[1:]),
     r"deceleration schedule is not below the acceleration schedule at corrected HP "
     r"speed 30260 rpm"),
    (lambda t: _edit(t, "acceleration", "fuel_ratio", lambda v: v[1:]),
     r"\[acceleration\] needs >= 2 breakpoints and one fuel_ratio each \(12 speeds, 11"),
    (lambda t: t.replace('kind = "engine_schedules"', 'kind = "parameters"'), r"kind"),
])
def test_a_bad_schedules_file_gets_one_clear_error(tmp_path, edit, match):
    text = DEFAULT_PATH.read_text()
    bad = edit(text)
    assert bad != text
    with pytest.raises(ParameterError, match=match):
        load_schedules(_write(tmp_path, bad))


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(ParameterError, match="no such"):
        load_schedules(tmp_path / "none.toml")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_schedules(_write(tmp_path, "[meta\n"))


def test_write_reads_back_refuses_to_replace_and_check_flags_a_stale_file(tmp_path, engine):
    out = tmp_path / "new.toml"
    write_schedules(out, engine)
    new, old = load_schedules(out), load_schedules()
    np.testing.assert_allclose(new.accel_ratio, old.accel_ratio, rtol=1e-5)
    with pytest.raises(ParameterError, match="exists; not replaced"):
        write_schedules(out, engine)
    with pytest.raises(ParameterError, match="no such folder"):
        write_schedules(tmp_path / "none" / "x.toml", engine)
    # the shipped file is the model's design (regenerate it after recalibrating)
    assert check_schedules(engine=engine) == []
    stale = _edit(out.read_text(), "acceleration", "fuel_ratio",
                  lambda v: [repr(1.05 * float(v[0]))] + v[1:])
    path = _write(tmp_path, stale, "stale.toml")
    diffs = check_schedules(path, engine=engine)
    assert len(diffs) == 1 and diffs[0].startswith("accel ratio[0]")
    assert main(["--check", "--file", str(path)]) == 1
    assert main(["--check", "--file", str(tmp_path / "none.toml")]) == 2


# ------------------------------------------------------------------ the design
def _frozen(engine, op, fuel):
    """The engine at fuel flow ``fuel`` with the three spools frozen at ``op``'s speeds
    (their equations dropped), the other inputs of ``op``: an independent re-solve."""
    fix = {s: float(op.state(s)) for s in ("lp_speed", "hp_speed", "pt_speed")}
    for n in ("igv_angle", "pts_angle", "load_torque"):
        fix[n] = float(op.input(n))
    return trim(engine, fix={**fix, "fuel_flow": fuel}, initial=op,
                derivatives={s: None for s in fix if s.endswith("_speed")})


def test_design_point_breakpoint_keeps_the_hpc_margin_and_the_flameout_margin(engine,
                                                                              shipped):
    """At the design point (100 % corrected speed, a breakpoint): fuel raised at frozen
    rotors until Wf/P3 is the schedule's puts the binding constraint (the file's
    ``governed_by``: today the HPC) exactly at its minimum and the others within theirs
    (HPC >= 10 %, LPC >= 8 %, TIT <= 2200 K); at the deceleration schedule's Wf/P3 the
    fuel-air ratio is 1.2 x the flameout limit (0.006)."""
    op = nominal_operating_point(engine)
    n_c = float(op.output("hp_speed"))  # ISA: corrected = physical
    assert n_c == pytest.approx(shipped.accel_speed[8], rel=1e-5)  # 7 digits in the file
    for ratio, check in ((shipped.accel(n_c), "accel"), (shipped.decel(n_c), "decel")):
        fuel = ratio * float(op.output("p3"))
        for _ in range(20):  # fixed point on Wf = ratio * P3(Wf)
            pt = _frozen(engine, op, fuel)
            fuel = ratio * float(pt.output("p3"))
        assert float(pt.input("fuel_flow")) / float(pt.output("p3")) == \
            pytest.approx(ratio, rel=1e-4)
        if check == "accel":
            room = {"hpc": float(pt.output("hpc_surge_margin")) - 0.10,
                    "lpc": float(pt.output("lpc_surge_margin")) - 0.08,
                    "tit": (2200.0 - float(pt.output("tit"))) / 2200.0}
            assert room[shipped.governed_by[8]] == pytest.approx(0.0, abs=2e-3)
            assert min(room.values()) > -2e-3
        else:
            assert float(pt.output("fuel_air_ratio")) == pytest.approx(0.006, rel=5e-3)


# ------------------------------------------------------------------ FCU authority
def test_fcu_full_opening_delivery_is_the_fcu_files_figure():
    # plants/data/fcu.toml sizes the metering bore for 0.110 kg/s at the 4 bar head
    assert fcu_max_delivery() == pytest.approx(0.110, rel=1e-3)


def test_fcu_authority_cases_and_verdict(engine, shipped):
    r = fcu_authority(shipped, engine)
    c, beyond = r["cases"], r["beyond_rating"]
    assert c["rated"]["fuel_flow"] == pytest.approx(
        float(engine.params.fuel_flow_nominal), rel=1e-6)
    # the recalibrated engine (variable c_p) burns 308 kg/h at rated; the acceleration
    # schedule asks 355 kg/h there: the valve is sized for 10 % above that
    assert c["isa_accel"]["fuel_flow"] > c["rated"]["fuel_flow"]
    assert c["isa_accel"]["headroom"] == pytest.approx(0.116, abs=0.01)
    # the cold day's flat-rated maximum takes less fuel than rated at ISA (a cold engine is
    # more efficient), and so does the acceleration schedule there
    assert c["cold_rated"]["fuel_flow"] < c["rated"]["fuel_flow"]
    assert c["cold_accel"]["fuel_flow"] < c["isa_accel"]["fuel_flow"]
    # -30 C at the HP-speed limit (beyond the flat rating: a load larger than the
    # drivetrain): denser air, 114 % corrected speed, far more fuel; reported, not counted
    assert beyond["cold_hp_limit"]["fuel_flow"] > 1.5 * c["rated"]["fuel_flow"]
    assert beyond["cold_hp_limit"]["headroom"] < 0.0
    assert beyond["cold_hp_limit_accel"]["fuel_flow"] > beyond["cold_hp_limit"]["fuel_flow"]
    worst = max(v["fuel_flow"] for v in c.values())
    assert r["ok"] == (r["delivery"] >= 1.1 * worst)
    assert r["resize_factor"] == pytest.approx(max(1.0, 1.1 * worst / r["delivery"]),
                                               rel=1e-9)
    assert r["ok"] and r["resize_factor"] == 1.0
    assert main(["--fcu"]) == 0


def test_fcu_authority_fails_on_a_small_valve(engine, shipped, monkeypatch):
    # the verdict can fail: the valve sized before the recalibration (0.10 kg/s) lacks
    # the 10 % above the acceleration schedule at rated
    import design.protection as protection
    monkeypatch.setattr(protection, "fcu_max_delivery", lambda fcu_params=None: 0.10)
    r = fcu_authority(shipped, engine)
    assert not r["ok"]
    assert r["resize_factor"] == pytest.approx(1.1 * r["cases"]["isa_accel"]["fuel_flow"] / 0.10,
                                               rel=1e-9)


# ------------------------------------------------------------------ the selection
def _schedules():
    """Synthetic: Wf/P3 max 1e-7, min 2e-8 kg/(s Pa), flat over 1000-5000 rad/s."""
    return EngineSchedules((1000.0, 5000.0), (1e-7, 1e-7), (1000.0, 5000.0), (2e-8, 2e-8))


def _selection(sensors=None, compensation=None, loops=None):
    loops = loops or {"governor": (1e-4, 1e-4, 1), "tit_limiter": (1e-4, 1e-4, 1),
                      "pt_speed_limiter": (1e-3, 1e-5, 1)}
    return LimiterSelection(loops, fuel_min=0.001, fuel_max=0.4, bias=0.08,
                            tracking_time=0.2, schedules=_schedules(), sensors=sensors,
                            compensation=compensation,
                            signals={"pt_speed_limiter": "pt_speed"})


def test_selection_inputs_follow_the_contract(engine):
    sel = _selection(sensors={"tit": 0.5, "p3": 0.02})
    assert sel.input_names == ["pt_speed_reference", "pt_speed", "tit", "hp_speed", "p3",
                               "T1", "tit_limiter_limit", "pt_speed_limiter_limit"]
    for n in sel.input_names:
        assert n == "pt_speed_reference" or n.endswith("_limit") or n in engine.output_names
    assert sel.state_names == ["governor_integral", "tit_limiter_integral",
                               "pt_speed_limiter_integral", "tit_sensor", "p3_sensor"]
    with pytest.raises(Exception, match="sensor for 'nh'"):
        _selection(sensors={"nh": 0.1})
    with pytest.raises(Exception, match="> 0 s"):
        _selection(sensors={"tit": -1.0})
    with pytest.raises(Exception, match="compensated signal needs its sensor"):
        _selection(sensors={"p3": 0.02}, compensation={"tit": 0.05})


def _u(sel, **v):
    base = {"pt_speed_reference": 2356.0, "pt_speed": 2356.0, "tit": 1400.0,
            "hp_speed": 4000.0, "p3": 1.0e6, "T1": 288.15, "tit_limiter_limit": 2200.0,
            "pt_speed_limiter_limit": 2430.0}
    base.update(v)
    return np.array([base[n] for n in sel.input_names])


def test_schedules_bound_the_demand_and_every_integrator_tracks_it():
    sel = _selection()
    f = sel.function()
    x = np.zeros(3)
    # speed far below the reference: the governor asks 0.08 + 1e-4 * 1000 = 0.18 kg/s,
    # the acceleration schedule allows 1e-7 * 1e6 = 0.1 kg/s
    dx, y = f(x, _u(sel, pt_speed=1356.0, tit=400.0))
    assert float(y[0]) == pytest.approx(0.1, rel=1e-9) and float(y[1]) == 3
    # bounded by a schedule, the governor (its loop still the lowest PI) tracks the
    # delivered demand as the others do: ki e + (w - w_0 - q) / T_t, so that it stands
    # kp e above the schedule (back-calculating it against the schedule would pull its
    # integral down by kp e and leave it crawling back after the schedule releases: the
    # idle -> maximum acceleration took 15 s instead of 5.7 s)
    assert float(dx[0]) == pytest.approx(1e-4 * 1000 + (0.1 - 0.08 - 0.0) / 0.2, rel=1e-9)
    # the schedule is Wf/P3: half the P3, half the fuel
    _, y = f(x, _u(sel, pt_speed=1356.0, tit=400.0, p3=5e5))
    assert float(y[0]) == pytest.approx(0.05, rel=1e-9)
    # the PT over its limit: the PT-speed limiter cuts to the deceleration schedule
    _, y = f(x, _u(sel, pt_speed=2556.0))
    assert float(y[0]) == pytest.approx(2e-8 * 1e6, rel=1e-9) and float(y[1]) == 4
    # corrected speed below the table: clamped (no extrapolation)
    _, y = f(x, _u(sel, pt_speed=1356.0, tit=400.0, hp_speed=100.0))
    assert float(y[0]) == pytest.approx(0.1, rel=1e-9)


def test_discrete_law_with_sensors_follows_the_continuous_block():
    sel = _selection(sensors={"tit": 0.5, "pt_speed": 0.01, "p3": 0.02},
                     compensation={"tit": 0.05})
    T, n = 0.005, 800
    u = np.tile(_u(sel), (n, 1))
    k = sel.input_names.index
    u[40:, k("pt_speed")] = 2300.0        # the governor adds fuel
    u[200:450, k("tit")] = 2300.0         # TIT over its limit: the TIT limiter cuts
    u[500:, k("pt_speed")] = 1500.0       # far too slow: the acceleration schedule
    law = LimiterSelectionLaw(sel, T)
    meas = dict(zip(sel.input_names, u[0]))
    x0 = sel.initial_state(None, meas)
    wd, kd, _ = law.run(u, x0)
    scale = np.array([0.05] * 3 + [1000.0, 1000.0, 1e6, 1000.0])
    integ = scaled_integrator("sel", sel.x, sel.f, scale=scale, p=sel.u, grid=T,
                              rtol=1e-10, atol=1e-12)
    out = ca.Function("h", [sel.x, sel.u], [sel.h])
    x, wc, kc = x0.copy(), [], []
    for uk in u:
        y = np.asarray(out(x, uk)).ravel()
        wc.append(y[0])
        kc.append(int(round(y[1])))
        x = np.asarray(integ(x0=x / scale, p=uk)["xf"]).ravel() * scale
    wc, kc = np.array(wc), np.array(kc)
    assert {0, 1, 3} <= set(kc)
    # the discrete sensors update before the law runs (the ECU reads, filters, then
    # computes), so after each input step the discrete law leads the continuous block by
    # one sample (the PT-speed steps through its limiters' large gains); elsewhere within
    # 2 % of the demand's span (measured: 6 of 800 samples outside, all within 4 samples
    # of a step; the compensator sampled exactly, else 270 samples were 6 % off)
    err = np.abs(wd - wc) / np.ptp(wc)
    steps = np.zeros(n, bool)
    for k0 in (40, 200, 450, 500):
        steps[k0:k0 + 5] = True
    assert np.all(err[~steps] <= 0.02), np.flatnonzero(err[~steps] > 0.02)
    assert abs(wd[-1] - wc[-1]) < 1e-3 * np.ptp(wc)
    assert np.sum(kd != kc) <= 6


def test_sensor_lag_and_thermocouple_compensation_seen_by_the_limiter():
    """A TIT step through the 0.5 s thermocouple: uncompensated the limiter sees
    1 - exp(-t/0.5); compensated to 50 ms it sees 1 - exp(-t/0.05) (the lead-lag
    cancels the thermocouple's pole). Read from the TIT limiter's demand (ki 0, the
    governor out of the way)."""
    loops = {"governor": (1.0, 0.0, 1), "tit_limiter": (1e-4, 0.0, 1)}
    T, n = 0.001, 400
    t = np.arange(n) * T
    for comp, tau in ((None, 0.5), ({"tit": 0.05}, 0.05)):
        sel = LimiterSelection(loops, fuel_min=-10.0, fuel_max=10.0, bias=0.08,
                               tracking_time=0.2, sensors={"tit": 0.5}, compensation=comp)
        law = LimiterSelectionLaw(sel, T, method="zoh")
        u = np.tile([3000.0, 2000.0, 1000.0, 2000.0], (n, 1))  # ref, pt, tit, tit limit
        x0 = sel.initial_state(None, {"tit": 1000.0})
        u[:, 2] = 1100.0                                         # the step at t = 0
        w, k, _ = law.run(u, x0)
        assert np.all(k == 1)
        seen = 2000.0 - (w - 0.08) / 1e-4     # demand = w_0 + kp (limit - seen)
        expected = 1000.0 + 100.0 * (1 - np.exp(-(t + T) / tau))
        assert np.max(np.abs(seen - expected)) < 100.0 * (0.03 if comp else 0.002)
