"""examples/rig_calibration.py runs end to end on short records."""

import importlib.util
from pathlib import Path

import pytest

import plants

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "rig_calibration.py"


def test_rig_calibration_example(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("rig_calibration", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = module.main(["--out", str(tmp_path), "--short"])
    printed = capsys.readouterr().out
    assert "3. fit discharge_coefficient and piston_damping" in printed
    assert len(list((tmp_path / "data").glob("*.csv"))) == 4
    est = out["fit"].estimates()
    assert est["discharge_coefficient"] == pytest.approx(0.78, rel=0.01)
    assert est["piston_damping"] == pytest.approx(640.0, rel=0.1)
    assert out["before"].summary()["piston_position"]["deviation_min"] > 0.12
    assert out["after"].summary()["piston_position"]["deviation_max"] < 0.03
    calibrated = plants.load("igv", out["toml"])
    assert calibrated.params.provenance["discharge_coefficient"][0] == "calibrated"
    designs = out["designs"]
    assert designs["calibrated"].met
