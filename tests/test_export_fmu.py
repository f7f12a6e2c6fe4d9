"""Plants as FMUs (plants.fmu.write_fmu): validated and simulated by a real FMI importer.

FMPy is the importer: it validates the model description against the FMI 2.0 schema
and rules, and simulates the FMU with its own CVODE (Model Exchange) or calls the FMU's
embedded RODAS3 (Co-Simulation). The references are ``plant.simulate`` (CVODES through
CasADi's Python interface, not the FMU's C) and ``plant.nominal_state`` (CasADi's Newton
in Python, not the FMU's Newton in C).

Match error: the largest ``|y_fmu - y_python|`` over the run, divided by the largest
``|y_python|`` of that output, taken over every output of the plant.

The FMUs are compiled once per session (the CasADi part is cached on disk by
``plants.compiled.cache_folder``).
"""

from __future__ import annotations

import os
import shutil
import zipfile
from ctypes import c_double

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Model  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

import plants  # noqa: E402
from plants import fmu as plant_fmu  # noqa: E402
from plants.errors import ExportError, ParameterError, UnknownPlantError  # noqa: E402

pytestmark = [
    pytest.mark.skipif(shutil.which("gcc") is None and shutil.which("cc") is None,
                       reason="no C compiler"),
    pytest.mark.xdist_group("fmu"),  # one worker builds the session's FMUs once
]

#: the step of every match test: input, value after the step, duration [s]
STEPS = {"igv": ("current", 0.35, 0.05), "pts": ("current", 0.35, 0.05),
         "fcu": ("current", 0.6, 0.02)}
RTOL = 1e-10      # both integrators, so that the match measures the FMU, not the solvers
MATCH = 1e-6      # the relative match on a step


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmu")
    return {name: plant_fmu.write_fmu(name, folder / f"{name}.fmu") for name in STEPS}


def _step(name, plant, fmu_file, start_values=None, fmi_type="ModelExchange", **kw):
    """The step of STEPS[name] at the 20th of 100 intervals, through FMPy and through
    ``plant.simulate``; returns (FMPy result, Python response)."""
    inp, value, duration = STEPS[name]
    u0 = plant.nominal_inputs()[plant.input_index(inp)]
    t = np.linspace(0.0, duration, 101)
    t1 = t[20]
    signal = np.array([(0.0, u0), (t1, u0), (t1, value), (duration, value)],
                      dtype=[("time", float), (f"inputs.{inp}", float)])
    result = fmpy.simulate_fmu(str(fmu_file), stop_time=duration, input=signal,
                               output=[f"outputs.{n}" for n in plant.output_names],
                               output_interval=duration / 100, record_events=False,
                               fmi_type=fmi_type, start_values=start_values or {}, **kw)
    python = plant.simulate(t, inputs={inp: lambda s: u0 if s < t1 else value},
                            breakpoints=[t1], rtol=RTOL, atol=RTOL * 1e-2)
    np.testing.assert_allclose(result["time"], t, rtol=0, atol=1e-12)
    return result, python


def _match_errors(plant, result, python):
    errors = {}
    for k, name in enumerate(plant.output_names):
        reference = np.asarray(python.outputs[k])
        peak = np.max(np.abs(reference))
        errors[name] = float(np.max(np.abs(result[f"outputs.{name}"] - reference)) / peak)
    return errors


@pytest.fixture(scope="session")
def igv_step(fmus):
    plant = plants.load("igv")
    return plant, *_step("igv", plant, fmus["igv"], relative_tolerance=RTOL)


# ------------------------------------------------------------------ model description


