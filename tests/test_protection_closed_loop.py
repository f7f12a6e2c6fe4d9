"""Protection on the closed-loop engine (FCU and vane loops as lags, the discrete ECU
law): idle -> maximum acceleration within the acceleration schedule, a deceleration
without flameout, a full load dump held below the PT overspeed limit."""

import numpy as np
import pytest

from validation.engine_closed_loop import (
    closed_loop_engine,
    protection_transients,
    simulate_sampled_engine,
)


@pytest.fixture(scope="module")
def cl():
    return closed_loop_engine()


@pytest.fixture(scope="module")
def study(cl):
    return protection_transients(cl)


def test_every_protection_check_passes(study):
    failed = [(c.name, c.value, c.limit) for c in study.checks if not c.passed]
    assert not failed
    assert study.figures and study.curves and study.tables
    assert len(study.checks) >= 20


def test_acceleration_respects_the_schedule_and_the_surge_margins(study, cl):
    r = study.result["rows"]["accel"]
    design = cl.outer["selection"].schedules.design
    # the requirement: the design minimum where the steady line has it, else the steady
    # line's own margin less the allowance (design.protection.SURGE_ALLOWANCE)
    assert r["HPC margin excess min [%]"] >= 0.0
    assert r["LPC margin excess min [%]"] >= 0.0
    assert r["LPC margin min where kept [%]"] >= 100 * design["lpc_surge_margin_min"]
    assert r["fuel over accel schedule max [%]"] <= 2.0
    assert r["accel schedule selected [%]"] > 5.0      # the schedule governed the spool-up
    y = study.result["outputs"]["accel"]
    assert y["shaft_power"][-1] > 0.95 * 1118.5e3       # reached maximum
    # from idle: the ground-idle load at the idle PT speed, where the vanes on their
    # schedules (the PTS opened) run the gas generator above its 62 % ground-idle speed
    # (3342 rad/s, 71.7 % corrected, against 2889 rad/s); the idle governor's minimum
    # is not what holds it
    idle = float(cl.engine.params.hp_speed_idle)
    assert 1.05 * idle < y["hp_speed"][0] < 1.25 * idle


def test_deceleration_stays_lit_and_the_dump_holds_the_pt_limit(study, cl):
    far = float(cl.engine.params.flameout_fuel_air_ratio)
    for case in ("decel", "dump"):
        r = study.result["rows"][case]
        assert r["fuel-air ratio min"] > far and r["flameout flag max"] < 0.01
        assert r["PT speed min [% rated]"] > 0
    assert study.result["rows"]["decel"]["decel schedule selected [%]"] > 5.0
    peak = study.result["rows"]["dump"]["PT speed peak [% rated]"]
    assert peak < 110.0                                 # the engine's overspeed limit


def test_the_pt_limiter_is_what_holds_the_dump(cl, study):
    """The same dump with the PT-speed limiter's limit out of reach: the governor alone
    lets the PT far past the limit (measured 118 % against 108 %)."""
    rated = cl.steady_at({"load_torque": 0.0, "load_demand": 1.0}, steps=4)
    t = np.round(np.arange(0.0, 4.0 + 0.005, 0.01), 9)
    ref = float(rated.input("pt_speed_reference"))
    y = simulate_sampled_engine(cl, t, rated, {"load_demand": lambda s: 0.0 if s >= 1.0
                                               else 1.0, "pt_speed_limit": 10 * ref})
    without = 100 * float(y["pt_speed"].max()) / ref
    with_limiter = study.result["rows"]["dump"]["PT speed peak [% rated]"]
    assert without > with_limiter + 1.0
    assert not np.any(np.rint(y["selected"]) == 3)
