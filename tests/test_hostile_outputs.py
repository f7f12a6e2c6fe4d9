"""Hostile outputs: turboctl never destroys, half-writes or races on what it writes.

Classes (issue 11, deliverable 1 and the output contract):
- refused output paths: a folder where a file is asked and the reverse, a foreign or
  grown report folder, the working folder, unwritable places, unknown figure formats,
  an output over a data record; each exit 2, one line, nothing computed, nothing changed;
- replacement: files atomically (symlinks and pipes written through), report folders
  only with the marker;
- concurrency: two writers into one folder or file;
- signals: SIGTERM (and SIGINT) while writing leaves no temporary file or folder;
- modes: files 0666 & ~umask, folders 0777 & ~umask;
- figures in the format their suffix names;
- strict JSON (``null`` plus a reason) and the provenance stamp.

The full report is never run here: report cases are refused up front, or use
``write_report`` / a stubbed report with one tiny section.
"""

from __future__ import annotations

import json
import math
import os
import signal
import stat
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import numpy as np
import pytest

from turboctl.cli import main
from turboctl.commands import COMMANDS

ROOT = Path(__file__).resolve().parents[1]
PRECIOUS = b"precious notes \x00\xff\n"


# --------------------------------------------------------------------------- helpers
def snapshot(folder: Path) -> dict:
    """Every entry under ``folder`` with its bytes (files) or kind: what must not change."""
    out = {}
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder).as_posix()
        out[rel] = (p.read_bytes() if p.is_file() and not p.is_symlink()
                    else "link" if p.is_symlink() else "dir")
    return out


def hidden_leftovers(folder: Path) -> list[str]:
    """Temporary files or folders the writers would leave (``.name.XXXX``)."""
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def no_compute(monkeypatch):
    """Every command's body fails the test if reached: a refusal must come before it."""
    import importlib

    def reached(args):  # pragma: no cover - reached only when a check is missing
        raise AssertionError(f"{args.command} started computing before refusing")

    for name in COMMANDS:
        monkeypatch.setattr(importlib.import_module(f"turboctl.commands.{name}"), "run",
                            reached)