@pytest.mark.parametrize("name", sorted(STEPS))
def test_model_description_is_valid_and_complete(fmus, name):
    path = fmus[name]
    assert validate_fmu(str(path)) == []
    md = fmpy.read_model_description(str(path), validate=True, validate_variable_names=True,
                                     validate_model_structure=True)
    plant = plants.load(name)
    assert md.fmiVersion == "2.0" and md.modelExchange and md.coSimulation
    assert md.modelExchange.providesDirectionalDerivative
    assert md.numberOfContinuousStates == plant.nstates
    by_name = {v.name: v for v in md.modelVariables}
    units = {u.name: u for u in md.unitDefinitions}
    for s in plant.states:
        v = by_name[f"states.{s.name}"]
        assert v.unit == s.unit and v.description and v.start is not None
        assert v.initial == ("exact" if s.name in plant.held_states else "approx")
        assert by_name[f"der(states.{s.name})"].derivative is v
    for s in plant.inputs:
        v = by_name[f"inputs.{s.name}"]
        assert v.causality == "input" and v.unit == s.unit
        assert float(v.min) == s.low and float(v.max) == s.high
        assert float(v.start) == s.nominal
    for s in plant.outputs:
        assert by_name[f"outputs.{s.name}"].causality == "output"
    values = plant.parameter_vector
    for pname, value in zip(plant.params.names(), values):
        v = by_name[f"parameters.{pname}"]
        spec = plant.params.spec(pname)
        assert v.causality == "parameter" and v.variability == "tunable"
        assert float(v.start) == value and (v.unit or "") == spec.unit
        assert float(v.min) == spec.low and float(v.max) == spec.high
        assert v.description
    assert len(md.modelVariables) == (2 * plant.nstates + plant.ninputs + plant.noutputs
                                      + values.size + 1)
    # SI base units: a pressure is kg m^-1 s^-2, shown in bar
    pa = units["Pa"]
    assert (pa.baseUnit.kg, pa.baseUnit.m, pa.baseUnit.s) == (1, -1, -2)
    bar = [d for d in pa.displayUnits if d.name == "bar"]
    assert bar and bar[0].factor == pytest.approx(1e-5)


def test_states_start_at_the_python_steady_state(fmus):
    md = fmpy.read_model_description(str(fmus["fcu"]))
    plant = plants.load("fcu")
    starts = [float(v.start) for v in md.modelVariables if v.name.startswith("states.")]
    np.testing.assert_allclose(starts, plant.nominal_state(), rtol=1e-14)


def test_fmu_is_a_zip_with_the_linux64_binary_and_sources(fmus):
    names = zipfile.ZipFile(fmus["igv"]).namelist()
    assert "modelDescription.xml" in names
    assert "binaries/linux64/turboctl_igv.so" in names
    assert {"sources/fmu2.c", "sources/model_casadi.c", "sources/model.h"} <= set(names)


# ------------------------------------------------------------------------ simulation


def test_igv_step_matches_simulate(igv_step):
    plant, result, python = igv_step
    errors = _match_errors(plant, result, python)
    assert max(errors.values()) < MATCH, sorted(errors.items(), key=lambda kv: -kv[1])[:3]
    # the step moved the piston: the match is not of two constants
    y = result["outputs.spool_position"]
    assert np.ptp(y) > 10 * abs(y[0])


def test_pts_step_matches_simulate(fmus):
    plant = plants.load("pts")
    result, python = _step("pts", plant, fmus["pts"], relative_tolerance=RTOL)
    errors = _match_errors(plant, result, python)
    assert max(errors.values()) < MATCH, sorted(errors.items(), key=lambda kv: -kv[1])[:3]


def test_fcu_step_matches_simulate(fmus):
    plant = plants.load("fcu")
    result, python = _step("fcu", plant, fmus["fcu"], relative_tolerance=RTOL)
    errors = _match_errors(plant, result, python)
    assert max(errors.values()) < MATCH, sorted(errors.items(), key=lambda kv: -kv[1])[:3]
    flow = result["outputs.metered_flow"]
    assert flow[-1] > 1.2 * flow[0]


def test_parameter_set_through_the_fmu_changes_the_steady_state_and_the_step(fmus):
    """solenoid_force_gain 10 % up: the FMU's Newton finds Python's new steady state
    (valve, pressures) and the step then matches Python's plant with that parameter."""
    base = plants.load("fcu")
    gain = 1.1 * base.params.solenoid_force_gain
    plant = plants.load("fcu", {"solenoid_force_gain": gain})
    result, python = _step("fcu", plant, fmus["fcu"], relative_tolerance=RTOL,
                           start_values={"parameters.solenoid_force_gain": gain})
    errors = _match_errors(plant, result, python)
    assert max(errors.values()) < MATCH, sorted(errors.items(), key=lambda kv: -kv[1])[:3]
    k = base.output_index("metering_valve_position")
    moved = abs(result["outputs.metering_valve_position"][0] - base.output(
        base.nominal_state())[k])
    assert moved > 1e-3 * abs(base.output(base.nominal_state())[k])


def test_write_fmu_parameters_become_start_values(tmp_path):
    gain = 6.0
    path = plant_fmu.write_fmu("fcu", tmp_path / "fcu.fmu", {"solenoid_force_gain": gain})
    md = fmpy.read_model_description(str(path))
    by_name = {v.name: v for v in md.modelVariables}
    assert float(by_name["parameters.solenoid_force_gain"].start) == gain
    x0 = plants.load("fcu", {"solenoid_force_gain": gain}).nominal_state()
    starts = [float(v.start) for v in md.modelVariables if v.name.startswith("states.")]
    np.testing.assert_allclose(starts, x0, rtol=1e-14)


