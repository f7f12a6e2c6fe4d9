"""turboctl validate: a designed loop on its nonlinear plant beside the linear prediction,
its outputs, its exit status (1 when a spec fails, 0 with --allow-fail, 2 for bad input)."""

import csv
import json

import numpy as np
import pytest

from turboctl.cli import main


def run(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def read_csv(path):
    lines = [ln for ln in path.read_text().splitlines() if not ln.startswith("#")]
    rows = list(csv.reader(lines))
    return rows[0], np.array(rows[1:], dtype=float)


def test_igv_step_table_files_and_confirmations(tmp_path, capsys):
    png, table = tmp_path / "igv.png", tmp_path / "igv.csv"
    code, out, err = run(["validate", "--loop", "igv", "--at", "supply_pressure=15 bar",
                          "--step", "1 mm", "--plot", str(png), "--csv", str(table)],
                         capsys)
    assert code == 0, out + err
    assert "shipped gain schedule" in out          # --at off the design's point
    assert "supply_pressure 15 bar" in out
    assert "rise time (10-90 %)" in out and "linear" in out and "nonlinear" in out
    assert out.rstrip().splitlines()[-1] == "verdict: all specs met"
    assert f"wrote {png}" in err and f"wrote {table}" in err   # confirmations on stderr
    assert png.stat().st_size > 10_000
    header, data = read_csv(table)
    assert header == ["time [s]", "reference [mm]", "piston_position_nonlinear [mm]",
                      "piston_position_linear [mm]", "current [A]"]
    start, ref = data[0, 2], data[-1, 1]
    assert ref - start == pytest.approx(1.0, rel=1e-9)        # the 1 mm step, in mm
    # the nonlinear loop reaches the reference, and follows the linear prediction
    assert data[-1, 2] == pytest.approx(ref, abs=0.01)
    assert np.max(np.abs(data[:, 2] - data[:, 3])) < 0.1      # mm, of a 1 mm step


def test_fcu_json_metrics_agree_with_the_linear_prediction(capsys):
    code, out, err = run(["validate", "--loop", "fcu", "--json"], capsys)
    assert code == 0
    d = json.loads(out)
    assert d["source"] == "shipped design" and d["case"] == "step"
    assert "provenance" in d and err.strip() == "verdict: all specs met"
    lin, nl = d["metrics"]["linear"], d["metrics"]["nonlinear"]
    for key in ("rise_time_s", "settling_time_s"):
        assert nl[key] == pytest.approx(lin[key], rel=0.10), key  # the report's 10 %
    assert len(d["time_s"]) == len(d["nonlinear"]) == len(d["linear"])


def test_a_missed_spec_exits_1_unless_allow_fail(capsys):
    # 200 N at 15 bar, 20 % stroke with the scheduled P law: the linear loop meets the
    # load-error spec (scaled to 200 N: 0.02 mm), the nonlinear plant misses it
    argv = ["validate", "--loop", "pts", "--at", "supply_pressure=15 bar", "--at",
            "stroke_fraction=0.2", "--disturbance", "load_force=200 N"]
    code, out, _ = run(argv, capsys)
    assert code == 1
    last = out.rstrip().splitlines()[-1]
    assert last.startswith("verdict: MISSED load error 0.2 s after the step (nonlinear)")
    code, out, _ = run(argv + ["--allow-fail"], capsys)
    assert code == 0 and "MISSED" in out


def test_a_saved_design_is_run(tmp_path, capsys):
    from design.artifacts import default_artifact_path

    saved = tmp_path / "pts.design.json"
    saved.write_text(default_artifact_path("pts", "design").read_text())
    code, out, _ = run(["validate", "--loop", "pts", "--design", str(saved), "--step",
                        "-2 %"], capsys)
    assert code == 0
    assert "given design" in out and "reference step -0.8 mm" in out  # 2 % of 40 mm


@pytest.mark.parametrize("argv,fragment", [
    (["--loop", "igv", "--step", "0.5"], "'0.5 m' (SI)"),
    (["--loop", "igv", "--disturbance", "current=0.3"], "the ECU drives it"),
    (["--loop", "igv", "--disturbance", "pump_speed=100 rpm"], "not an input"),
    (["--loop", "igv", "--at", "stroke_fraction=1.5"], "stroke_fraction"),
    (["--loop", "igv", "--duration", "1000"], "--duration"),
    (["--loop", "pts", "--design", "__DESIGN__"], "not 'pts'"),
])
def test_bad_input_is_one_line_exit_2(argv, fragment, capsys):
    from design.artifacts import default_artifact_path

    argv = [str(default_artifact_path("igv", "design")) if a == "__DESIGN__" else a
            for a in argv]
    code, out, err = run(["validate", *argv], capsys)
    assert code == 2, err
    assert fragment in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_step_and_disturbance_exclude_each_other(capsys):
    with pytest.raises(SystemExit) as exc:  # argparse's refusal, before anything runs
        main(["validate", "--loop", "igv", "--step", "1 mm", "--disturbance",
              "load_force=1 N"])
    assert exc.value.code == 2 and "not allowed with" in capsys.readouterr().err


def test_governor_on_the_engine_follows_its_linear_prediction(capsys):
    # the one governor run of the tests (about 12 s): tuned at 80 % fuel, a 1 % PT-speed
    # step on the nonlinear engine with the FCU lag, sampled at 1 kHz, 8 s (the default:
    # the PI's slow tail is still 1.4 % of the step off at 5 s)
    code, out, _ = run(["validate", "--loop", "governor", "--at", "fuel_fraction=0.8",
                        "--json"], capsys)
    assert code == 0
    d = json.loads(out)
    lin, nl = d["metrics"]["linear"], d["metrics"]["nonlinear"]
    assert d["output"] == "pt_speed" and d["size"] == pytest.approx(0.01 * 2356.2, rel=0.01)
    assert nl["rise_time_s"] == pytest.approx(lin["rise_time_s"], rel=0.05)
    assert nl["settling_time_s"] < 4.0          # the governor spec's 2 % settling


def test_the_python_recipe_in_docs_validation_runs(tmp_path, monkeypatch):
    import re
    from pathlib import Path

    page = Path(__file__).resolve().parent.parent / "docs" / "validation.md"
    section = page.read_text().split("turboctl validate` (`validation/loop_run.py`)")[1]
    block = re.search(r"```python\n(.*?)```", section, flags=re.S).group(1)
    monkeypatch.chdir(tmp_path)
    scope = {}
    exec(compile(block, "docs/validation.md", "exec"), scope)
    r = scope["r"]
    assert r.case == "disturbance" and r.signal == "pump_speed" and r.linear is None
    assert r.passed


@pytest.mark.parametrize("point", ["fuel_current=0.55", "corrected_hp_speed=42000 rpm"])
def test_the_governor_runs_at_a_fuel_fraction_only(point, capsys, monkeypatch):
    def tuned(*a, **k):  # pragma: no cover - reached only when the refusal is missing
        raise AssertionError("tuned before refusing")

    monkeypatch.setattr("design.plant_loops.design_named_loop", tuned)
    code, out, err = run(["validate", "--loop", "governor", "--at", point], capsys)
    assert code == 2 and "give --at fuel_fraction=" in err


def test_a_step_beyond_the_travel_is_refused_before_anything_runs(capsys):
    # the IGV piston sits at 30 mm of its 60 mm stroke: +1e9 mm or -40 mm would put the
    # reference outside the piston's declared range
    for step in ("1e9 mm", "-40 mm"):
        code, out, err = run(["validate", "--loop", "igv", "--step", step], capsys)
        assert code == 2 and out == "" and err.count("\n") == 1
        assert "piston_position's range [0, 60] mm" in err
