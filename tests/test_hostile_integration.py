"""Hostile integration (issue 11): the physical domain holds, inputs with edges integrate,
failures are diagnosed without re-integrating the grid, bad arguments are named.

Work is asserted by counting integrator calls and CVODES steps, never by wall time.
"""

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import plants
from linearize import trim
from plants import simulation
from plants.errors import SignalError, SimulationError
from plants.model import ModelBuilder

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def engine():
    return plants.load("engine")


@pytest.fixture(scope="module")
def design(engine):
    return trim(engine)


@pytest.fixture(scope="module")
def fcu():
    return plants.load("fcu")


@pytest.fixture
def calls(monkeypatch):
    """Count the integrator calls and the CVODES steps they report."""
    log = {"calls": 0, "steps": 0}
    advance = simulation._advance

    def counted(integ, z0, p, u=None):
        log["calls"] += 1
        zs, steps = advance(integ, z0, p, u)
        log["steps"] += steps
        return zs, steps

    monkeypatch.setattr(simulation, "_advance", counted)
    return log


def _inside_domain(plant, r) -> bool:
    for b in plant.domain:
        if b.name in plant.state_names:
            v = r.states[plant.state_index(b.name)]
        else:
            v = r.outputs[plant.output_index(b.name)]
        if (b.low is not None and np.any(v < b.low)) or \
                (b.high is not None and np.any(v > b.high)):
            return False
    return True


# ------------------------------------------------------------------ physical domain
def test_every_plant_declares_its_domain():
    for name, expected in (("igv", {"pressure_a", "pressure_b", "control_pressure"}),
                           ("fcu", {"pump_pressure", "metered_pressure"}),
                           ("engine", {"pt_speed", "hp_speed", "lp_speed", "T9", "p8",
                                       "turbine_inlet_temperature"}),
                           ("turboshaft", {"engine_pt_speed", "fcu_pump_pressure",
                                           "manifold_pressure"})):
        names = {b.name for b in plants.load(name).domain}
        assert expected <= names, name


@pytest.mark.parametrize("fraction", [0.2, 0.0])
def test_fuel_cut_runs_down_inside_the_domain(engine, design, fraction):
    """Issue 13 replaced the old stop (the PT decelerated through zero at the
    ``pt_speed >= 0`` bound): the flame goes out below the lean limit and the one-way load
    fades as the shaft stops, so a fuel cut runs down inside the domain."""
    t = np.linspace(0.0, 10.0, 201)
    r = engine.simulate(t, inputs={"fuel_flow": fraction * design.input("fuel_flow")},
                        x0=design)
    assert _inside_domain(engine, r) and np.all(np.isfinite(r.outputs))
    assert r.states[engine.state_index("pt_speed"), -1] < 0.01 * 2356.0


def _hot_fuel_engine():
    """A fuel of twice the heating value (80 MJ/kg): three to four times the design fuel
    flow drives TIT through the 3000 K bound within milliseconds (the domain exit these
    tests need, now that a fuel cut no longer leaves the domain; twice the flow stays below
    it since the engine's heat release is equilibrium-limited, issue 13: 2966 K; the
    crossing-time test uses four times, where TIT crosses steeply enough to locate the
    crossing to 1e-5 of its time)."""
    return plants.load("engine").with_params({"fuel_heating_value": "80 MJ/kg"})


def test_a_fuel_surge_stops_where_tit_crosses_its_bound():
    engine = _hot_fuel_engine()
    start = engine.nominal_state()
    t = np.linspace(0.0, 0.1, 1001)
    fuel = {"fuel_flow": 4.0 * engine.nominal_inputs()[engine.input_index("fuel_flow")]}
    with pytest.raises(SimulationError) as info:
        engine.simulate(t, inputs=fuel, x0=start)
    err = info.value
    assert err.signal == "turbine_inlet_temperature" and err.bound.high == 3000.0
    assert 0.0 < err.time < 0.1
    text = str(err)
    assert "turbine_inlet_temperature <= 3000 K" in text and f"t = {err.time:.6g} s" in text
    # the crossing is where it is said to be: just before it the run is inside the domain,
    # a little after it fails again ("just before": 1e-5 of the time, the integration
    # tolerance: another output grid moves the trajectory by rtol 1e-6 of TIT, 3e-3 K,
    # which at TIT's 1e5 K/s through 3000 K is 3e-8 s, 4e-6 of the crossing time)
    before = engine.simulate(np.linspace(0.0, err.time * (1 - 1e-5), 501), inputs=fuel,
                             x0=start)
    assert _inside_domain(engine, before) and np.all(np.isfinite(before.outputs))
    assert before.states[engine.state_index("turbine_inlet_temperature"), -1] > 2990.0
    with pytest.raises(SimulationError):
        engine.simulate(np.linspace(0.0, err.time * 1.001, 51), inputs=fuel, x0=start)


