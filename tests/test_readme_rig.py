"""The README's measured-data snippets (`rig/*.csv`) run on a fresh clone: the records
come from `python3 -m validation.rig_records rig`, then the Python block and the two
commands run as written, in a temporary folder."""

import glob
import re
import shlex
from pathlib import Path

import pytest

from turboctl.cli import main
from validation.rig_records import RIG_TRUTH
from validation.rig_records import main as rig_records_main

README = Path(__file__).resolve().parent.parent / "README.md"


def _section() -> str:
    text = README.read_text()
    return text.split("## Measured data")[1].split("\n## ")[0]


@pytest.fixture(scope="module")
def rig_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("clone")
    import os

    here = os.getcwd()
    os.chdir(folder)
    try:
        assert rig_records_main(["rig"]) == 0
    finally:
        os.chdir(here)
    return folder


def test_the_generator_is_documented_and_writes_the_records(rig_folder):
    assert "python3 -m validation.rig_records rig" in _section()
    names = sorted(p.name for p in (rig_folder / "rig").iterdir())
    assert names == ["run01.csv", "run02.csv", "run03.csv", "run04.csv"]
    # a folder holding anything else is refused, nothing written
    (rig_folder / "other").mkdir()
    (rig_folder / "other" / "mine.txt").write_text("keep")
    assert rig_records_main([str(rig_folder / "other")]) == 2
    assert sorted(p.name for p in (rig_folder / "other").iterdir()) == ["mine.txt"]


def test_the_python_block_recovers_the_rig(rig_folder, monkeypatch):
    block = next(b for b in re.findall(r"```python\n(.*?)```", _section(), flags=re.S)
                 if "rig/run01.csv" in b)
    monkeypatch.chdir(rig_folder)
    scope = {}
    exec(compile(block, "README measured-data block", "exec"), scope)
    est = scope["result"].estimates()
    # the records' truth is known: the fit finds it (noise, two records: within 5 %)
    assert est["discharge_coefficient"] == pytest.approx(RIG_TRUTH["discharge_coefficient"],
                                                         rel=0.05)
    assert est["piston_damping"] == pytest.approx(RIG_TRUTH["piston_damping"], rel=0.05)
    assert (rig_folder / "igv_calibrated.toml").is_file()


def test_the_commands_run_as_written(rig_folder, monkeypatch, capsys):
    block = re.search(r"```\n(turboctl compare .*?)```", _section(), flags=re.S).group(1)
    commands = [c for c in block.replace("\\\n", " ").splitlines()
                if c.startswith("turboctl ")]
    assert [c.split()[1] for c in commands] == ["compare", "fit"]
    monkeypatch.chdir(rig_folder)
    for command in commands:
        argv = []
        for word in shlex.split(command.split("#")[0])[1:]:
            argv.extend(sorted(glob.glob(word)) if "*" in word else [word])
        code = main(argv)
        out = capsys.readouterr()
        assert code == 0, out.err
    assert any((rig_folder / "figs").glob("*.png"))
    assert "wrote igv_calibrated.toml" in out.err