def test_cosimulation_embedded_rodas3(fmus, igv_step):
    """Co-Simulation: the FMU's own fixed-step RODAS3; at 10 us steps within 1e-5 of
    the CVODES reference on every output, at the default 100 us the piston within 1e-6."""
    plant, _, python = igv_step
    fine, _ = _step("igv", plant, fmus["igv"], fmi_type="CoSimulation",
                    start_values={"solver.step_size": 1e-5})
    assert max(_match_errors(plant, fine, python).values()) < 1e-5
    default, _ = _step("igv", plant, fmus["igv"], fmi_type="CoSimulation")
    assert _match_errors(plant, default, python)["piston_position"] < 1e-6


def test_directional_derivatives_are_the_exact_jacobian(fmus):
    """fmi2GetDirectionalDerivative against the plant's Jacobian evaluated by CasADi in
    Python, at the initial state after a current change."""
    import casadi as ca

    plant = plants.load("igv")
    path = fmus["igv"]
    md = fmpy.read_model_description(str(path))
    unzipped = fmpy.extract(str(path))
    try:
        fmu = FMU2Model(guid=md.guid, unzipDirectory=unzipped,
                        modelIdentifier=md.modelExchange.modelIdentifier, instanceName="d")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        vr = {v.name: v.valueReference for v in md.modelVariables}
        fmu.setReal([vr["inputs.current"]], [0.4])
        x = (c_double * plant.nstates)()
        fmu.getContinuousStates(x, plant.nstates)
        x = np.array(x)
        u = plant.input_vector({"current": 0.4})
        xu = ca.vertcat(plant.x, plant.u)
        jac = ca.Function("j", [plant.x, plant.u, plant.p],
                          [ca.jacobian(ca.vertcat(plant.f, plant.h), xu)])
        reference = np.asarray(jac(x, u, plant.parameter_vector))
        unknown = ([vr[f"der(states.{n})"] for n in plant.state_names]
                   + [vr[f"outputs.{n}"] for n in plant.output_names])
        known = ([vr[f"states.{n}"] for n in plant.state_names]
                 + [vr[f"inputs.{n}"] for n in plant.input_names])
        for j in range(len(known)):
            column = fmu.getDirectionalDerivative(unknown, [known[j]], [1.0])
            np.testing.assert_allclose(column, reference[:, j], rtol=1e-12,
                                       atol=1e-12 * np.max(np.abs(reference[:, j])))
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(unzipped, ignore_errors=True)


def test_out_of_range_parameter_is_refused_by_the_fmu(fmus):
    with pytest.raises(FMICallException, match="fmi2SetReal"):
        fmpy.simulate_fmu(str(fmus["igv"]), stop_time=1e-3, fmi_type="ModelExchange",
                          start_values={"parameters.density": -1.0})


# ------------------------------------------------------------------------- bad input


