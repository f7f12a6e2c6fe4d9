"""The ECU laws exported as C99 (design.c_export, turboctl export --loop): compiled with
gcc -std=c99 -Wall -Wextra -Werror -pedantic -O2, loaded through ctypes, matched against
the Python discrete laws of design.ecu_law (the single source) on recorded input
sequences, at scheduled operating points, and in closed loop on the CasADi plant.

The references are the Python laws themselves (the C must reproduce them, that is the
claim) and, for the scheduled points, the artifact's gain tables read directly. Compiled
libraries are cached (design.c_export.build_library under plants.compiled.cache_folder),
so a second run compiles nothing; a first run compiles 8 libraries at -O2, 0.1-0.3 s of
CPU each.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from design import c_export as ce

pytestmark = pytest.mark.skipif(ce.compiler() is None, reason="no C compiler")

POSITION = ("igv", "pts", "fcu")


@pytest.fixture(scope="module")
def position_exports():
    """Each position loop's law and export files (the shipped artifacts)."""
    out = {}
    for loop in POSITION:
        law = ce.position_law(loop)
        out[loop] = (law, ce.export_files(law, 1500))
    return out


@pytest.fixture(scope="module")
def governor_export():
    """The governor as the code designs it (design.engine_outer_loop at rated power,
    shared per process with the engine studies) and its export files."""
    from validation.engine_closed_loop import engine_design

    _engine, outer = engine_design()
    ecu = outer["designs"]["governor"].loop.ecu
    law = ce.governor_law(outer["selection"], outer["limits"], ecu.sample_time,
                          ecu.discretization)
    return law, ce.export_files(law, 4000)


def test_flags_are_the_strict_ones():
    assert ce.CFLAGS == ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2")


@pytest.mark.parametrize("loop", POSITION)
def test_position_loop_matches_the_python_law(position_exports, loop):
    """Double: every command to 1e-12 relative (measured: bit-identical) and the same
    clamped flag; float: within 1e-5 of the 1 A range. The vectors saturate at both
    limits and clamp the scheduling inputs (else they would not test those branches)."""
    law, files = position_exports[loop]
    inputs = ce.test_vectors(law, 1500)
    py, flags = ce.law_outputs(law, inputs)
    assert np.any(py == 0.0) and np.any(py == 1.0) and 0 < flags.mean() < 1
    double = ce.verify(law, files, inputs=inputs)
    assert double["error"] <= 1e-12 and double["flag_mismatches"] == 0
    single = ce.verify(law, files, inputs=inputs, float_build=True)
    assert single["error"] <= 1e-5, single


def test_design_artifact_exports_the_unscheduled_law():
    """--design with a design artifact: its EcuLaw (no scheduling inputs) matches too."""
    from design.artifacts import default_artifact_path

    law = ce.position_law("fcu", default_artifact_path("fcu", "design"))
    assert not law.variables and law.law.integrator
    files = ce.export_files(law, 600)
    assert "pump_speed" not in files["turboctl_fcu.h"]
    result = ce.verify(law, files)
    assert result["met"] and result["error"] <= 1e-12


