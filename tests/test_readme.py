"""The README's Python examples run as written (those that need the user's own data
excepted), and its first lines are the two fresh-machine commands."""

import re
from pathlib import Path

import pytest

# with pytest-xdist, the tests sharing a session fixture run on one worker
pytestmark = pytest.mark.xdist_group("quick_report")

README = Path(__file__).resolve().parent.parent / "README.md"
# the measured-data example reads rig/*.csv, which `python3 -m validation.rig_records rig`
# writes: tests/test_readme_rig.py runs it so (and tests/test_cli_data.py the same calls)
BLOCKS = [b for b in re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
          if "rig/run01.csv" not in b]


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_python_block_runs(index, tmp_path, monkeypatch, request):
    block = BLOCKS[index]
    monkeypatch.chdir(tmp_path)
    if "build_sections(quick=True)" in block:
        # the same call the quick report made once in this run (quick_report fixture):
        # its result is reused rather than computed a second time (about 40 s)
        from validation import report_content

        shared = request.getfixturevalue("quick_report")

        def build_sections(quick=False, progress=None, data=None):
            assert quick and data is None
            return shared.sections

        monkeypatch.setattr(report_content, "build_sections", build_sections)
    exec(compile(block, f"README block {index}", "exec"), {})


def test_first_lines_are_the_install_and_run_commands():
    lines = README.read_text().splitlines()
    assert lines[3].startswith("python3 -m pip install -e . && turboctl report")
    assert lines[4].startswith("python3 -m pip install -e '.[test]' && python3 -m pytest -q")
    assert "chromium" in lines[4]   # the browser test's Debian package, named
    ci = (README.parent / ".ci" / "run").read_text()
    assert "python3 -m pip install -e '.[test]'" in ci and "python3 -m pytest -q" in ci