@pytest.fixture
def site(tmp_path, monkeypatch):
    """A working folder holding a user's precious file and folder."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "precious.csv").write_bytes(PRECIOUS)
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "notes.txt").write_bytes(PRECIOUS)
    (tmp_path / "record.csv").write_bytes(PRECIOUS)
    return tmp_path


def tiny_sections(value=1.0):
    from validation.results import Curve, Section, check_le

    return [Section("x", "tiny", checks=[check_le("small", value, 2.0, "m")],
                    curves=[Curve("c", "t [s]", np.arange(3.0), {"y [m]": np.ones(3)})])]


# ------------------------------------------------------- refused outputs (CLI, up front)
SIM = ["simulate", "--plant", "igv", "--duration", "0.01"]
DATA = ["--plant", "igv", "--data", "record.csv"]

REFUSED = {
    # a folder where a file is asked
    "csv is a folder": (SIM + ["--csv", "notes"], "is a folder"),
    "csv ends in a slash": (SIM + ["--csv", "new/"], "names a folder"),
    "plot is a folder": (SIM + ["--plot", "notes"], "unknown figure format"),
    "png-named folder": (["schedule", "--loop", "igv", "--plot", "figs.png"], "is a folder"),
    "json is a folder": (["compare", *DATA, "--json", "notes"], "is a folder"),
    "fit out is a folder": (["fit", *DATA, "--free", "x", "--out", "notes"], "is a folder"),
    "modelset json is a folder": (["modelset", "--plant", "igv", "--grid", "current=0:1:2",
                                   "--json", "notes"], "is a folder"),
    "design output is a folder": (["design", "--loop", "igv", "--output", "notes"],
                                  "is a folder"),
    "bode out is a folder": (["bode", "--plant", "igv", "--input", "current", "--output",
                              "lvdt_signal", "--out", "figs.png"], "is a folder"),
    # a file where a folder is asked
    "report out is a file": (["report", "--out", "precious.csv"], "is a file"),
    "compare plot is a file": (["compare", *DATA, "--plot", "precious.csv"], "is a file"),
    # a folder turboctl did not write, the working folder
    "report into a foreign folder": (["report", "--out", "notes"], "not written by turboctl"),
    "report into the working folder": (["report", "--out", "."], "working folder"),
    "report into a folder holding it": (["report", "--out", ".."], "working folder"),
    # unwritable places
    "report under /proc": (["report", "--out", "/proc/x"], "cannot write in"),
    "csv under /proc": (SIM + ["--csv", "/proc/x/y.csv"], "cannot write in"),
    "csv under a file": (SIM + ["--csv", "precious.csv/y.csv"], "is a file, not a folder"),
    "report under a file": (["report", "--out", "precious.csv/r"], "is a file, not a folder"),
    "csv name too long": (SIM + ["--csv", "a" * 300 + ".csv"], "longer than"),
    "report name too long": (["report", "--out", "r" * 300], "longer than"),
    "empty csv name": (SIM + ["--csv", ""], "empty file name"),
    "a line break in the name": (SIM + ["--csv", "two\nlines/"], "two\\nlines/"),
    # figure formats
    "plot .jpg": (SIM + ["--plot", "out.jpg"], "unknown figure format '.jpg'"),
    "plot without suffix": (SIM + ["--plot", "out"], "unknown figure format"),
    "step out .gif": (["step", "--plant", "igv", "--input", "current", "--out", "s.gif"],
                      "unknown figure format"),
    "static plot .txt": (["static", "--plant", "igv", "--input", "current=0:1:3", "--plot",
                          "s.txt"], "unknown figure format"),
    # an output over an input record, two outputs on one path
    "json over the data record": (["compare", *DATA, "--json", "record.csv"],
                                  "is the input --data record.csv"),
    "two outputs, one path": (["compare", *DATA, "--json", "figs", "--plot", "figs"],
                              "also given to"),
}


@pytest.mark.parametrize("argv,fragment", REFUSED.values(), ids=REFUSED.keys())
def test_bad_output_is_refused_up_front(argv, fragment, site, no_compute, capsys):
    (site / "figs.png").mkdir()
    before = snapshot(site)
    code, out, err = run(argv, capsys)
    assert code == 2, err
    assert fragment in err
    assert err.count("\n") == 1 and "Traceback" not in err and out == ""
    assert snapshot(site) == before  # nothing written, nothing deleted


def test_unwritable_folder_is_refused_up_front(site, no_compute, capsys):
    if os.geteuid() == 0:
        pytest.skip("root writes into any folder; /proc covers the unwritable case")
    locked = site / "locked"
    locked.mkdir(mode=0o555)
    code, _, err = run(["report", "--out", locked / "r"], capsys)
    assert code == 2 and "cannot write in" in err and err.count("\n") == 1


def test_read_only_file_is_refused(site, no_compute, capsys):
    if os.geteuid() == 0:
        pytest.skip("root may write any file")
    (site / "precious.csv").chmod(0o444)
    code, _, err = run(SIM + ["--csv", "precious.csv"], capsys)
    assert code == 2 and "read-only" in err
    assert (site / "precious.csv").read_bytes() == PRECIOUS


def test_grown_report_folder_is_refused(site, no_compute, capsys):
    """A report folder the user added a file to is no longer only turboctl's."""
    from turboctl.report import write_report

    write_report(tiny_sections(), site / "rep")
    (site / "rep" / "my_notes.txt").write_bytes(PRECIOUS)
    before = snapshot(site)
    code, _, err = run(["report", "--out", "rep"], capsys)
    assert code == 2 and "not written by turboctl" in err and err.count("\n") == 1
    assert snapshot(site) == before


@pytest.fixture
def report_never_computes(monkeypatch):
    # the report command imports validation.report_content when it runs
    import validation.report_content as report_content

    def computed(*a, **k):  # pragma: no cover - reached only when a check is missing
        raise AssertionError("the report started computing before refusing")

    monkeypatch.setattr(report_content, "build_sections", computed)