@pytest.mark.parametrize("loop", ("igv", "fcu"))
def test_scheduled_points_against_the_artifact_tables(position_exports, loop):
    """At grid points, a cell midpoint and outside the grid (clamped), the C law's first
    command is ``bias + sign (kp + c_q) e`` with ``kp``, ``ki`` read from the schedule
    artifact's JSON (bilinear between points), independently of the generator's tables."""
    from design.artifacts import default_artifact_path

    law, files = position_exports[loop]
    art = json.loads(default_artifact_path(loop, "schedule").read_text())
    nominal = json.loads(default_artifact_path(loop, "design").read_text())
    names = art["variables"]
    axes = [np.asarray(art["axes"][v]) for v in names]
    kp = np.asarray(art["gains"]["kp"])
    ki = np.asarray(art["gains"].get("ki", np.zeros_like(kp)))
    gain, null = art["lvdt"]["gain"], art["lvdt"]["null"]
    sign, bias, dt = art["sign"], nominal["bias_A"], nominal["ecu"]["sample_time_s"]
    clib = ce.CLaw(law, ce.build_library(files, loop))
    points = [(axes[0][0], axes[1][0]), (axes[0][1], axes[1][2]), (axes[0][2], axes[1][1]),
              (0.5 * (axes[0][0] + axes[0][1]), 0.3 * axes[1][1] + 0.7 * axes[1][2]),
              (2 * axes[0][-1], -1.0)]
    from scipy.interpolate import RegularGridInterpolator

    for p in points:
        clamped = [float(np.clip(v, a[0], a[-1])) for v, a in zip(p, axes)]
        k_p = RegularGridInterpolator(axes, kp)(clamped)[0]
        k_i = RegularGridInterpolator(axes, ki)(clamped)[0]
        setpoint = null * 1.01
        y = 0.0
        e = gain * (setpoint - null) - y
        want = float(np.clip(bias + sign * (k_p + 0.5 * k_i * dt) * e, 0.0, 1.0))
        clib.init()
        got, flag = clib.step([setpoint, y, *p])
        assert got == pytest.approx(want, rel=1e-12)
        assert flag == (clamped != list(p))


#: the governor's design is shared per process with the engine studies of the quick
#: report's worker (validation.engine_closed_loop.engine_design): grouped onto it
governor_group = pytest.mark.xdist_group("quick_report")


def _body(text: str) -> str:
    """A generated file without its banner (which names the source)."""
    return text.split("*/", 1)[1]


@governor_group
def test_governor_matches_the_python_law(governor_export):
    """The scheduled governor (acceleration/deceleration tables on corrected HP speed,
    TIT/HP/PT limiters, the idle minimum loop, sensor lags and the TIT compensator):
    every selection branch visited; double within 1e-12 relative (measured 1.6e-14),
    float within 1e-5 of the fuel range; the selected loop identical in double."""
    law, files = governor_export
    inputs = ce.test_vectors(law, 4000)
    _, selected = ce.law_outputs(law, inputs)
    assert set(selected.astype(int)) == set(range(len(law.law.selection.names) + 2))
    double = ce.verify(law, files, inputs=inputs)
    assert double["error"] <= 1e-12 and double["flag_mismatches"] == 0, double
    single = ce.verify(law, files, inputs=inputs, float_build=True)
    assert single["error"] <= 1e-5, single


@governor_group
def test_governor_selection_round_trips(governor_export):
    """governor.selection.json (what --design reads back) rebuilds the same C."""
    law, files = governor_export
    back = ce.selection_from_dict(json.loads(files["governor.selection.json"]))
    for name, text in ce.generate(back).items():
        assert _body(text) == _body(files[name])


def _c_sampled_loop(plant, clib, law, loop, duration, reference, op):
    """The sampled loop of validation.closed_loop.simulate_sampled_loop with the C law
    in place of the CasADi one: the same plant + LVDT filter, integrator, one-sample
    delay and scheduling signals, stepped one ECU sample at a time in Python."""
    import casadi as ca

    from plants.compose import connect
    from plants.integration import scaled_integrator, scaled_ode
    from validation.closed_loop import _scheduling_signals, lvdt_filter

    dt = loop.ecu.sample_time
    n = int(round(duration / dt))
    held = connect({"plant": plant, "lvdt": lvdt_filter(loop.sensor.filter_cutoff)},
                   {"lvdt.signal": f"plant.{loop.measurement}"},
                   prefixes={"plant": "", "lvdt": "lvdt_"}, outputs=["lvdt.filtered"],
                   name=f"{plant.name}_with_lvdt")
    scale = plant.state_scales()
    z, ode = scaled_ode(held.x, ca.substitute(held.f, held.p, ca.DM(held.parameter_vector)),
                        held.state_scales())
    integ = scaled_integrator("ecu_interval", z, ode, p=held.u, grid=dt, rtol=1e-6,
                              atol=1e-8, max_steps=100000)
    x_phys = z[:plant.nstates] * ca.DM(scale)
    sched = ca.Function("sched", [z, held.u], [ca.vertcat(*_scheduling_signals(
        plant, loop, law.law.variables, x_phys, held.u))])
    base = np.asarray(op.inputs, float)
    ia, im = plant.input_index(loop.actuator), plant.output_index(loop.measurement)
    xp0 = plant.state_vector(op)
    y0 = float(plant.output(xp0, base)[im])
    zk = np.concatenate([xp0 / scale, [y0]])
    i0 = float(base[ia])
    s0 = np.asarray(sched(zk, base)).ravel()
    clib.init()
    if law.law.integrator:
        clib.init_command(i0, [y0, *s0])
    queue = i0  # the ECU's one-sample delay
    positions = [float(xp0[plant.state_index(loop.output)])]
    for _ in range(n):
        s = np.asarray(sched(zk, base)).ravel()
        cmd, _flag = clib.step([reference, float(zk[plant.nstates]), *s])
        u = base.copy()
        u[ia] = queue
        queue = cmd
        zk = np.asarray(integ(x0=zk, p=u)["xf"]).ravel()
        positions.append(float(zk[plant.state_index(loop.output)] * scale[
            plant.state_index(loop.output)]))
    return np.asarray(positions)


