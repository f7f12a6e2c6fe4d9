"""turboctl compare / fit: wiring, printing, figures, the calibrated file, bad input."""

import numpy as np
import pytest

import plants
from linearize import trim
from turboctl.cli import main
from validation.data import synthetic_record, write_record

NOISE = {"piston_position": 5e-5, "pressure_a": 2e4}


@pytest.fixture(scope="module")
def data_files(tmp_path_factory):
    """Two rig records of an IGV whose Cd is 20 % above the shipped value."""
    d = tmp_path_factory.mktemp("rig")
    rig = plants.load("igv", {"discharge_coefficient": 0.78})
    t = np.arange(101) * 0.003
    paths = []
    for ps, i1, y0 in ((37e5, 0.1, 0.045), (15e5, 0.7, 0.015)):
        op = trim(rig, fix={"piston_position": y0, "current": 0.3, "supply_pressure": ps},
                  derivatives={"piston_position": None})
        rec = synthetic_record(rig, t, {"current": np.where(t < 0.02, 0.3, i1),
                                        "supply_pressure": ps}, x0=op, outputs=list(NOISE),
                               noise=NOISE, seed=int(ps), name=f"p{ps / 1e5:.0f}")
        paths.append(str(write_record(d / f"p{ps / 1e5:.0f}.csv", rec, rig)))
    return paths


def run(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_compare_prints_metrics_and_writes_figures(data_files, tmp_path, capsys):
    code, out, _ = run(["compare", "--plant", "igv", "--data", *data_files, "--plot",
                        str(tmp_path / "fig"), "--json", str(tmp_path / "c.json")], capsys)
    assert code == 0
    row = next(line for line in out.splitlines()
               if line.startswith("p37 ") and "piston_position" in line)
    dev = float(row.split()[4])
    assert 14.0 < dev < 19.0          # the 1 - 1/1.2 = 16.7 % the Cd error implies
    pngs = sorted(p.name for p in (tmp_path / "fig").glob("*.png"))
    assert pngs == ["compare_p15.png", "compare_p37.png"]
    assert (tmp_path / "c.json").read_text().lstrip().startswith("{")


def test_fit_writes_a_calibrated_file(data_files, tmp_path, capsys):
    out_toml = tmp_path / "cal.toml"
    code, out, _ = run(["fit", "--plant", "igv", "--data", *data_files,
                        "--free", "discharge_coefficient:0.4:0.95",
                        "--noise", "piston_position=0.05 mm", "--noise", "pressure_a=0.2 bar",
                        "--out", str(out_toml), "--plot", str(tmp_path / "fig")], capsys)
    assert code == 0
    row = next(line for line in out.splitlines() if line.startswith("discharge_coefficient"))
    estimate = float(row.split()[2])
    assert estimate == pytest.approx(0.78, abs=0.003)
    assert "before:" in out and "after:" in out
    plant = plants.load("igv", out_toml)
    assert plant.params.discharge_coefficient == pytest.approx(estimate, abs=1e-5)
    assert plant.params.provenance["discharge_coefficient"][0] == "calibrated"
    assert len(list((tmp_path / "fig").glob("*.png"))) == 2
    code, out, _ = run(["params", "--plant", "igv", "--params", str(out_toml)], capsys)
    assert code == 0 and "calibrated" in out


@pytest.mark.parametrize("argv,match", [
    (["compare", "--plant", "igv", "--data", "/nonexistent/rig.csv"], "no such data file"),
    (["compare", "--plant", "igv", "--data", "BAD", "--output", "vane_angle"],
     "'vane_angle' is not measured"),
    (["fit", "--plant", "igv", "--data", "BAD", "--free", "discharge_coeficient",
      "--out", "OUT"], "unknown parameter 'discharge_coeficient'"),
    (["fit", "--plant", "igv", "--data", "BAD", "--free", "bulk_modulus:1:2",
      "--out", "OUT"], "give a unit"),
    (["fit", "--plant", "igv", "--data", "BAD", "--free", "piston_damping",
      "--noise", "piston_position=0.05", "--out", "OUT"], "give a unit"),
])
def test_bad_input_is_one_line_and_exit_2(argv, match, data_files, tmp_path, capsys):
    argv = [data_files[0] if a == "BAD" else str(tmp_path / "o.toml") if a == "OUT" else a
            for a in argv]
    code, _, err = run(argv, capsys)
    assert code == 2
    assert match in err and err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "o.toml").exists()


def test_bad_data_file_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("time [s],current [A],piston_position [mm]\n" +
                   "".join(f"{0.01 * k},0.3,{30 if k != 7 else 'nan'}\n" for k in range(12)))
    code, _, err = run(["compare", "--plant", "igv", "--data", str(bad)], capsys)
    assert code == 2 and "column 'piston_position', line 9" in err
    assert err.count("\n") == 1


def test_report_gains_a_measured_data_section(data_files, tmp_path, monkeypatch):
    import json

    from validation import report_content

    # only the data part, to keep the test short
    full = report_content.report_parts
    monkeypatch.setattr(report_content, "report_parts",
                        lambda data=None: [p for p in full(data) if p[0] == "data"])
    out = tmp_path / "rep"
    code = main(["report", "--out", str(out), "--data", *data_files, "--fit",
                 "discharge_coefficient:0.5:0.95"])
    assert code == 0
    html = (out / "index.html").read_text()
    assert "data-section='data'" in html and "Estimated parameters" in html
    assert html.count("data:image/png;base64,") >= 2
    summary = json.loads((out / "summary.json").read_text())
    assert summary["groups"]["data"]["checks"][0]["passed"]
