"""One vocabulary and one unit policy on every command: the operating-point words of
design --at on the plant commands, display units in the headers, the unit hint of a bare
number, --output choosing what is printed and written, defaults in every --help, every
file written confirmed on stderr, and design's verdict and exit status."""

import json

import numpy as np
import pytest

import plants
from turboctl.cli import build_parser, main
from turboctl.commands import COMMANDS


def run(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def linear_json(argv, capsys):
    code, out, err = run(["linearize", "--json", *argv], capsys)
    assert code == 0, err
    return json.loads(out)


# ------------------------------------------------------------ operating-point words
def test_stroke_fraction_on_linearize_is_the_piston_position(capsys):
    stroke = plants.load("igv").params.stroke           # 60 mm
    by_word = linear_json(["--plant", "igv", "--at", "stroke_fraction=0.25"], capsys)
    by_signal = linear_json(["--plant", "igv", "--at",
                             f"piston_position={0.25 * stroke * 1e3} mm"], capsys)
    assert by_word["operating_point"]["states"]["piston_position"] == pytest.approx(
        0.25 * stroke, rel=1e-12)
    np.testing.assert_allclose(by_word["A"], by_signal["A"], rtol=1e-9, atol=1e-12)
    # a percentage reads as the same fraction
    by_pct = linear_json(["--plant", "igv", "--at", "stroke_fraction=25 %"], capsys)
    np.testing.assert_allclose(by_pct["B"], by_word["B"], rtol=1e-12)


def test_valve_fraction_on_linearize_and_stroke_fraction_on_bode(capsys):
    fcu = plants.load("fcu")
    d = linear_json(["--plant", "fcu", "--at", "valve_fraction=0.6"], capsys)
    assert d["operating_point"]["states"]["metering_valve_position"] == pytest.approx(
        0.6 * fcu.params.metering_contour_end, rel=1e-9)
    code, out, err = run(["bode", "--plant", "pts", "--at", "stroke_fraction=0.8", "--input",
                          "current", "--output", "piston_position", "--points", "5"], capsys)
    assert code == 0, err


@pytest.mark.parametrize("argv,fragment", [
    (["linearize", "--plant", "igv", "--at", "stroke_fraction=1.5"],
     "--at stroke_fraction=1.5: must lie in (0, 1)"),
    (["trim", "--plant", "igv", "--fix", "stroke_fraction=0.2", "--fix",
      "piston_position=20 mm"], "given twice"),
    (["linearize", "--plant", "igv", "--at", "valve_fraction=0.5"], "no signal"),
    # the unit hint names both readings of a bare number: the display unit and the SI one
    (["trim", "--plant", "engine", "--fix", "pt_speed=2356.2"],
     "'2356.2 rpm' or '2356.2 rad/s' (SI)"),
])
def test_refusals_name_the_word(argv, fragment, capsys):
    code, out, err = run(argv, capsys)
    assert code == 2
    assert fragment in err and len(err.strip().splitlines()) == 1


# --------------------------------------------------------------------- display units
def test_one_display_unit_per_quantity():
    from plants.units import DISPLAY_UNITS

    for name in ("igv", "fcu"):
        plant = plants.load(name)
        for sig in (*plant.states, *plant.inputs, *plant.outputs):
            if sig.unit in ("m", "m/s"):  # positions in mm, so velocities in mm/s
                assert sig.display_unit == DISPLAY_UNITS[sig.unit], (name, sig.name)


def test_simulate_output_selects_what_is_printed_and_written(tmp_path, capsys):
    table = tmp_path / "s.csv"
    code, out, err = run(["simulate", "--plant", "igv", "--input", "current=0.1",
                          "--duration", "0.02", "--samples", "21", "--output",
                          "piston_velocity", "--csv", str(table)], capsys)
    assert code == 0
    printed = [ln.split()[0] for ln in out.strip().splitlines()[2:]]
    assert printed == ["piston_velocity"]
    header = [ln for ln in table.read_text().splitlines() if not ln.startswith("#")][0]
    assert header == ("time [s],current [A],supply_pressure [bar],load_force [N],"
                      "piston_velocity [mm/s]")
    assert err.strip() == f"wrote {table}"


def test_simulate_csv_shows_every_velocity_in_mm_per_s(tmp_path, capsys):
    table = tmp_path / "all.csv"
    assert main(["simulate", "--plant", "igv", "--duration", "0.01", "--samples", "3",
                 "--csv", str(table)]) == 0
    capsys.readouterr()
    header = [ln for ln in table.read_text().splitlines() if not ln.startswith("#")][0]
    velocities = [h for h in header.split(",") if "_velocity" in h]
    assert velocities and all(h.endswith("[mm/s]") for h in velocities), velocities


def test_schedule_prints_the_supply_pressure_in_bar(capsys):
    code, out, _ = run(["schedule", "--loop", "igv", "--grid", "supply_pressure=15bar;37bar",
                        "--grid", "stroke_fraction=0.5", "--structure", "p"], capsys)
    assert code == 0
    lines = out.splitlines()
    assert lines[1].startswith("supply_pressure [bar]")
    assert [ln.split()[0] for ln in lines[3:5]] == ["15", "37"]


# ------------------------------------------------------------------- help and files
def _subparsers():
    parser = build_parser()
    action = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return action.choices


def test_every_help_shows_defaults_and_no_literal_percent_pair():
    choices = _subparsers()
    assert set(COMMANDS) <= set(choices)
    for name in COMMANDS:
        text = choices[name].format_help()
        assert "%%" not in text, name
        with_default = [a for a in choices[name]._actions if a.option_strings
                        and a.default not in (None, False, [], "==SUPPRESS==")]
        for action in with_default:
            assert "default" in (choices[name]._get_formatter()._get_help_string(action)
                                 or ""), (name, action.dest)
    assert "(default: 0.1)" in choices["bode"].format_help()


def test_bode_out_is_confirmed_on_stderr(tmp_path, capsys):
    png = tmp_path / "b.png"
    code, out, err = run(["bode", "--plant", "igv", "--input", "current", "--output",
                          "piston_position", "--points", "5", "--out", str(png)], capsys)
    assert code == 0 and png.is_file()
    assert err.strip() == f"wrote {png}" and "wrote" not in out


def test_static_check_lines_show_value_limit_and_no_none():
    from turboctl.commands.static import check_line
    from validation.results import Check, check_le

    assert check_line(check_le("TIT peak", 1500.0, 2200.0, "K")) == \
        "pass  TIT peak: 1500 K (limit <= 2200 K)"
    line = check_line(Check("SFC rises as power falls", False, None, None, "", "", ""))
    assert line == "FAIL  SFC rises as power falls" and "None" not in line


# ---------------------------------------------------------------- design's verdict
def test_design_prints_the_point_and_the_verdict_and_exits_1_on_a_miss(tmp_path, capsys):
    saved = tmp_path / "d.json"
    argv = ["design", "--loop", "igv", "--structure", "p", "--spec", "bw=40Hz"]
    code, out, err = run(argv + ["--output", str(saved)], capsys)
    assert code == 1
    assert "operating point: supply_pressure 37 bar" in out
    assert out.rstrip().splitlines()[-1].startswith("verdict: MISSED bandwidth (min 40 Hz, "
                                                    "achieved ")
    assert err.strip() == f"wrote {saved}"
    code, out, err = run(argv + ["--allow-fail", "--json"], capsys)
    assert code == 0
    assert json.loads(out)["all_met"] is False        # stdout: the JSON only
    assert err.strip().startswith("verdict: MISSED")


def test_the_readme_names_every_command():
    # the README's command list is written by hand: this keeps it complete
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    line = text[text.index("Commands: "):].split(". ", 1)[0]
    assert set(re.findall(r"`([a-z-]+)`", line)) == set(COMMANDS)