@pytest.mark.parametrize("loop", POSITION)
def test_closed_loop_c_against_python(position_exports, loop):
    """On the nonlinear plant at a point between grid points (the coefficients
    interpolated every sample), a 2 % step over 40 ms: the C law in the loop gives the
    Python sampled loop's positions to 1e-9 relative (the same integrator; the laws'
    commands agree to the last bit, so what may differ is only the loop's bookkeeping;
    measured: identical)."""
    from design.artifacts import default_artifact
    from design.plant_loops import operating_point
    from validation.closed_loop import simulate_sampled_loop

    law, files = position_exports[loop]
    gs = law.law.schedule
    point = {v: float(0.5 * (a[0] + a[1])) for v, a in zip(gs.variables, gs.axes)}
    plant, op = operating_point(loop, point)
    nominal = default_artifact(loop, "design", "full").loop
    ref = float(op.state(nominal.output)) * 1.02
    py = simulate_sampled_loop(plant, law.law, nominal, 0.04, ref, x0=op)
    clib = ce.CLaw(law, ce.build_library(files, loop))
    c = _c_sampled_loop(plant, clib, law, nominal, 0.04, ref, op)
    want = py.outputs[nominal.output]
    assert abs(want[-1] - want[0]) > 0.5 * abs(ref - want[0])  # it moved
    np.testing.assert_allclose(c, want, rtol=1e-9, atol=1e-15)


