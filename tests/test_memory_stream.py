"""Long measured records are streamed (issue 16, deliverable 5): the CSV is read block by
block into number columns, the replay and the fit integrate in chunks, figures are
thinned. Each streamed path is checked against the in-memory one on the same data.

The 1e6-row memory figure itself is measured by ``bench/bench_memory.py`` (never here).
"""

import numpy as np
import pytest

import plants
import validation.data as data
from linearize import trim
from validation.compare import (
    FIGURE_POINTS,
    compare,
    initial_operating_point,
    replay,
    simulated_output,
)
from validation.data import read_record, record_from_table
from validation.errors import DataError
from validation.estimation import _RecordModel, free_parameters

#: samples of the moderately long record (chunked below at CHUNK: four chunks)
N_LONG = 30_001
CHUNK = 7_500


@pytest.fixture(scope="module")
def igv():
    return plants.load("igv")


def _long_csv(path, n=N_LONG, newline="\n"):
    """A rig-like record: rest at 0.3 A, a step to 0.25 A at a tenth of the run, the
    piston read with noise (the data need not match the model: only the two paths of
    reading and replaying are compared)."""
    t = np.linspace(0.0, 0.3, n)
    current = np.where(t < 0.03, 0.3, 0.25)
    rng = np.random.default_rng(1)
    x = 30.0 + 20.0 * np.clip(t - 0.03, 0.0, None) + rng.normal(0.0, 0.01, n)
    lines = ["# record: long", "# supply_pressure: 37 bar",
             "time [s],current [A],piston_position [mm]"]
    lines += [f"{a:.9g},{b:.6g},{c:.7g}" for a, b, c in zip(t, current, x)]
    path.write_bytes((newline.join(lines) + newline).encode())
    return path


@pytest.fixture(scope="module")
def long_record(igv, tmp_path_factory):
    return read_record(_long_csv(tmp_path_factory.mktemp("long") / "long.csv"), igv)


def _in_memory(path, plant):
    """The same file read the way a table of strings is (record_from_table on rows)."""
    text = path.read_text()
    lines = text.splitlines()
    header, rows = lines[2].split(","), [r.split(",") for r in lines[3:]]
    return record_from_table(plant, header, rows, source=str(path), name="long",
                             metadata={"supply_pressure": "37 bar"})


@pytest.mark.parametrize("newline", ["\n", "\r\n"])
def test_streamed_reading_equals_the_table_of_strings(igv, tmp_path, monkeypatch, newline):
    # blocks of 7 bytes: every line crosses a block edge, some "\r\n" split in two
    path = _long_csv(tmp_path / "r.csv", n=400, newline=newline)
    monkeypatch.setattr(data, "_READ_BLOCK", 7)
    streamed = read_record(path, igv)
    table = _in_memory(path, igv)
    assert streamed.n_samples == table.n_samples == 400
    np.testing.assert_array_equal(streamed.time, table.time)
    for name in ("current", "supply_pressure"):
        np.testing.assert_array_equal(streamed.inputs[name], table.inputs[name])
    np.testing.assert_array_equal(streamed.outputs["piston_position"],
                                  table.outputs["piston_position"])


def test_streamed_reading_names_the_line_of_a_bad_cell(igv, tmp_path, monkeypatch):
    monkeypatch.setattr(data, "_READ_BLOCK", 5)
    path = tmp_path / "bad.csv"
    rows = "".join(f"{0.001 * k},0.3,{'x' if k == 15 else 30}\r\n" for k in range(20))
    path.write_bytes(("\ufeff# record: bad\r\ntime [s],current [A],piston_position [mm]\r\n"
                      + rows).encode())
    # line 1 comment (after the byte-order mark), 2 header, sample k on line k + 3
    with pytest.raises(DataError, match=r"column 'piston_position', line 18: 'x' is not a "
                                        r"number"):
        read_record(path, igv)


def test_a_record_longer_than_a_whole_replay_fits_is_read(igv, tmp_path):
    """The row limit is the record's own (MAX_RECORD_ROWS), not the plant's simulation
    budget: the replay streams. Checked on the limit's logic with a small patched value."""
    path = _long_csv(tmp_path / "r.csv", n=50)
    assert read_record(path, igv).n_samples == 50
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(data, "MAX_RECORD_ROWS", 40)
        with pytest.raises(DataError, match="more than 40 rows"):
            read_record(path, igv)


