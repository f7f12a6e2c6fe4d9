"""turboctl design / schedule: JSON schema, margins recomputed from it, exit status 2."""

import json
import math

import control
import numpy as np
import pytest

from design.serialize import number, ss_from_dict
from turboctl.cli import main


def run(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope="module")
def igv_json():
    import io
    from contextlib import redirect_stdout

    buf = io.StringIO()
    with redirect_stdout(buf):
        code = main(["design", "--loop", "igv", "--spec", "pm=60,bw=5Hz", "--json"])
    assert code == 0
    return json.loads(buf.getvalue())


def test_json_schema(igv_json):
    d = igv_json
    for key in ("loop", "plant", "sensor_model", "plant_discrete", "controller",
                "loop_transfer", "metrics", "continuous_metrics", "spec_table", "ecu",
                "all_met", "operating_point"):
        assert key in d, key
    for key in ("phase_margin_deg", "gain_margin_db", "bandwidth_hz", "overshoot_pct",
                "settling_time_s", "disk_margin", "steady_state_error", "load_error"):
        assert key in d["metrics"], key
    for form in ("continuous", "discrete"):
        m = d["controller"][form]
        assert set(m) >= {"A", "B", "C", "D", "dt", "states", "inputs", "outputs"}
        assert m["inputs"] == ["error"] and m["outputs"] == ["current_command"]
    assert d["controller"]["discrete"]["dt"] == pytest.approx(1e-3)
    assert d["controller"]["continuous"]["dt"] == 0
    assert d["plant"]["inputs"] == ["current", "load_force"]
    assert d["plant"]["outputs"] == ["piston_position"]
    assert {r["spec"] for r in d["spec_table"]} >= {"stable", "bandwidth", "phase_margin_deg"}
    assert all(isinstance(r["met"], bool) for r in d["spec_table"])
    assert d["plant_sign"] == -1


def test_margins_recomputed_from_the_json_matrices(igv_json):
    d = igv_json
    dt = d["ecu"]["sample_time_s"]
    # rebuild the exactly sampled loop from the continuous plant and sensor
    g = ss_from_dict(d["plant"])[0, 0]
    h = ss_from_dict(d["sensor_model"])
    pd = control.sample_system(control.ss(h * g), dt, method="zoh")
    delay = control.tf([1.0], [1.0, 0.0], dt) ** d["ecu"]["delay_samples"]
    cd = ss_from_dict(d["controller"]["discrete"])
    # and check the discrete controller is the Tustin map of the continuous one
    cc = ss_from_dict(d["controller"]["continuous"])
    cref = control.sample_system(cc, dt, method=d["controller"]["discretization"])
    z = np.exp(1j * np.logspace(0, math.log10(3000), 30) * dt)
    np.testing.assert_allclose(np.squeeze(cd(z)), np.squeeze(cref(z)), rtol=1e-9)
    loop = control.ss(pd * delay) * cd
    w = np.logspace(-2, math.log10(math.pi / dt * 0.999999), 4000)
    gm, pm, _sm, _wpc, wgc, _wms = control.stability_margins(control.frd(loop, w))
    assert pm == pytest.approx(number(d["metrics"]["phase_margin_deg"]), abs=0.3)
    assert 20 * math.log10(gm) == pytest.approx(number(d["metrics"]["gain_margin_db"]),
                                                abs=0.3)
    assert wgc / (2 * math.pi) == pytest.approx(number(d["metrics"]["crossover_hz"]),
                                                rel=0.01)
    # the stored loop transfer is the same system
    lstored = ss_from_dict(d["loop_transfer"]["discrete"])
    np.testing.assert_allclose(np.squeeze(lstored(z)), np.squeeze(loop(z)), rtol=1e-6)


def test_table_output(capsys):
    code, out, _ = run(["design", "--loop", "pts", "--at", "supply_pressure=15 bar",
                        "--at", "stroke_fraction=0.8"], capsys)
    assert code == 0
    assert "phase_margin_deg" in out and "verdict" in out


@pytest.mark.parametrize("argv,fragment", [
    (["design", "--loop", "igv", "--spec", "foo=3"], "unknown spec key 'foo'"),
    (["design", "--loop", "igv", "--spec", "bw=20parsec"], "20parsec"),
    (["design", "--loop", "igv", "--spec", "bw=20"], "Hz"),
    (["design", "--loop", "fcu", "--spec", "load_error=1mm"], "load-force"),
    (["design", "--loop", "igv", "--at", "supply_pressure=15"], "give a unit"),
    (["design", "--loop", "igv", "--at", "pump_speed=100 rpm"], "pump_speed"),
    (["schedule", "--loop", "igv", "--grid", "supply_pressure=15bar:37bar:x"], "count"),
])
def test_bad_input_is_one_line_exit_2(argv, fragment, capsys):
    code, out, err = run(argv, capsys)
    assert code == 2
    assert fragment in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_schedule_json_and_plot(tmp_path, capsys):
    png = tmp_path / "gains.png"
    code, out, _ = run(["schedule", "--loop", "igv", "--grid",
                        "supply_pressure=15bar;37bar", "--grid", "stroke_fraction=0.5",
                        "--structure", "p", "--json", "--plot", str(png)], capsys)
    assert code == 0
    d = json.loads(out)
    assert d["variables"] == ["supply_pressure", "stroke_fraction"]
    assert d["axes"]["supply_pressure"] == [15e5, 37e5]
    assert len(d["points"]) == 2 and d["all_met"] is True
    assert np.array(d["gains"]["kp"]).shape == (2, 1)
    assert png.stat().st_size > 1000