@pytest.mark.parametrize("argv,fragment", [
    (["--data", "bad.csv"], "column 'piston_position', line"),
    (["--data", "missing.csv"], "no such data file"),
    (["--data", "bad.csv", "--data-plant", "nope"], "unknown plant"),
    (["--fit", "discharge_coefficient"], "give the records with --data"),
], ids=["bad record", "missing record", "unknown plant", "fit without data"])
def test_report_data_is_checked_up_front(argv, fragment, site, report_never_computes,
                                         capsys):
    (site / "bad.csv").write_text(
        "# supply_pressure: 37 bar\ntime [s],current [A],piston_position [mm]\n"
        + "".join(f"{0.01 * k},0.3,{'nan' if k == 7 else 30}\n" for k in range(12)))
    code, _, err = run(["report", "--out", "rep", *argv], capsys)
    assert code == 2 and fragment in err and err.count("\n") == 1
    assert not (site / "rep").exists() and not hidden_leftovers(site)


def test_report_bad_fit_parameter_is_checked_up_front(site, report_never_computes, capsys):
    from plants import load
    from validation.data import synthetic_record, write_record

    plant = load("igv")
    rec = synthetic_record(plant, np.linspace(0, 0.02, 11), {"current": 0.3},
                           outputs=["piston_position"], name="r")
    write_record(site / "ok.csv", rec, plant)
    code, _, err = run(["report", "--out", "rep", "--data", "ok.csv", "--fit", "nope:0:1"],
                       capsys)
    assert code == 2 and "nope" in err and err.count("\n") == 1


# ---------------------------------------------------------------- the folder marker
def test_report_folder_marker_rule(tmp_path):
    from turboctl.report import REPORT_FORMAT, check_report_folder, is_report_folder, write_report

    out = write_report(tiny_sections(), tmp_path / "rep")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["format"] == REPORT_FORMAT == "turboctl-report/1"
    assert summary["files"] == ["data/x/c.csv", "index.html", "summary.json"]
    assert is_report_folder(out)
    check_report_folder(out)  # accepted
    (out / "data" / "x" / "extra.csv").write_text("mine")
    assert not is_report_folder(out)  # a file nobody listed
    (out / "data" / "x" / "extra.csv").unlink()
    assert is_report_folder(out)
    summary["format"] = "someone-else/1"
    (out / "summary.json").write_text(json.dumps(summary))
    assert not is_report_folder(out)
    (out / "summary.json").write_text("{not json")
    assert not is_report_folder(out)
    (out / "summary.json").unlink()
    assert not is_report_folder(out)
    assert not is_report_folder(tmp_path / "missing")
    empty = tmp_path / "empty"
    empty.mkdir()
    check_report_folder(empty)  # an empty folder is accepted


def test_report_replaces_its_own_folder_only(tmp_path):
    from turboctl.report import write_report
    from validation.errors import OutputError

    out = tmp_path / "rep"
    write_report(tiny_sections(1.0), out)
    write_report(tiny_sections(1.5), out)  # marker present: replaced
    summary = json.loads((out / "summary.json").read_text())
    assert summary["groups"]["x"]["checks"][0]["value"] == 1.5
    assert not hidden_leftovers(tmp_path)
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_bytes(PRECIOUS)
    with pytest.raises(OutputError, match="not written by turboctl"):
        write_report(tiny_sections(), foreign)
    assert snapshot(foreign) == {"notes.txt": PRECIOUS}
    assert not hidden_leftovers(tmp_path)


def test_stubbed_report_cli_writes_and_replaces(site, monkeypatch, capsys):
    from validation import report_content

    monkeypatch.setattr(report_content, "report_parts",
                        lambda data=None: [("x", "x", lambda quick: tiny_sections())])
    assert run(["report", "--out", "rep"], capsys)[0] == 0
    assert run(["report", "--out", "rep"], capsys)[0] == 0
    assert (site / "precious.csv").read_bytes() == PRECIOUS
    assert sorted(p.name for p in site.iterdir()) == ["notes", "precious.csv",
                                                       "record.csv", "rep"]


