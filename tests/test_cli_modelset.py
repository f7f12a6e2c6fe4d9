"""turboctl modelset: a grid of trimmed, exactly linearized models on the command line."""

import json

import numpy as np
import pytest

import plants
from linearize import linearize, trim
from turboctl.cli import main


def test_modelset_table_json_and_progress(tmp_path, capsys):
    out = tmp_path / "ms.json"
    code = main(["modelset", "--plant", "igv", "--grid", "supply_pressure=15 bar;37 bar",
                 "--grid", "piston_position=6 mm:54 mm:2", "--free", "current",
                 "--input", "current", "--output", "piston_position", "--json", str(out)])
    captured = capsys.readouterr()
    assert code == 0
    assert captured.out.count(" A ") >= 4            # the solved current at every point
    assert "model set [" in captured.err and "4/4" in captured.err
    data = json.loads(out.read_text())
    assert len(data["models"]) == 4
    m = data["models"][-1]
    assert m["point"] == {"supply_pressure": 37e5, "piston_position": 0.054}
    igv = plants.load("igv")
    op = trim(igv, fix=m["point"], free=["current"])
    ref = linearize(igv, op, inputs=["current"], outputs=["piston_position"])
    np.testing.assert_allclose(np.array(m["A"]), ref.A, rtol=1e-6,
                               atol=1e-9 * np.abs(ref.A).max())
    assert m["operating_point"]["inputs"]["current"] == pytest.approx(op.input("current"))


@pytest.mark.parametrize("grid,match", [
    ("supply_pressure=15:37:2", "give a unit"),
    ("supply_pressure=15 bar:37 bar:x", "not an integer"),
    ("nonsense=1;2", "unknown parameter"),
])
def test_modelset_bad_grid_is_one_line(grid, match, capsys):
    assert main(["modelset", "--plant", "igv", "--grid", grid, "--free", "current"]) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1
