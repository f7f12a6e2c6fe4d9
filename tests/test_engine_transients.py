"""The engine transients on the coupled plant under the sampled ECU
(validation/engine_transients.py): the steady start, the mapping of the selection's
inputs, the linkage and metering inversions, the checks, and failure as a failed check."""

import json
import math

import numpy as np
import pytest

import plants
from plants.errors import SimulationError
from plants.vanes import vane_angle_from_stroke

# the tests share the coupled model (built once per process, about 6 s): one worker
pytestmark = pytest.mark.xdist_group("engine_transients")


@pytest.fixture(scope="module")
def model():
    from validation.engine_transients import coupled_engine_ecu

    return coupled_engine_ecu()


@pytest.fixture(scope="module")
def dump_run(model):
    """2.5 s of the full load dump at ISA (the PT peak comes at about 1.8 s)."""
    from validation.engine_transients import DAYS, run_manoeuvre

    return run_manoeuvre(model, "dump", DAYS["isa"], duration=2.5)


def test_sampled_loop_holds_the_trimmed_steady_state(model):
    """The ECU's laws at rest on the trimmed coupled plant: no drift over 0.3 s (300
    samples of every law and the CVODES interval between). The reference is the trim,
    computed by linearize.trim on the continuous plant, not by the sampled loop."""
    from validation.engine_transients import DAYS, simulate_coupled

    start = model.steady(DAYS["hot"], model.partial(0.5))
    r = simulate_coupled(model, start, 0.3)
    op = start["plant_op"]
    for name, tol in (("engine_pt_speed", 1e-3), ("engine_hp_speed", 1e-3),
                      ("engine_tit", 1e-3), ("fuel_mass_flow", 1e-8),
                      ("igv_piston_position", 1e-8), ("pts_piston_position", 1e-8),
                      ("fcu_metering_valve_position", 1e-9)):
        assert np.max(np.abs(r[name] - op.output(name))) < tol, name
    for k, inp in (("fcu", "fuel_current"), ("igv", "igv_current"), ("pts", "pts_current")):
        assert np.max(np.abs(r[f"{k}_current"] - op.input(inp))) < 1e-7, k
    assert np.all(np.rint(r["selected"]) == 0)  # the governor holds it


def test_selection_inputs_are_mapped_by_name():
    """The contract with an extended selection: reference, ``*_limit`` from the outer
    loop's limits (a number or a callable of the engine outputs), else an engine
    output."""
    from design.errors import DesignError
    from validation.engine_transients import selection_measurements

    outer = {"limits": {"tit_limiter": 1500.0,
                        "accel_schedule": lambda y: 2.0 * y["p3"]}}
    y = {"pt_speed": 10.0, "tit": 1400.0, "p3": 7.0}
    got = selection_measurements(["pt_speed_reference", "pt_speed", "tit",
                                  "tit_limiter_limit", "accel_schedule_limit"], outer, y,
                                 {"pt_speed_reference": 11.0})
    assert got == [11.0, 10.0, 1400.0, 1500.0, 14.0]
    with pytest.raises(DesignError, match="no 'hp_limiter'"):
        selection_measurements(["hp_limiter_limit"], outer, y, {})
    with pytest.raises(DesignError, match="'nozzle_area'"):
        selection_measurements(["nozzle_area"], outer, y, {})


def test_stroke_for_vane_angle_inverts_the_linkage():
    from plants.vanes import stroke_for_vane_angle

    prm = plants.load("turboshaft").params.igv
    mid, arm, a_mid = prm.stroke / 2, prm.linkage_arm, prm.vane_angle_mid
    for y in np.linspace(0.0, prm.stroke, 7):
        angle = float(vane_angle_from_stroke(y, mid, arm, a_mid))
        assert float(stroke_for_vane_angle(angle, mid, arm, a_mid)) == pytest.approx(
            y, abs=1e-12)


def test_metering_characteristic_matches_the_coupled_plant(model):
    """The table (the stand-alone FCU part trimmed at held valve positions) against the
    coupled plant's own nominal state: its valve position gives its fuel flow."""
    flow, pos = model.metering
    assert np.all(np.diff(flow) > 0) and np.all(np.diff(pos) > 0)
    p = model.plant
    x = p.nominal_state()
    y = p.output(x)
    x_valve = x[p.state_index("fcu_metering_valve_position")]
    assert np.interp(x_valve, pos, flow) == pytest.approx(
        y[p.output_index("fuel_mass_flow")], rel=2e-3)


def test_dump_checks_pass_and_fail_with_their_limits(model, dump_run):
    from validation.engine_transients import STEP_TIME, TransientLimits, _assess

    r = dump_run["run"]
    assert r is not None and r["domain_exit"] is None
    peak = dump_run["metrics"]["pt_speed_peak_pct"]
    assert 100.5 < peak < 200  # the PT speeds up once the load is gone
    assert r["engine_shaft_power"][r["time"] > STEP_TIME + 0.01].max() < 1e3  # load gone

    def overspeed(limits):
        from validation.engine_transients import DAYS

        _, checks = _assess(model, "dump", DAYS["isa"], r, None,
                            model.engine_steady(DAYS["isa"], model.maximum()),
                            model.engine_steady(DAYS["isa"], model.idle()),
                            None, limits, 2.5)
        return next(c for c in checks if "PT overspeed" in c.name)

    assert not overspeed(TransientLimits(pt_overspeed_fraction=(peak - 0.1) / 100)).passed
    assert overspeed(TransientLimits(pt_overspeed_fraction=(peak + 0.1) / 100)).passed