def test_cli_domain_exit_exits_2_with_one_line(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    csv = tmp_path / "out.csv"
    done = subprocess.run([sys.executable, "-m", "turboctl", "simulate", "--plant", "engine",
                           "--set", "fuel_heating_value=80 MJ/kg", "--input",
                           "fuel_flow=925 kg/h", "--duration", "10", "--csv", str(csv)],
                          capture_output=True, text=True, env=env, cwd=tmp_path)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr
    assert "turbine_inlet_temperature" in lines[0] and "physical domain" in lines[0]
    assert not csv.exists() and done.stdout == ""


def test_initial_state_outside_the_domain_is_refused(engine, design):
    x = design.states.copy()
    x[engine.state_index("combustor_pressure")] = -1.0
    with pytest.raises(SignalError, match="combustor_pressure"):
        engine.simulate(np.linspace(0.0, 0.1, 11), x0=x)


def test_check_domain_for_other_integrators(engine, design):
    t = np.array([0.0, 1.0, 2.0])
    x = np.repeat(design.states[:, None], 3, axis=1)
    u = np.repeat(design.inputs[:, None], 3, axis=1)
    simulation.check_domain(engine, t, x, u)  # a steady trajectory: inside
    k = engine.state_index("pt_speed")
    x[k, 2] = -x[k, 1]  # crosses zero half-way through the second interval
    with pytest.raises(SimulationError) as info:
        simulation.check_domain(engine, t, x, u)
    assert info.value.signal == "pt_speed" and info.value.time == pytest.approx(1.5)


@settings(max_examples=8)
@given(fraction=st.floats(0.0, 1.4), start=st.floats(0.0, 1.0),
       load=st.floats(0.6, 1.2))
def test_whatever_simulate_returns_is_finite_and_physical(engine, design, fraction, start,
                                                          load):
    t = np.linspace(0.0, 3.0, 301)
    l0 = design.input("load_torque")
    inputs = {"fuel_flow": lambda s: design.input("fuel_flow") * (fraction if s >= start
                                                                  else 1.0),
              "load_torque": load * l0}
    try:
        r = engine.simulate(t, inputs=inputs, x0=design)
    except SimulationError as exc:
        assert exc.time is not None and 0.0 <= exc.time <= 3.0
        return
    assert np.all(np.isfinite(r.states)) and np.all(np.isfinite(r.outputs))
    assert _inside_domain(engine, r)


# ------------------------------------------------------------------ inputs with edges
def test_callable_step_on_a_grid_point_matches_the_array(fcu):
    """The issue's case: it used to fail with 'failed on the whole grid but not interval by
    interval'. The array holds its edge interval at the mean of its two samples (half a
    step for 10 us), so the two agree to 1 % of the flow change, not exactly."""
    t = np.linspace(0.0, 0.06, 6001)
    k = fcu.output_index("metered_flow")
    r = fcu.simulate(t, inputs={"current": lambda s: 0.0 if s < 0.02 else 0.4})
    a = fcu.simulate(t, inputs={"current": np.where(t < 0.02, 0.0, 0.4)})
    q, qa = r.outputs[k], a.outputs[k]
    change = np.ptp(qa)
    assert change > 0
    assert np.max(np.abs(q - qa)) < 0.01 * change


def test_off_grid_edge_with_a_breakpoint_matches_a_grid_that_has_it(fcu):
    """An edge between samples, declared in ``breakpoints``, against the reference of a
    grid with the edge on a sample (every third point of it is the coarse grid)."""
    t_fine = np.linspace(0.0, 0.03, 3001)  # 10 us: the edge 0.01001 s is a sample
    t = t_fine[::3]  # 30 us: the edge falls inside an interval
    edge = t_fine[1001]
    assert not np.any(np.isclose(t, edge, rtol=0, atol=1e-12))
    step = {"current": lambda s: 0.1 if s < edge else 0.5}
    k = fcu.output_index("metered_flow")
    ref = fcu.simulate(t_fine, inputs=step, rtol=1e-8, atol=1e-10).outputs[k][::3]
    got = fcu.simulate(t, inputs=step, breakpoints=[edge], rtol=1e-8, atol=1e-10).outputs[k]
    assert np.max(np.abs(got - ref)) < 1e-3 * np.ptp(ref)


def test_pulse_ramp_and_record_replay_match_their_arrays(fcu):
    t = np.linspace(0.0, 0.04, 4001)
    k = fcu.output_index("metered_flow")

    def ramp(s):  # corners at 5 and 15 ms
        return 0.1 + 0.3 * min(max((s - 0.005) / 0.01, 0.0), 1.0)

    levels = np.array([0.3, 0.1, 0.45, 0.2, 0.35])
    switch = np.array([0.0, 0.008, 0.016, 0.024, 0.032])  # a record: held levels, on samples

    def record(s):
        return float(levels[np.searchsorted(switch, s, side="right") - 1])

    for fn, tol in ((lambda s: 0.4 if 0.01 <= s < 0.02 else 0.1, 0.01),
                    (ramp, 1e-3), (record, 0.01)):
        arr = np.array([fn(s) for s in t])
        q = fcu.simulate(t, inputs={"current": fn}).outputs[k]
        qa = fcu.simulate(t, inputs={"current": arr}).outputs[k]
        assert np.all(np.isfinite(q))
        assert np.max(np.abs(q - qa)) < tol * np.ptp(qa)


# ------------------------------------------------------------------ work
def _blowup_plant(params):
    """dx/dt = x**2 from x = 1: x = 1 / (1 - t), infinite at t = 1."""
    b = ModelBuilder("blowup", params)
    b.input("unused", "", "an input", nominal=0.0, scale=1.0)
    x = b.state("x", "", "blows up at t = 1", scale=1.0, nominal=1.0)
    b.set_rhs("x", x**2)
    b.output("x", "", "the state", x)
    return b.build()


def test_a_late_failure_is_diagnosed_without_re_integrating_the_grid(fcu, calls):
    plant = _blowup_plant(fcu.params)
    t = np.linspace(0.0, 2.0, 2001)
    with pytest.raises(SimulationError) as info:
        plant.simulate(t, x0=[1.0])
    assert 0.99 <= info.value.time <= 1.0
    # one whole-grid try, a few chunks, then interval by interval only inside the last
    # chunk: far fewer calls than the 1000 intervals before the failure
    assert calls["calls"] < 300
    assert len(plant.__dict__["_integrators"]) <= 6  # integrators built, not one each


def test_a_good_run_is_one_integrator_call(fcu, calls):
    fcu.simulate(np.linspace(0.0, 0.05, 501), inputs={"current": 0.4})
    assert calls["calls"] == 1


def test_work_is_bounded_by_max_steps(fcu, calls):
    t = np.linspace(0.0, 0.05, 501)
    start = {"current": np.where(t < 0.01, 0.0, 0.4)}
    with pytest.raises(SimulationError, match="more than max_steps = 600 CVODES steps"):
        fcu.simulate(t, inputs=start, max_steps=600)
    # the fast path takes at most max(500, 4 max_steps / intervals) steps per interval
    assert calls["calls"] == 1 and calls["steps"] <= 500 * 500
    fcu.simulate(t, inputs=start)  # the default budget is ample for it


def test_turboshaft_fuel_current_extreme_ends_in_bounded_work(calls):
    """5 A used to run for over ten minutes (the FCU chatters on its seats). Now either
    the range check refuses it or the step budget ends it."""
    ts = plants.load("turboshaft")
    try:
        ts.simulate(np.linspace(0.0, 0.5, 1001), inputs={"fuel_current": 5.0})
    except SignalError:
        return  # refused as out of range before computing
    except SimulationError as exc:
        assert "CVODES steps" in str(exc)
    else:
        pytest.fail("5 A through 0.5 s of chattering should end in an error")
    assert calls["steps"] <= 3 * 100000


# ------------------------------------------------------------------ argument checks
@pytest.mark.parametrize("kw, name", [
    ({"rtol": -1}, "rtol"), ({"rtol": 0.0}, "rtol"), ({"rtol": math.nan}, "rtol"),
    ({"rtol": math.inf}, "rtol"), ({"rtol": 2.0}, "rtol"), ({"rtol": "1e-6"}, "rtol"),
    ({"atol": 0}, "atol"), ({"atol": -1e-8}, "atol"), ({"atol": math.nan}, "atol"),
    ({"max_steps": 0}, "max_steps"), ({"max_steps": 2.5}, "max_steps"),
    ({"max_steps": True}, "max_steps"), ({"breakpoints": [math.nan]}, "breakpoints"),
    ({"breakpoints": ["x"]}, "breakpoints"), ({"inputs": [0.1]}, "inputs"),
])
def test_bad_arguments_are_named(fcu, kw, name):
    with pytest.raises(SignalError, match=name):
        fcu.simulate(np.linspace(0.0, 0.01, 11), **kw)


@pytest.mark.parametrize("grid", [[0.0], [], [0.0, 0.0, 1.0], [0.0, 2.0, 1.0],
                                  [0.0, math.nan, 1.0], [0.0, math.inf], "abc"])
def test_bad_time_grids_are_named(fcu, grid):
    with pytest.raises(SignalError, match="time grid"):
        fcu.simulate(grid)


# ------------------------------------------------------------------ studies and docs
def test_a_study_leaving_the_domain_is_a_failed_check_not_an_abort(engine):
    from validation.engine_closed_loop import fuel_flow_effect
    from validation.results import guarded

    # a +200 % fuel step of a fuel twice as energetic: TIT through its 3000 K bound
    hot = _hot_fuel_engine()
    (section,) = guarded("engine_fuel", "engine effect of fuel flow",
                         lambda: fuel_flow_effect(hot, step=2.0, duration=5.0))
    (check,) = section.checks
    assert not check.passed
    assert "physical domain" in check.detail
    assert "turbine_inlet_temperature <= 3000" in check.detail


@pytest.mark.parametrize("name, page", [("igv", "ehsa"), ("fcu", "fcu"),
                                        ("engine", "engine"), ("turboshaft", "turboshaft")])
def test_the_reference_pages_list_the_domain(name, page):
    text = (ROOT / "docs" / "plants" / f"{page}.md").read_text()
    assert "Physical domain" in text or "physical domain" in text.lower()
    prefixes = ("engine_", "fcu_", "igv_", "pts_")
    if name == "turboshaft":  # the parts' bounds are listed on the parts' pages
        assert "manifold_pressure" in text and "engine_pt_speed" in text
        return
    for b in plants.load(name).domain:
        short = next((b.name[len(p):] for p in prefixes if b.name.startswith(p)), b.name)
        if name == "engine" and b.name in {"lpc_delivery_pressure", "combustor_inlet_pressure",
                                           "combustor_pressure", "hpt_exit_pressure",
                                           "lpt_exit_pressure", "pt_exit_pressure"}:
            continue  # "the pressure states" in the page's table
        assert short in text, (page, b.name)


def test_domain_declarations_are_checked(fcu):
    b = ModelBuilder("tank", fcu.params)
    b.input("inflow", "m**3/s", "inflow", nominal=0.0, scale=1.0)
    level = b.state("level", "m", "level", scale=1.0, nominal=1.0)
    b.set_rhs("level", -level)
    b.output("level", "m", "level", level)
    with pytest.raises(SignalError, match="low, high"):
        b.domain("level", reason="no bound given")
    b.domain("levle", low=0.0, reason="misspelt")
    with pytest.raises(SignalError, match="levle"):
        b.build()