# --------------------------------------------------------------------- single files
def test_existing_file_is_replaced_atomically(tmp_path):
    from validation.files import atomic_path, atomic_write_text

    target = tmp_path / "out.csv"
    target.write_bytes(PRECIOUS)
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("failed while writing")
    assert target.read_bytes() == PRECIOUS and os.listdir(tmp_path) == ["out.csv"]
    atomic_write_text(target, "new\n")
    assert target.read_text() == "new\n" and os.listdir(tmp_path) == ["out.csv"]


def test_symlink_target_is_replaced_not_the_link(tmp_path):
    from validation.files import atomic_write_text

    real = tmp_path / "real.csv"
    real.write_bytes(PRECIOUS)
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    atomic_write_text(link, "new\n")
    assert link.is_symlink() and real.read_text() == "new\n"


def test_a_pipe_is_written_through(tmp_path):
    from validation.files import atomic_write_text

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_text()))
    reader.start()
    atomic_write_text(fifo, "through\n")
    reader.join(timeout=60)
    assert got == ["through\n"] and stat.S_ISFIFO(fifo.stat().st_mode)
    assert sorted(os.listdir(tmp_path)) == ["pipe"]


def test_folder_given_to_the_writer_is_refused(tmp_path):
    from validation.errors import OutputError
    from validation.files import atomic_write_text

    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "keep").write_bytes(PRECIOUS)
    with pytest.raises(OutputError, match="is a folder"):
        atomic_write_text(tmp_path / "d", "x")
    assert snapshot(tmp_path) == {"d": "dir", "d/keep": PRECIOUS}


# ------------------------------------------------------------------------ concurrency
_WRITER = textwrap.dedent("""
    import os
    import sys
    import time

    import numpy as np
    from turboctl.report import write_report
    from validation.files import atomic_write_text
    from validation.results import Curve, Section, check_le

    kind, target, tag, n = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    real_replace = os.replace

    def slow_replace(src, dst):  # widen the window between the renames of a swap, so
        real_replace(src, dst)   # that unserialized writers would collide every time
        time.sleep(0.01)

    os.replace = slow_replace
    for k in range(n):
        if kind == "folder":
            curves = [Curve(f"c{j}", "t [s]", np.arange(50.0), {"y": np.ones(50)})
                      for j in range(5)]
            write_report([Section("x", tag, checks=[check_le(tag, 1.0, 2.0)],
                                  curves=curves)], target)
        else:
            atomic_write_text(target, (tag + "\\n") * 20000)
""")


