"""The governor scheduled on corrected HP speed (TTECTrA-style): one table tuned on the
ISA day meets the governor spec on the cold, standard, hot and 3000 m days, on the linear
loop and in a closed-loop step on the lag-based closed-loop engine."""

import math

import pytest

import plants
from design.governor import (
    corrected_gain_factor,
    corrected_governor_loop,
    corrected_governor_schedule,
    corrected_schedule_controller,
    validate_corrected_schedule,
)
from design.plant_loops import build_loop
from design.registry import default_spec
from plants.atmosphere import ENVELOPE_DAYS
from turboctl.cli import main
from validation.engine_studies import corrected_governor_days

RPM = math.pi / 30.0
GRID = tuple(n * RPM for n in (36000, 41000, 46000))


@pytest.fixture(scope="module")
def engine():
    return plants.load("engine")


@pytest.fixture(scope="module")
def schedule(engine):
    return corrected_governor_schedule(GRID, plant=engine)


def test_gain_factor_is_one_over_sqrt_theta():
    assert corrected_gain_factor(288.15) == 1.0
    assert corrected_gain_factor(323.15) == pytest.approx(math.sqrt(288.15 / 323.15))


def test_the_loop_at_a_corrected_speed_on_a_day(engine):
    hot = ENVELOPE_DAYS[2]
    loop = corrected_governor_loop({"corrected_hp_speed": 40000 * RPM}, plant=engine,
                                   ambient=hot)
    op = loop.trimmed_point
    assert op.output("hp_speed_corrected") == pytest.approx(40000 * RPM, rel=1e-9)
    # the hot day: physical speed above the corrected one by sqrt(323.15 / 288.15)
    # (T1 is the ambient through a smooth 100 K floor: 1e-5 relative)
    assert op.state("hp_speed") == pytest.approx(40000 * RPM * math.sqrt(323.15 / 288.15),
                                                 rel=1e-5)
    assert loop.operating_point["ambient_temperature"] == pytest.approx(323.15)
    # the registry's builder takes the same point
    assert build_loop("governor", {"corrected_hp_speed": 40000 * RPM}).operating_point[
        "corrected_hp_speed"] == pytest.approx(40000 * RPM)


def test_one_table_meets_the_spec_on_every_day(engine, schedule):
    assert schedule.variables == ["corrected_hp_speed"] and schedule.all_met
    spec = default_spec("governor")
    assert schedule.loop_spec == spec and schedule.spec.settling_time < spec.settling_time
    points = {d: (37000 * RPM, 41500 * RPM) for d in ENVELOPE_DAYS}
    rows = validate_corrected_schedule(schedule, points, plant=engine)
    assert len(rows) == 8
    for r in rows:
        assert r["met"], r
        assert r["phase_margin_deg"] >= 60 and r["gain_margin_db"] >= 10
        assert r["bandwidth"] >= 2.0 and r["settling_time_s"] <= 4.0


def test_the_temperature_correction_evens_the_settling_across_days(engine, schedule):
    # the table's gains as tuned (no correction) spread the settling time between the cold
    # and the hot day twice as wide as the gains on the corrected speed error
    from design.analysis import loop_metrics

    spread = {}
    for label in ("corrected", "raw"):
        ts = []
        for day in (ENVELOPE_DAYS[0], ENVELOPE_DAYS[2]):
            loop = corrected_governor_loop({"corrected_hp_speed": 37000 * RPM},
                                           plant=engine, ambient=day)
            ctrl = (corrected_schedule_controller(schedule, 37000 * RPM,
                                                  loop.trimmed_point.output("T1"))
                    if label == "corrected"
                    else schedule.controller_at({"corrected_hp_speed": 37000 * RPM}))
            ts.append(loop_metrics(loop.with_controller(ctrl))["settling_time_s"])
        spread[label] = abs(ts[0] - ts[1])
    assert spread["corrected"] < 0.6 * spread["raw"], spread


def test_closed_loop_step_at_cold_hot_and_high_days(engine, schedule):
    days = (ENVELOPE_DAYS[0], ENVELOPE_DAYS[2], ENVELOPE_DAYS[3])
    study = corrected_governor_days(engine, days=days, speeds=(38000 * RPM,),
                                    schedule=schedule)
    assert all(c.passed for c in study.checks), [(c.name, c.value, c.detail)
                                                 for c in study.checks if not c.passed]
    compared = 0
    for r in study.table:
        # the nonlinear step settles as the linear loop predicts (within 0.3 s), unless
        # its overshoot is at the edge of the 2 % settling band: there the 2 % settling
        # time jumps between the first entry into the band and the return after the
        # overshoot (at 3000 m the linear loop overshoots 1.95 %, the nonlinear 2.24 %:
        # 1.17 s against 1.93 s); the spec's settling time is checked above either way
        if abs(r["overshoot (closed loop) [%]"] - 2.0) < 0.5:
            continue
        compared += 1
        assert r["settling (closed loop) [s]"] == pytest.approx(r["settling (linear) [s]"],
                                                                abs=0.3)
    assert compared >= 2
    assert study.figure().axes


def test_schedule_command_over_corrected_speed(capsys):
    code = main(["schedule", "--loop", "governor", "--grid",
                 "corrected_hp_speed=36000 rpm;46000 rpm", "--structure", "pi"])
    out = capsys.readouterr().out
    assert code == 0
    assert "the same table at every envelope day" in out
    assert "the schedule meets the spec at every day" in out
    for day in ("cold", "isa", "hot", "isa_3000m"):
        assert day in out