def test_bad_exports_are_one_clear_error_and_leave_files_alone(tmp_path, monkeypatch):
    keep = tmp_path / "keep.fmu"
    keep.write_bytes(b"a user's file")
    with pytest.raises(UnknownPlantError, match="unknown plant 'igvv'"):
        plant_fmu.write_fmu("igvv", keep)
    with pytest.raises(ParameterError, match="pistn_mass|piston"):
        plant_fmu.write_fmu("igv", keep, {"pistn_mass": 1.0})
    with pytest.raises(ParameterError, match="density"):
        plant_fmu.write_fmu("igv", keep, {"density": -5.0})
    with pytest.raises(ExportError, match=r"ends in \.fmu"):
        plant_fmu.write_fmu("igv", tmp_path / "igv.zip")
    with pytest.raises(ExportError, match="no such folder"):
        plant_fmu.write_fmu("igv", tmp_path / "missing" / "igv.fmu")
    with pytest.raises(ExportError, match="is a folder"):
        (tmp_path / "dir.fmu").mkdir()
        plant_fmu.write_fmu("igv", tmp_path / "dir.fmu")
    with pytest.raises(ExportError, match="is a file, not a folder"):
        plant_fmu.write_fmu("igv", keep / "igv.fmu")
    monkeypatch.setattr(plant_fmu.shutil, "which", lambda name: None)
    with pytest.raises(ExportError, match="no C compiler"):
        plant_fmu.write_fmu("igv", keep)
    monkeypatch.undo()

    def broken(command, what):
        raise ExportError(f"compiling {what} failed (gcc): error: boom")

    monkeypatch.setattr(plant_fmu, "_run", broken)
    monkeypatch.setattr(plant_fmu, "cache_folder", lambda: tmp_path / "empty-cache")
    with pytest.raises(ExportError, match="compiling .* failed"):
        plant_fmu.write_fmu("igv", keep)
    assert keep.read_bytes() == b"a user's file"
    assert sorted(os.listdir(tmp_path)) == ["dir.fmu", "keep.fmu"]  # no temporaries left


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_leaving_the_physical_domain_is_an_error_naming_time_signal_and_bound(fmus, fmi_type):
    """A 150 kN pull on the IGV piston: chamber B falls below vacuum about 50 us later
    (Python: SimulationError at 5.2e-5 s after the step); the FMU stops there too."""
    messages = []

    def logger(component, instance, status, category, message):
        messages.append(message.decode())

    signal = np.array([(0.0, 0.0), (1e-3, 0.0), (1e-3, -1.5e5), (5e-3, -1.5e5)],
                      dtype=[("time", float), ("inputs.load_force", float)])
    with pytest.raises(FMICallException):
        fmpy.simulate_fmu(str(fmus["igv"]), stop_time=5e-3, input=signal, fmi_type=fmi_type,
                          output_interval=1e-4, logger=logger)
    text = " ".join(messages)
    assert "left its physical domain" in text and "pressure_b >= -101325 Pa" in text
    when = float(text.split("at t = ")[1].split(" s")[0])
    assert 1e-3 < when < 1e-3 + 2e-4


def test_initialization_far_from_the_exported_point_matches_trim(fmus):
    """The FCU with its pump stopped: Newton from the exported steady state fails, the
    FMU's continuation from the exported operating point reaches the steady state that
    linearize.trim (Python, its own continuation) finds."""
    from linearize import trim

    plant = plants.load("fcu")
    result = fmpy.simulate_fmu(str(fmus["fcu"]), stop_time=1e-4, fmi_type="ModelExchange",
                               start_values={"inputs.pump_speed": 0.0},
                               output=[f"states.{n}" for n in plant.state_names])
    x = np.array([result[0][f"states.{n}"] for n in plant.state_names])
    op = trim(plant, fix={"pump_speed": 0.0})
    np.testing.assert_allclose(x / plant.state_scales(), op.states / plant.state_scales(),
                               rtol=0, atol=1e-7)


def test_a_held_state_set_before_initialization_is_kept(fmus):
    """The EHSA piston (held for the nominal state) starts where it is set, the other
    states steady there by Python's right-hand side."""
    plant = plants.load("igv")
    names = [f"states.{n}" for n in plant.state_names]
    moved = fmpy.simulate_fmu(str(fmus["igv"]), stop_time=1e-4, fmi_type="ModelExchange",
                              start_values={"states.piston_position": 0.02}, output=names)
    x = np.array([moved[0][n] for n in names])
    held = plant.state_index("piston_position")
    assert x[held] == 0.02
    residual = plant.rhs(x) / plant.state_scales()
    assert np.max(np.abs(np.delete(residual, held))) < 1e-9


def test_the_sources_in_the_fmu_rebuild_it(fmus, tmp_path):
    import ctypes
    import subprocess

    with zipfile.ZipFile(fmus["igv"]) as z:
        z.extractall(tmp_path)
    src = tmp_path / "sources"
    library = tmp_path / "rebuilt.so"
    subprocess.run([shutil.which("gcc") or shutil.which("cc"), "-O1", "-shared", "-fPIC",
                    "-o", str(library), str(src / "fmu2.c"), str(src / "model_casadi.c"),
                    "-lm"], check=True, capture_output=True)
    lib = ctypes.CDLL(str(library))
    lib.fmi2GetVersion.restype = ctypes.c_char_p
    assert lib.fmi2GetVersion() == b"2.0"


# ------------------------------------------------------------------------------------------
# FMU state save and restore (fmi2GetFMUstate / SetFMUstate / FreeFMUstate, serialized):
# the reference is the FMU's own first run from the saved state, which the restored run
# must repeat bit for bit (the FMU's future depends on nothing the state leaves out).