# ---------------------------------------------------------------- the command
def test_cli_export_writes_verifies_and_keeps_the_marker_rule(tmp_path, capsys):
    from turboctl.cli import main
    from turboctl.commands import export as cmd

    assert cmd.EXPORT_FORMAT == ce.EXPORT_FORMAT and tuple(cmd.LOOPS) == ce.LOOPS
    out = tmp_path / "igv_c"
    assert main(["export", "--loop", "igv", "--out", str(out), "--verify",
                 "--samples", "300"]) == 0
    text = capsys.readouterr().out
    assert "PASS" in text
    files = {p.name for p in out.iterdir()}
    assert files == {"turboctl_igv.c", "turboctl_igv.h", "README.md", "vectors.csv",
                     "export.json"}
    assert cmd.is_export_folder(out)
    # a folder turboctl exported into is replaced; with a file added it is refused
    assert main(["export", "--loop", "igv", "--out", str(out), "--float",
                 "--samples", "300"]) == 0
    assert "#define TURBOCTL_FLOAT" in (out / "turboctl_igv.h").read_text()
    (out / "mine.txt").write_text("keep")
    capsys.readouterr()
    assert main(["export", "--loop", "igv", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--out" in err
    assert (out / "mine.txt").read_text() == "keep"


@governor_group
def test_cli_governor_from_a_selection_file(tmp_path, governor_export, capsys):
    from turboctl.cli import main

    law, files = governor_export
    sel = tmp_path / "governor.selection.json"
    sel.write_text(files["governor.selection.json"])
    out = tmp_path / "gov"
    assert main(["export", "--loop", "governor", "--design", str(sel), "--out", str(out),
                 "--samples", "500", "--verify"]) == 0
    assert _body((out / "turboctl_governor.c").read_text()) == _body(
        files["turboctl_governor.c"])


@pytest.mark.parametrize("argv, culprit", [
    (["--loop", "nope", "--out", "x"], "--loop"),
    (["--loop", "igv"], "--out"),
    (["--loop", "igv", "--out", "/proc/turboctl_x"], "--out"),
    (["--loop", "igv", "--out", "x", "--design", "missing.json"], "--design"),
    (["--plant", "nope", "--fmu", "x.fmu"], "--plant"),
])
def test_cli_bad_targets_one_line_exit_2(tmp_path, monkeypatch, capsys, argv, culprit):
    from turboctl.cli import main

    monkeypatch.chdir(tmp_path)
    try:
        code = main(["export", *argv])
    except SystemExit as exc:  # argparse's own refusals (a choice not offered)
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and culprit in err
    assert not (tmp_path / "x").exists()


def test_cli_no_compiler_for_verify(tmp_path, monkeypatch, capsys):
    from turboctl.cli import main

    monkeypatch.setenv("CC", "turboctl-no-such-compiler")
    assert main(["export", "--loop", "igv", "--out", str(tmp_path / "o"), "--verify"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "compiler" in err
    assert not (tmp_path / "o").exists()


def test_cli_fmu_export_writes_a_valid_fmu_and_refuses_bad_targets(tmp_path, capsys):
    # the command's FMU form end to end (plants.fmu.write_fmu; tests/test_export_fmu.py
    # checks the FMU's numbers)
    from fmpy import read_model_description

    from turboctl.cli import main

    fmu = tmp_path / "igv.fmu"
    assert main(["export", "--plant", "igv", "--fmu", str(fmu),
                 "--set", "bulk_modulus=10000 bar"]) == 0
    md = read_model_description(str(fmu), validate=True)
    assert md.modelExchange is not None and md.coSimulation is not None
    assert any(v.name == "outputs.piston_position" for v in md.modelVariables)
    capsys.readouterr()
    for argv, culprit in ((["--plant", "nosuch", "--fmu", str(tmp_path / "x.fmu")], "nosuch"),
                          (["--plant", "igv", "--fmu", str(tmp_path / "x.zip")], ".fmu"),
                          (["--plant", "igv", "--fmu", str(tmp_path / "x.fmu"),
                            "--set", "no_such_parameter=1"], "no_such_parameter")):
        assert main(["export", *argv]) == 2, argv
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and culprit in err, err
    assert not (tmp_path / "x.fmu").exists() and not (tmp_path / "x.zip").exists()



@pytest.mark.parametrize("structure, gains, anti_windup", [
    ("pid", {"kp": 0.03, "ki": 12.0, "kd": 2e-4}, "back_calculation"),
    ("pi_lowpass", {"kp": 0.03, "ki": 12.0, "rolloff": 600.0}, "conditional"),
    ("pi", {"kp": 0.03, "ki": 12.0}, "none"),
    ("lead_lag", {"k": 0.04, "zero": 60.0, "pole": 600.0}, "back_calculation"),
])
def test_other_structures_and_anti_windup_modes(structure, gains, anti_windup):
    """The generator is not tied to the shipped P and PI laws: a law with remainder
    states (PID filter, roll-off, lead-lag) and each anti-windup mode matches too."""
    from design.controllers import Controller
    from design.ecu_law import EcuLaw

    law = EcuLaw(Controller(structure, gains, sign=1, bias=0.4), 1e-3, limits=(0.0, 1.0),
                 bias=0.4, reference_gain=6000.0, reference_null=5e-4,
                 anti_windup=anti_windup)
    plaw = ce.PositionLaw("fcu", law, "a test law", [], "lvdt_signal",
                          "metering_valve_position_reference", "m")
    files = ce.export_files(plaw, 800)
    inputs = ce.test_vectors(plaw, 800)
    py, _ = ce.law_outputs(plaw, inputs)
    assert np.any(py == 0.0) and np.any(py == 1.0)
    result = ce.verify(plaw, files, inputs=inputs)
    assert result["error"] <= 1e-12, result


def test_scheduled_law_with_remainder_states():
    """A scheduled PID (the FCU schedule artifact with a derivative gain added over the
    grid): the interpolated A, B, C tables of the remainder's state match too."""
    from design.artifacts import default_artifact, default_artifact_path, schedule_from_dict
    from design.ecu_law import ScheduledEcuLaw

    d = json.loads(default_artifact_path("fcu", "schedule").read_text())
    kp = np.asarray(d["gains"]["kp"])
    d["structure"] = "pid"
    d["gains"]["kd"] = (2e-4 * (1.0 + 0.3 * np.arange(kp.size).reshape(kp.shape)
                                / kp.size)).tolist()
    gs = schedule_from_dict(d)
    base = default_artifact("fcu", "design").loop
    slaw = ScheduledEcuLaw(gs, base, fixed_bias=base.bias)
    assert slaw.laws.flat[0].a.shape[0] == 1
    plaw = ce.PositionLaw("fcu", slaw, "a test schedule",
                          [("pump_speed", "rad/s", ""), ("valve_fraction", "", "")],
                          "lvdt_signal", "metering_valve_position_reference", "m")
    files = ce.export_files(plaw, 800)
    result = ce.verify(plaw, files)
    assert result["error"] <= 1e-12 and result["flag_mismatches"] == 0, result


# ------------------------------------------------------------------------------------------
# The governor's gain schedule on corrected HP speed in the exported C (issue 13 / 15): the
# shipped governor's table (design/data/governor-full.schedule.json) as static const
# arrays, interpolated and clamped as in Python. References: the artifact's JSON read
# directly (the first commands' gains) and the Python law (back-to-back sequences).

RPM = np.pi / 30.0


@pytest.fixture(scope="module")
def governor_table():
    from design.artifacts import default_artifact_path

    d = json.loads(default_artifact_path("governor", "schedule").read_text())
    return (np.asarray(d["axes"]["corrected_hp_speed"]), np.asarray(d["gains"]["kp"]),
            np.asarray(d["gains"]["ki"]))


def _governor_row(law, *, nc, t1, error, p3=None):
    """An input row (test-vector layout) with the governor selected: PT speed ``error``
    under the rated reference, corrected HP speed ``nc`` at ``T1``, the limiters'
    signals inside their limits, P3 such that the bias lies midway (geometrically)
    between the deceleration and acceleration schedules unless given."""
    g = law
    sel = g.law.selection
    theta = t1 / 288.15
    if p3 is None:
        acc = float(sel.schedules.fuel_limit("accel", nc, 1.0, t1))
        dec = float(sel.schedules.fuel_limit("decel", nc, 1.0, t1))
        p3 = sel.bias / np.sqrt(acc * dec)
    ref = g.limits["pt_speed_limiter"] / 1.03
    vals = {"pt_speed": ref - error, "tit": 1400.0, "hp_speed": nc * np.sqrt(theta),
            "p3": p3, "T1": t1}
    return np.array([ref] + [vals[s] for s in sel.signal_names]
                    + [g.limits[n] for n in sel.names[1:]])


@governor_group
def test_governor_export_carries_the_schedule_table(governor_export, governor_table):
    """The exported governor is the scheduled one: its table is the shipped artifact's,
    written as static const arrays, and governor.selection.json records it."""
    law, files = governor_export
    gov = law.law.selection.governor_schedule
    assert gov is not None
    speeds, kp, ki = governor_table
    assert np.array_equal(gov.speeds, speeds) and np.array_equal(gov.kp, kp)
    assert np.array_equal(gov.ki, ki)
    c = files["turboctl_governor.c"]
    n = len(speeds)
    for name in ("governor_speed", "governor_kp", "governor_ki"):
        assert f"static const turboctl_real {name}[{n}]" in c
    sel_json = json.loads(files["governor.selection.json"])
    assert sel_json["governor_schedule"]["kp"] == list(kp)
    # the fixed-gain law stays exportable (a schedule of None): no table in its C
    fixed = ce.governor_law(law.law.selection, law.limits, law.law.sample_time,
                            law.law.method, governor_schedule=None)
    assert fixed.law.selection.governor_schedule is None
    assert "governor_kp" not in ce.generate(fixed)["turboctl_governor.c"]


@governor_group
@pytest.mark.parametrize("rpm, t1", [(36000.0, 288.15), (42000.0, 243.15),
                                     (39000.0, 323.15), (44321.0, 268.65),
                                     (33000.0, 288.15), (48500.0, 243.15)])
def test_scheduled_governor_gains_against_the_artifact(governor_export, governor_table,
                                                       rpm, t1):
    """At grid points, off-grid and beyond both ends (clamped), the C law's first two
    commands at a held PT error ``e`` give ``kp``, ``ki`` of the artifact's table
    (linear between breakpoints, end values outside) times ``1 / sqrt(theta)``:
    ``w_1 = w_0 + (kp + ki T/2) f e``, ``w_2 - w_1 = ki T f e``."""
    law, files = governor_export
    speeds, kp_t, ki_t = governor_table
    sel, dt = law.law.selection, law.law.sample_time
    nc = rpm * RPM
    c = float(np.clip(nc, speeds[0], speeds[-1]))
    f = 1.0 / np.sqrt(t1 / 288.15)
    want_kp, want_ki = np.interp(c, speeds, kp_t) * f, np.interp(c, speeds, ki_t) * f
    e = 5.0
    row = _governor_row(law, nc=nc, t1=t1, error=e)
    py, sel_py = ce.law_outputs(law, np.array([row, row]))
    assert list(sel_py) == [0, 0]   # the governor is selected (else nothing is tested)
    clib = ce.CLaw(law, ce.build_library(files, "governor"))
    clib.init()
    w1, k1 = clib.step(row)
    w2, k2 = clib.step(row)
    assert (k1, k2) == (0, 0)
    assert (w1 - sel.bias) / (f * e) == pytest.approx((want_kp + 0.5 * dt * want_ki) / f,
                                                      rel=1e-9)
    assert (w2 - w1) / (dt * e) == pytest.approx(want_ki, rel=1e-6)
    assert [w1, w2] == pytest.approx(list(py), rel=1e-12)


@governor_group
def test_scheduled_governor_sweep_matches_the_python_law(governor_export):
    """Back to back while the corrected HP speed sweeps the table and beyond both ends
    (33,000-49,000 rpm, cold and hot days) under a moving PT error: double within 1e-12
    relative with the same selected loop, float within 1e-5 of the fuel range; the
    scheduled gains matter (the fixed-gain law differs)."""
    law, files = governor_export
    n = 1500
    rows = []
    for k in range(n):
        t1 = 248.15 if k < n // 2 else 318.15
        top = 49000.0 if t1 < 288 else 44000.0   # the hot day's HP speed under its limit
        rpm = 33000.0 + (top - 33000.0) * ((k % (n // 2)) / (n // 2))
        rows.append(_governor_row(law, nc=rpm * RPM, t1=t1,
                                  error=3.0 * np.sin(k / 60.0), p3=1.6e6))
    inputs = np.array(rows)
    py, selected = ce.law_outputs(law, inputs)
    assert np.mean(selected == 0) > 0.5
    double = ce.verify(law, files, inputs=inputs)
    assert double["error"] <= 1e-12 and double["flag_mismatches"] == 0, double
    single = ce.verify(law, files, inputs=inputs, float_build=True)
    assert single["error"] <= 1e-5, single
    fixed = ce.governor_law(law.law.selection, law.limits, law.law.sample_time,
                            law.law.method, governor_schedule=None)
    py_fixed, _ = ce.law_outputs(fixed, inputs)
    assert np.max(np.abs(py_fixed - py)) > 1e-6