def test_domain_exit_and_failed_trim_are_failed_checks(model, monkeypatch):
    """A trajectory leaving the physical domain ends the metrics at the exit and fails
    the domain check with its time; a failed trim fails the trim check, no raise."""
    from linearize.errors import TrimError
    from validation import engine_transients as et

    def leave(plant, t, x, u, y=None):  # a bound crossed at 1.2 s (y: the outputs)
        if t[-1] >= 1.2:
            err = SimulationError("left its physical domain: test bound fails")
            err.time, err.signal = 1.2, "engine_tit"
            raise err

    monkeypatch.setattr(et, "check_domain", leave)
    res = et.run_manoeuvre(model, "accept", et.DAYS["isa"], duration=1.5)
    dom = next(c for c in res["checks"] if "physical domain" in c.name)
    assert not dom.passed and dom.value == pytest.approx(1.2)
    assert 1.1 < res["run"]["time"][-1] < 1.2
    monkeypatch.undo()

    def no_trim(day, throttle):
        raise TrimError("trim did not converge (test)")

    monkeypatch.setattr(model, "steady", no_trim)
    res = et.run_manoeuvre(model, "decel", et.DAYS["cold"])
    assert [c.passed for c in res["checks"]] == [False]
    assert "did not converge" in res["checks"][0].detail


def test_cli_exit_codes_and_json(model, tmp_path, capsys, monkeypatch):
    import dataclasses

    import validation.engine_transients as et
    from turboctl.cli import main

    out = tmp_path / "dump.json"
    argv = ["transient", "--manoeuvre", "dump", "--day", "isa", "--duration", "1.6"]
    code = main(argv + ["--json", str(out)])
    cap = capsys.readouterr()
    data = json.loads(out.read_text())
    # the PT-speed limiter holds the dump under 110 %: that check passes
    assert "pass  dump isa: PT overspeed peak" in cap.out
    assert data["passed"] is all(c["passed"] for c in data["checks"])
    assert code == (0 if data["passed"] else 1)
    assert math.isfinite(data["metrics"]["pt_speed_peak_pct"])
    # a limit the run cannot meet (PT peak <= 100 %): the check fails, exit 1
    strict = dataclasses.replace(et.TransientLimits(), pt_overspeed_fraction=1.0)
    monkeypatch.setattr(et, "TransientLimits", lambda: strict)
    code = main(argv + ["--json", str(out)])
    cap = capsys.readouterr()
    assert code == 1
    assert "FAIL  dump isa: PT overspeed peak" in cap.out
    data = json.loads(out.read_text())
    assert data["passed"] is False
    assert any(not c["passed"] and "PT overspeed" in c["name"] for c in data["checks"])
    code = main(argv + ["--allow-fail"])
    capsys.readouterr()
    assert code == 0


@pytest.mark.parametrize("argv, needle", [
    (["--manoeuvre", "loop", "--day", "isa"], "invalid choice"),
    (["--manoeuvre", "dump", "--day", "mars"], "invalid choice"),
    (["--manoeuvre", "dump", "--day", "isa", "--duration", "nan"], "--duration"),
    (["--manoeuvre", "dump", "--day", "isa", "--duration", "1e6"], "--duration"),
    (["--manoeuvre", "dump", "--day", "isa", "--plot", "x.gif"], "format"),
])
def test_cli_refusals(argv, needle, capsys, monkeypatch, tmp_path):
    import validation.engine_transients as et
    from turboctl.cli import main

    monkeypatch.chdir(tmp_path)

    def reached():  # pragma: no cover - reached only when a refusal is missing
        raise AssertionError("computed before refusing")

    monkeypatch.setattr(et, "coupled_engine_ecu", reached)
    try:
        code = main(["transient", *argv])
    except SystemExit as exc:  # argparse's refusals (choices) exit from the parser
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_cli_lists_match_the_study():
    from turboctl.commands import transient
    from validation.engine_transients import DAYS, MANOEUVRES

    assert tuple(transient.MANOEUVRES) == tuple(MANOEUVRES)
    assert tuple(transient.DAYS) == tuple(DAYS)


def test_the_maximum_is_flat_rated_on_the_hot_day(model):
    from validation.engine_studies import RATING_TIT
    from validation.engine_transients import DAYS

    assert model.maximum(DAYS["isa"]).load_demand == 1.0     # ISA gives rated power
    hot = model.maximum(DAYS["hot"])
    # the hot day cannot give the rated power at the rating TIT: its demand is less, and
    # its steady TIT is the rating TIT
    assert 0.5 < hot.load_demand < 0.95
    op = model.engine_steady(DAYS["hot"], hot)
    assert float(op.output("tit")) == pytest.approx(RATING_TIT, abs=0.1)
    assert model.partial(0.5, DAYS["hot"]).load_demand == pytest.approx(0.5 * hot.load_demand)