def _open(path, kind, name="s", messages=None):
    """An instance of the FMU, initialized, with a logger of its own that collects the
    messages (FMPy's default callbacks go through a process-wide logger proxy that an
    earlier ``simulate_fmu(logger=...)`` may have left pointing at a freed callback)."""
    from fmpy import calloc, free
    from fmpy.fmi2 import (
        FMU2Slave,
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )

    def logger(component, instance, status, category, message):
        if messages is not None:
            messages.append(message.decode())

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    md = fmpy.read_model_description(str(path))
    unzipped = fmpy.extract(str(path))
    cls, what = (FMU2Slave, md.coSimulation) if kind == "cs" else (FMU2Model,
                                                                   md.modelExchange)
    fmu = cls(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=what.modelIdentifier,
              instanceName=name)
    fmu.instantiate(callbacks=callbacks)
    fmu.keep_alive = (callbacks, logger)  # the C side holds pointers to both
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return md, fmu, unzipped


def _run_cs(fmu, vr, t0, steps=40, h=2e-4):
    """A current step then ``steps`` communication steps: the piston position and
    chamber pressure after each."""
    fmu.setReal([vr["inputs.current"]], [0.36])
    out = []
    for k in range(steps):
        fmu.doStep(currentCommunicationPoint=t0 + k * h, communicationStepSize=h)
        out.append(fmu.getReal([vr["outputs.piston_position"], vr["states.pressure_a"]]))
    return np.array(out)


def test_model_description_declares_the_fmu_state(fmus):
    md = fmpy.read_model_description(str(fmus["igv"]))
    for el in (md.modelExchange, md.coSimulation):
        assert el.canGetAndSetFMUstate and el.canSerializeFMUstate


def test_cosimulation_state_saved_and_restored_repeats_the_run(fmus):
    messages = []
    md, fmu, unzipped = _open(fmus["igv"], "cs", messages=messages)
    try:
        vr = {v.name: v.valueReference for v in md.modelVariables}
        h = 2e-4
        for k in range(10):  # move away from the initial steady state first
            fmu.setReal([vr["inputs.current"]], [0.32])
            fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        t0 = 10 * h
        state = fmu.getFMUstate()
        blob = fmu.serializeFMUstate(state)
        first = _run_cs(fmu, vr, t0)
        assert np.ptp(first[:, 0]) > 0  # the run moves the piston
        fmu.setFMUstate(state)
        again = _run_cs(fmu, vr, t0)
        np.testing.assert_array_equal(again, first)
        # the input set before the save is restored too (0.32, not the run's 0.36)
        fmu.setFMUstate(state)
        assert fmu.getReal([vr["inputs.current"]]) == [0.32]
        # serialized, de-serialized into a new state: the same run again
        restored = fmu.deSerializeFMUstate(blob)
        fmu.setFMUstate(restored)
        np.testing.assert_array_equal(_run_cs(fmu, vr, t0), first)
        fmu.freeFMUstate(restored)
        fmu.freeFMUstate(state)
        with pytest.raises(FMICallException, match="fmi2DeSerializeFMUstate"):
            fmu.deSerializeFMUstate(blob[:-1])
        assert "not a serialized state of this FMU" in messages[-1]
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(unzipped, ignore_errors=True)


def test_model_exchange_state_restores_states_inputs_and_derivatives(fmus):
    md, fmu, unzipped = _open(fmus["igv"], "me")
    try:
        vr = {v.name: v.valueReference for v in md.modelVariables}
        plant = plants.load("igv")
        nx = plant.nstates
        fmu.enterContinuousTimeMode()
        buf = (c_double * nx)()
        fmu.getContinuousStates(buf, nx)
        x0 = np.array(buf)
        fmu.setTime(0.001)
        state = fmu.getFMUstate()
        der0 = (c_double * nx)()
        fmu.getDerivatives(der0, nx)
        # change everything the state holds
        moved = x0 * (1.0 + 1e-3)
        fmu.setContinuousStates((c_double * nx)(*moved), nx)
        fmu.setReal([vr["inputs.current"]], [0.5])
        fmu.setTime(0.002)
        fmu.setFMUstate(state)
        back = (c_double * nx)()
        fmu.getContinuousStates(back, nx)
        np.testing.assert_array_equal(np.array(back), x0)
        der = (c_double * nx)()
        fmu.getDerivatives(der, nx)
        np.testing.assert_array_equal(np.array(der), np.array(der0))
        assert fmu.getReal([vr["inputs.current"]]) == [float(md.modelVariables[
            vr["inputs.current"]].start)]
        fmu.freeFMUstate(state)
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(unzipped, ignore_errors=True)