def test_chunked_replay_equals_one_run(igv, long_record):
    op = initial_operating_point(igv, long_record)
    whole = replay(igv, long_record, operating_point=op, chunk=None)
    chunked = replay(igv, long_record, operating_point=op, chunk=CHUNK)
    assert list(chunked.output_labels) == ["piston_position"]  # only what is measured
    a = simulated_output(whole, "piston_position")
    b = simulated_output(chunked, "piston_position")
    # the integrator restarts at each chunk: agreement to the integration tolerance
    # (rtol 1e-6), far below the record's noise (10 um)
    assert np.max(np.abs(a - b)) < 1e-6 * np.ptp(a) + 1e-9
    assert a[0] == b[0]


def test_chunked_compare_equals_one_run_and_thins_only_the_figures(igv, long_record):
    whole = compare(igv, [long_record], chunk=None)
    chunked = compare(igv, [long_record], chunk=CHUNK)
    fw, fc = whole.records[0].fits["piston_position"], chunked.records[0].fits[
        "piston_position"]
    for key in ("nrmse", "deviation", "max_error", "travel"):
        assert getattr(fc, key) == pytest.approx(getattr(fw, key), rel=1e-6), key
    figures = chunked.figures()
    try:
        (stem, fig), = figures
        lines = fig.axes[0].get_lines()
        assert all(len(line.get_xdata()) <= FIGURE_POINTS + 2 for line in lines)
        # the thinned trace keeps the extremes of the full one
        measured = long_record.outputs["piston_position"] * 1e3
        drawn = lines[0].get_ydata()
        assert drawn.max() == pytest.approx(measured.max())
        assert drawn.min() == pytest.approx(measured.min())
    finally:
        import matplotlib.pyplot as plt

        for _, f in figures:
            plt.close(f)


def test_chunked_fit_residuals_and_jacobian_equal_one_run(igv):
    """The fit's residuals and exact Jacobian integrated in chunks (state and
    sensitivities carried over) equal one integration over the record, at nominal and at
    perturbed parameters."""
    t = np.arange(2001) * 1.5e-4
    op = trim(igv, fix={"piston_position": 0.04, "current": 0.3, "supply_pressure": 37e5},
              derivatives={"piston_position": None})
    rec = data.synthetic_record(
        igv.with_params({"discharge_coefficient": 0.75}), t,
        {"current": np.where(t < 0.02, 0.3, 0.1), "supply_pressure": 37e5}, x0=op,
        outputs=["piston_position", "pressure_a"],
        noise={"piston_position": 5e-5, "pressure_a": 2e4}, seed=3)
    free = free_parameters(igv, ["discharge_coefficient", "piston_damping"])
    sigma = {"piston_position": 5e-5, "pressure_a": 2e4}
    args = (igv, rec, free, ["piston_position", "pressure_a"], sigma, "fixed", 1e-6, 1e-8,
            True)
    whole, chunked = _RecordModel(*args, chunk=None), _RecordModel(*args, chunk=500)
    assert len(whole.chunks) == 1 and len(chunked.chunks) == 4
    for theta in ([1.0, 1.0], [1.1, 0.9]):
        rw, jw, lw = whole.evaluate(np.array(theta), np.array([0.5]), True)
        rc, jc, lc = chunked.evaluate(np.array(theta), np.array([0.5]), True)
        assert rw.shape == rc.shape == (2 * t.size,)
        np.testing.assert_allclose(rc, rw, rtol=0, atol=1e-3 * np.max(np.abs(rw)))
        np.testing.assert_allclose(jc, jw, rtol=0, atol=1e-3 * np.max(np.abs(jw)))
        np.testing.assert_allclose(lc, lw, rtol=0, atol=1e-3 * np.max(np.abs(lw)))
        r_plain, _, _ = chunked.evaluate(np.array(theta), np.array([0.5]), False)
        np.testing.assert_allclose(r_plain, rc, rtol=0, atol=1e-3 * np.max(np.abs(rw)))
