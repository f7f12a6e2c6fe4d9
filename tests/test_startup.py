"""Start-up stays light (issue 16, deliverable 4): the command line's parser, every
command's ``--help``, ``import plants`` and the unit module load none of the numerical
packages; the pint registry is built on first use, from a cache that cannot break it.

Checked on ``sys.modules`` in fresh interpreters, never on wall time
(``bench/bench_startup.py`` measures the times).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: what building the parser and printing any help must not import
HEAVY = ("numpy", "casadi", "pint", "scipy", "control", "matplotlib", "pandas",
         "linearize", "design.governor", "design.plant_loops", "validation.compare",
         "validation.report_content", "turboctl.report", "plants.model")


def _run(code: str, env: dict | None = None) -> str:
    env = dict(os.environ if env is None else env)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env,
                         capture_output=True, text=True, check=True)
    return out.stdout.strip()


def _loaded_after(statement: str) -> list[str]:
    code = (f"import sys\n{statement}\n"
            f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules))")
    return _run(code).split()


def test_the_parser_and_every_command_help_load_no_numerical_package():
    statement = """
import argparse, contextlib, io
from turboctl.cli import build_parser
from turboctl.commands import COMMANDS
parser = build_parser()
sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
assert sorted(sub.choices) == sorted(COMMANDS), sorted(sub.choices)
text = parser.format_help() + ''.join(p.format_help() for p in sub.choices.values())
assert 'params' in text and '--plant' in text
"""
    assert _loaded_after(statement) == []


def test_the_planted_check_sees_a_heavy_import():
    """The check can fail: a statement importing numpy is caught."""
    assert _loaded_after("import plants.units, numpy") == ["numpy"]


@pytest.mark.parametrize("argv", [["--help"], ["trim", "--help"], ["report", "--help"]])
def test_help_runs_as_a_user_types_it(argv):
    code = ("import sys, runpy\n"
            f"sys.argv = ['turboctl', *{argv!r}]\n"
            "try:\n"
            "    runpy.run_module('turboctl', run_name='__main__')\n"
            "except SystemExit as exc:\n"
            "    assert exc.code in (0, None), exc.code\n"
            f"print('LOADED', ' '.join(m for m in {HEAVY!r} if m in sys.modules))")
    out = _run(code)
    assert "usage: turboctl" in out
    assert out.splitlines()[-1].strip() == "LOADED"


def test_import_plants_and_its_light_modules_load_nothing_heavy():
    assert _loaded_after("import plants, plants.errors, plants.limits, plants.units, "
                         "plants.atmosphere") == []


def test_the_unit_registry_is_built_on_first_use(tmp_path):
    env = dict(os.environ, TURBOCTL_CACHE=str(tmp_path))  # no factor known yet
    out = _run("import sys\n"
               "import plants.units as u\n"
               "before = 'pint' in sys.modules\n"
               "v = u.parse_quantity('37 bar', 'Pa')\n"
               "print(before, 'pint' in sys.modules, v, u.ureg is u.unit_registry())", env)
    assert out == "False True 3700000.0 True"


_CONVERSIONS = ("import sys\n"
                "import plants.units as u\n"
                "values = [u.parse_quantity('37.3 bar', 'Pa'), u.to_si(12.7, 'mm', 'm'),\n"
                "          u.from_si(0.0123456789, 'm', 'mm'), u.from_si(3.3e6, 'Pa', 'bar'),\n"
                "          u.parse_quantity('1 L/min', 'm**3/s')]\n"
                "print(repr(values), 'pint' in sys.modules)")


def test_known_factors_convert_without_pint_to_the_same_bits(tmp_path):
    """A second process converts the units a first one converted without importing
    pint, to exactly the same floats; an offset unit (degC) always goes through pint."""
    env = dict(os.environ, TURBOCTL_CACHE=str(tmp_path))
    first = _run(_CONVERSIONS, env)
    assert first.endswith(" True")
    second = _run(_CONVERSIONS, env)
    assert second == first[:-len("True")] + "False"
    out = _run("import sys\nimport plants.units as u\n"
               "print(u.from_si(300.0, 'K', 'degC'), 'pint' in sys.modules)", env)
    out2 = _run("import sys\nimport plants.units as u\n"
                "print(u.from_si(300.0, 'K', 'degC'), 'pint' in sys.modules)", env)
    assert out == out2 == "26.850000000000023 True"
    # a dimension error is pint's message, whatever is known
    err = _run("import plants.units as u\n"
               "try:\n    u.parse_quantity('3 bar', 'm')\n"
               "except ValueError as exc:\n    print(exc)", env)
    assert "has dimension" in err


def test_lazy_package_names_resolve_to_the_same_objects():
    """``linearize.trim`` is the function even after the module of the same name was
    imported (the import system sets a loaded submodule on its package)."""
    out = _run("import plants, linearize\n"
               "from plants.registry import load\n"
               "import linearize.trim\n"
               "from linearize.trim import trim as trim_function\n"
               "from linearize import trim\n"
               "print(plants.load is load, trim is trim_function, linearize.trim is trim)")
    assert out == "True True True"


def test_a_trim_loads_no_python_control():
    out = _run("import sys, plants\n"
               "from linearize import trim\n"
               "op = trim(plants.load('igv'), hold=True)\n"
               "print(op.residual_norm < 1e-6, "
               "[m for m in ('control', 'matplotlib', 'scipy.optimize') if m in sys.modules])")
    assert out == "True []"


@pytest.mark.parametrize("cache", ["file", "corrupt"])
def test_a_broken_unit_cache_never_breaks_the_units(tmp_path, cache):
    """TURBOCTL_CACHE on a file (no folder can be made) or a cache of garbage: the
    registry is built from pint's definitions, conversions unchanged."""
    env = dict(os.environ)
    if cache == "file":
        target = tmp_path / "not-a-folder"
        target.write_text("x")
    else:
        target = tmp_path / "cache"
        import pint

        folder = target / f"pint-{pint.__version__}"
        folder.mkdir(parents=True)
        _run("import plants.units as u; u.unit_registry()",
             dict(env, TURBOCTL_CACHE=str(target)))
        files = list(folder.glob("*.pickle"))
        assert files, "the cache was not filled"
        for f in files:
            f.write_bytes(b"garbage")
    env["TURBOCTL_CACHE"] = str(target)
    out = _run("import plants.units as u\n"
               "print(u.parse_quantity('2 mm', 'm'), u.from_si(300.0, 'K', 'degC'))", env)
    assert out == "0.002 26.850000000000023"


def test_the_cache_is_filled_whole_under_a_temporary_name(tmp_path):
    env = dict(os.environ, TURBOCTL_CACHE=str(tmp_path))
    _run("import plants.units as u; u.unit_registry()", env)
    entries = sorted(p.name for p in tmp_path.iterdir())
    assert len(entries) == 1 and entries[0].startswith("pint-"), entries
    assert list((tmp_path / entries[0]).glob("*.pickle"))