def _writers(kind, target, n):
    env = dict(os.environ, PYTHONPATH=f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    procs = [subprocess.Popen([sys.executable, "-c", _WRITER, kind, str(target), tag, str(n)],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
                              cwd=target.parent)
             for tag in ("alpha", "omega")]
    return [(p.wait(timeout=600), p.stderr.read().decode()) for p in procs]


def test_two_report_writers_into_one_folder(tmp_path):
    from turboctl.report import is_report_folder

    target = tmp_path / "rep"
    results = _writers("folder", target, 15)
    assert [code for code, _ in results] == [0, 0], results
    assert not any("Error" in err or "Traceback" in err for _, err in results), results
    assert is_report_folder(target)
    summary = json.loads((target / "summary.json").read_text())
    assert summary["groups"]["x"]["title"] in ("alpha", "omega")
    assert len(list((target / "data" / "x").glob("*.csv"))) == 5
    assert os.listdir(tmp_path) == ["rep"]  # no temporary or old folder left


def test_two_file_writers_into_one_file(tmp_path):
    target = tmp_path / "out.csv"
    results = _writers("file", target, 60)
    assert [code for code, _ in results] == [0, 0], results
    assert not any("Error" in err or "Traceback" in err for _, err in results), results
    text = target.read_text()
    assert text in ("alpha\n" * 20000, "omega\n" * 20000)  # whole, never mixed
    assert os.listdir(tmp_path) == ["out.csv"]


# ---------------------------------------------------------------------------- signals
_PAUSING = textwrap.dedent("""
    import pathlib, signal, sys, time
    # as in an interactive shell, even when the tests run in the background (SIGINT ignored)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    ready = pathlib.Path(sys.argv[1])
    kind = sys.argv[2]

    def pause(*args, **kwargs):
        ready.write_bytes(b"")  # the temporary file or folder exists now
        while True:
            time.sleep(0.05)  # until the signal comes

    if kind == "report":
        import numpy as np
        import turboctl.report
        from validation import report_content
        from validation.results import Curve, Section
        sections = [Section("x", "x", curves=[Curve("c", "t", np.arange(3.0),
                                                     {"y": np.ones(3)})])]
        report_content.report_parts = lambda data=None: [("x", "x", lambda q: sections)]
        turboctl.report.render_report = pause
        argv = ["report", "--out", "rep"]
    else:
        import validation.files
        real = validation.files.atomic_path

        import contextlib

        @contextlib.contextmanager
        def pausing(*a, **k):
            with real(*a, **k) as tmp:
                pause()
                yield tmp

        validation.files.atomic_path = pausing  # what atomic_write_text calls
        argv = ["params", "--plant", "igv", "--json"]
        from turboctl.common import write_json
        import turboctl.commands.params as params
        params.run = lambda args: write_json("out.json", {"x": 1})
    from turboctl.cli import main
    sys.exit(main(argv))
""")


@pytest.mark.parametrize("kind", ["report", "file"])
@pytest.mark.parametrize("signum,code,word", [(signal.SIGTERM, 143, "terminated"),
                                              (signal.SIGINT, 130, "interrupted")],
                         ids=["SIGTERM", "SIGINT"])
def test_signal_while_writing_leaves_nothing(kind, signum, code, word, tmp_path):
    """The writer is paused (deterministically, by a hook) with its temporary file or
    folder in place; the signal must remove it and leave the old output intact."""
    from turboctl.report import write_report

    if kind == "report":
        write_report(tiny_sections(), tmp_path / "rep")
    else:
        (tmp_path / "out.json").write_bytes(PRECIOUS)
    before = snapshot(tmp_path)
    ready = tmp_path.parent / f"{tmp_path.name}.ready"
    env = dict(os.environ, PYTHONPATH=f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    proc = subprocess.Popen([sys.executable, "-c", _PAUSING, str(ready), kind], cwd=tmp_path,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        for _ in range(6000):  # a safety cap, not a timing assertion
            if ready.exists() or proc.poll() is not None:
                break
            threading.Event().wait(0.05)
        assert ready.exists(), proc.communicate()[1].decode()
        assert hidden_leftovers(tmp_path)  # the temporary is there while it writes
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, err.decode()
    assert err.decode().splitlines()[-1] == f"turboctl: {word}"  # after the progress
    assert "Traceback" not in err.decode()
    assert snapshot(tmp_path) == before  # old output intact, no temporary left


# ------------------------------------------------------------------------------ modes
@pytest.mark.parametrize("umask", [0o022, 0o002, 0o027, 0o077, 0o000])
def test_outputs_honour_the_umask(umask, tmp_path):
    from turboctl.report import write_report
    from validation.files import atomic_write_text

    old = os.umask(umask)
    try:
        f = atomic_write_text(tmp_path / "new" / "out.csv", "x\n")
        rep = write_report(tiny_sections(), tmp_path / "rep")
    finally:
        os.umask(old)
    assert stat.S_IMODE(f.stat().st_mode) == 0o666 & ~umask
    assert stat.S_IMODE(f.parent.stat().st_mode) == 0o777 & ~umask
    assert stat.S_IMODE(rep.stat().st_mode) == 0o777 & ~umask
    for p in rep.rglob("*"):
        want = (0o777 if p.is_dir() else 0o666) & ~umask
        assert stat.S_IMODE(p.stat().st_mode) == want, p


# ---------------------------------------------------------------------------- figures
MAGIC = {".png": b"\x89PNG\r\n\x1a\n", ".pdf": b"%PDF-", ".svg": b"<?xml"}


@pytest.mark.parametrize("suffix", list(MAGIC))
def test_figure_format_follows_the_suffix(suffix, tmp_path):
    from matplotlib.figure import Figure

    from turboctl.common import save_figure

    fig = Figure()
    fig.add_subplot().plot([0, 1])
    path = save_figure(fig, tmp_path / f"f{suffix.upper()}")  # case does not matter
    assert path.read_bytes().startswith(MAGIC[suffix])
    assert os.listdir(tmp_path) == [path.name]


def test_plot_pdf_from_the_command_line(tmp_path, capsys):
    pdf = tmp_path / "sim.pdf"
    code, _, _ = run(SIM + ["--samples", "5", "--plot", pdf], capsys)
    assert code == 0 and pdf.read_bytes().startswith(b"%PDF-")


def test_every_plot_option_is_checked(capsys):
    """Every --plot/--out figure option of every command refuses an unknown suffix: the
    one helper (turboctl.common.plot_file) is wired to all of them."""
    from turboctl.cli import build_parser
    from turboctl.common import OutputPath

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    figure_options = []
    for name, p in sub.choices.items():
        for action in p._actions:
            try:
                probe = action.type("x.zzz") if callable(action.type) else None
            except (TypeError, ValueError):
                continue
            if isinstance(probe, OutputPath) and probe.kind == "plot":
                figure_options.append((name, action.option_strings[0]))
    assert sorted(figure_options) == [("bode", "--out"), ("schedule", "--plot"),
                                      ("simulate", "--plot"), ("static", "--plot"),
                                      ("step", "--out"), ("transient", "--plot"),
                                      ("validate", "--plot")]


# ------------------------------------------------------------------------ strict JSON
def _strict_loads(text: str):
    def refuse(name):
        raise AssertionError(f"non-strict JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def _pointer(doc, ptr: str):
    for token in ptr.split("/")[1:]:
        token = token.replace("~1", "/").replace("~0", "~")
        doc = doc[int(token)] if isinstance(doc, list) else doc[token]
    return doc


def test_dump_json_is_strict_with_reasons():
    from turboctl.common import dump_json

    doc = _strict_loads(dump_json({
        "a": math.inf, "b": [1.0, -math.inf, np.float64("nan")], "c": np.array([1, 2]),
        "d": "-inf", "e/f": {"g~": np.float32(math.inf)}, "h": "fine", "i": np.int64(3)}))
    assert doc["nulls"] == {"/a": "+inf", "/b/1": "-inf", "/b/2": "nan", "/d": "-inf",
                            "/e~1f/g~0": "+inf"}
    for ptr in doc["nulls"]:
        assert _pointer(doc, ptr) is None
    assert doc["c"] == [1, 2] and doc["h"] == "fine" and doc["i"] == 3
    assert doc["provenance"]["tool"] == "turboctl"
    assert "nulls" not in _strict_loads(dump_json({"x": 1.0}))


def _no_nonfinite(doc):
    """No value spells a non-finite number (the reasons in "nulls" do, by design)."""
    if isinstance(doc, dict):
        return all(_no_nonfinite(v) for k, v in doc.items() if k != "nulls")
    if isinstance(doc, list):
        return all(_no_nonfinite(v) for v in doc)
    return not (isinstance(doc, str) and doc.lower() in ("inf", "-inf", "nan", "infinity"))


def test_compare_json_with_a_huge_value_is_strict(tmp_path, capsys):
    rec = tmp_path / "big.csv"
    rec.write_text("# supply_pressure: 37 bar\ntime [s],current [A],piston_position [mm]\n"
                   + "".join(f"{0.002 * k:.3f},0.3,{1e308 if k == 8 else 30 + 0.01 * k}\n"
                             for k in range(20)))
    out = tmp_path / "c.json"
    code, _, err = run(["compare", "--plant", "igv", "--data", rec, "--json", out], capsys)
    if code == 2:  # a range check (issue 11, item 2) may refuse the record: then no file
        assert not out.exists() and err.count("\n") == 1
        return
    assert code == 0
    doc = _strict_loads(out.read_text())
    assert doc["nulls"] and _no_nonfinite(doc)
    assert all(_pointer(doc, p) is None for p in doc["nulls"])
    assert doc["provenance"]["files"] == {str(rec): _sha256(rec)}


def test_design_json_is_strict(capsys):
    code, out, _ = run(["design", "--loop", "igv", "--spec", "pm=60,bw=5Hz", "--json"], capsys)
    assert code == 0
    doc = _strict_loads(out)
    assert _no_nonfinite(doc)
    if doc["metrics"].get("gain_reduction_margin_db") is None:
        # a null carries its reason: beside it (the design's own) or in "nulls"
        reason = (doc["metrics"].get("gain_reduction_margin_db_null_reason")
                  or doc.get("nulls", {}).get("/metrics/gain_reduction_margin_db"))
        assert reason and "inf" in reason
    assert all(_pointer(doc, p) is None for p in doc.get("nulls", {}))
    assert "design --loop igv" in doc["provenance"]["command"]


def test_summary_json_is_strict_and_stamped(tmp_path):
    from turboctl.report import write_report
    from validation.results import Check, Section

    sections = [Section("x", "x", checks=[Check("huge", False, math.inf, "nan", "m")])]
    out = write_report(sections, tmp_path / "rep")
    doc = _strict_loads((out / "summary.json").read_text())
    assert _no_nonfinite(doc) and doc["groups"]["x"]["checks"][0]["value"] is None
    # the requirement summary repeats its worst check's limit
    assert doc["nulls"] == {"/groups/x/checks/0/limit": "nan",
                            "/requirements/0/worst/limit": "nan"}
    assert set(doc["provenance"]) >= {"tool", "version", "command", "date", "files",
                                      "shipped_parameters"}
    assert "by turboctl" in (out / "index.html").read_text()


# ------------------------------------------------------------------------- provenance
def _sha256(path) -> str:
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def test_csv_carries_the_stamp_and_compare_reads_it(tmp_path, capsys):
    import plants
    from turboctl import __version__

    params = tmp_path / "p.toml"
    params.write_text("[parameters]\nsupply_pressure = \"30 bar\"\n")
    csv_path = tmp_path / "sim.csv"
    code, _, _ = run(["simulate", "--plant", "igv", "--duration", "0.02", "--samples", "21",
                      "--input", "current=0.35", "--params", params, "--csv", csv_path],
                     capsys)
    assert code == 0
    first, header = csv_path.read_text().splitlines()[:2]
    assert first.startswith("# turboctl-provenance: ") and header.startswith("time [s],")
    stamp = json.loads(first.split(": ", 1)[1])
    assert stamp["version"] == __version__ and stamp["tool"] == "turboctl"
    assert stamp["command"].startswith("turboctl simulate --plant igv")
    assert stamp["files"] == {str(params): _sha256(params)}
    assert stamp["shipped_parameters"]["plants/data/igv.toml"] == _sha256(
        ROOT / "plants" / "data" / "igv.toml")
    assert "seed" not in stamp and stamp["date"].endswith("+00:00")
    # the record reader skips the stamp: compare reads what simulate wrote
    plant = plants.load("igv")
    signals = {"time", *plant.input_names, *plant.output_names}
    ignore = [n for n in (h.split(" [")[0] for h in header.split(",")) if n not in signals]
    argv = ["compare", "--plant", "igv", "--params", params, "--data", csv_path,
            "--output", "piston_position", "--json", tmp_path / "c.json"]
    for n in ignore:
        argv += ["--ignore", n]
    code, out, err = run(argv, capsys)
    assert code == 0, err
    doc = _strict_loads((tmp_path / "c.json").read_text())
    assert doc["provenance"]["files"] == {str(params): _sha256(params),
                                          str(csv_path): _sha256(csv_path)}


def test_stdout_json_carries_the_stamp(capsys):
    code, out, _ = run(["params", "--plant", "igv", "--json"], capsys)
    doc = _strict_loads(out)
    assert code == 0 and doc["plant"] == "igv" and doc["parameters"]
    assert doc["provenance"]["command"] == "turboctl params --plant igv --json"
