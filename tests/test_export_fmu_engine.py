"""The engine's and the turboshaft's FMUs (plants.fmu.write_fmu), through FMPy, in CI.

Their CasADi-generated C is 3.8 MB (engine) and 4.2 MB (turboshaft) of straight-line
code, which gcc -O2 (the export's default) compiles in minutes; these tests build the
FMUs with ``optimization="-O0"`` (the same generated C, the same FMI wrapper at -O2,
only the CasADi part's optimization level differs): about 6 s (engine) and 8 s
(turboshaft) of gcc CPU from an empty cache, see docs/export.md. What they check is
what tests/test_export_fmu.py checks on the small plants: FMPy's model-description
validation, a step simulated by FMPy's Model Exchange CVODE matching ``plant.simulate``
to 1e-6, and a parameter set through the FMU changing the initial steady state and the
step as in Python. The reference ``plant.simulate`` runs on the interpreted CasADi graph
(``TURBOCTL_COMPILE=0``: CVODES through CasADi's Python interface, no C at all, and no
second compilation of the same graph for the simulation's fast path).

Match error: the largest ``|y_fmu - y_python|`` over the run, divided by the larger of
the output's largest ``|y_python|`` and a hundredth of its declared scale
(``plant.signal(name).scale``), over every output. The floor matters only for the
turboshaft's outputs that stay near zero while its vane loops hold the vanes during the
fuel step (the EHSAs' load pressures, 324 Pa peak on a 10 bar scale; spool and LVDT-core
positions, 6e-10 m on 0.1 mm): relative to their own tiny peaks the two integrators
differ there by up to 1e-4 at rtol 1e-10 and 4e-6 at 1e-11 (falling tenfold a decade of
rtol: FMPy's CVODE, absolute tolerance ``rtol * nominal`` and a finite-difference
Jacobian, not the FMU's equations; 1e-12 exceeds FMPy's CVODE step limit). Every other
output's error is relative to its own peak.
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy.validation import validate_fmu  # noqa: E402

import plants  # noqa: E402
from plants import fmu as plant_fmu  # noqa: E402

pytestmark = [
    pytest.mark.skipif(shutil.which("gcc") is None and shutil.which("cc") is None,
                       reason="no C compiler"),
    # its own group: the FMUs here share nothing with tests/test_export_fmu.py's
    pytest.mark.xdist_group("fmu_big"),
]

#: the optimization level of the CasADi C in these tests (the export's default is -O2)
TEST_OPTIMIZATION = "-O0"
#: plant -> (input stepped, value after the step, duration [s], rtol of both integrators)
STEPS = {"engine": ("fuel_flow", 0.09, 0.5, 1e-10),
         "turboshaft": ("fuel_current", 0.7, 0.2, 1e-11)}
MATCH = 1e-6       # the relative match on a step
SCALE_FLOOR = 1e-2  # see the module docstring


@pytest.fixture(scope="session")
def big_fmus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmu_big")
    return {name: plant_fmu.write_fmu(name, folder / f"{name}.fmu",
                                      optimization=TEST_OPTIMIZATION)
            for name in STEPS}


@pytest.fixture(scope="session")
def engine():
    return plants.load("engine")


def _step(name, plant, fmu_file, start_values=None):
    """The step of STEPS[name] at the 20th of 100 intervals through FMPy (Model
    Exchange) and through ``plant.simulate``: (FMPy result, Python response)."""
    inp, value, duration, rtol = STEPS[name]
    u0 = plant.nominal_inputs()[plant.input_index(inp)]
    t = np.linspace(0.0, duration, 101)
    t1 = t[20]
    signal = np.array([(0.0, u0), (t1, u0), (t1, value), (duration, value)],
                      dtype=[("time", float), (f"inputs.{inp}", float)])
    result = fmpy.simulate_fmu(str(fmu_file), stop_time=duration, input=signal,
                               output=[f"outputs.{n}" for n in plant.output_names],
                               output_interval=duration / 100, record_events=False,
                               fmi_type="ModelExchange", relative_tolerance=rtol,
                               start_values=start_values or {})
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("TURBOCTL_COMPILE", "0")  # the interpreted graph (module docstring)
        python = plant.simulate(t, inputs={inp: lambda s: u0 if s < t1 else value},
                                breakpoints=[t1], rtol=rtol, atol=rtol * 1e-2)
    np.testing.assert_allclose(result["time"], t, rtol=0, atol=1e-12)
    return result, python


def _match_errors(plant, result, python):
    errors = {}
    for k, name in enumerate(plant.output_names):
        reference = np.asarray(python.outputs[k])
        scale = plant.signal(name).scale or 0.0
        peak = max(float(np.max(np.abs(reference))), SCALE_FLOOR * scale)
        diff = float(np.max(np.abs(result[f"outputs.{name}"] - reference)))
        errors[name] = diff / peak if peak > 0 else diff
    return errors


def _worst(errors, n=3):
    return sorted(errors.items(), key=lambda kv: -kv[1])[:n]


@pytest.mark.parametrize("name", sorted(STEPS))
def test_model_description_is_valid(big_fmus, name):
    path = str(big_fmus[name])
    # the schema, the variable names and the model structure (its own rules)
    assert validate_fmu(path) == []
    md = fmpy.read_model_description(path, validate=True, validate_model_structure=True)
    plant = plants.load(name)
    assert md.numberOfContinuousStates == plant.nstates
    assert len(md.modelVariables) == (2 * plant.nstates + plant.ninputs + plant.noutputs
                                      + plant.parameter_vector.size + 1)
    assert md.modelExchange.providesDirectionalDerivative
    # the optimization level is stated in the file
    assert f"gcc {TEST_OPTIMIZATION}" in md.generationTool


def test_engine_fuel_step_matches_simulate(big_fmus, engine):
    result, python = _step("engine", engine, big_fmus["engine"])
    errors = _match_errors(engine, result, python)
    assert max(errors.values()) < MATCH, _worst(errors)
    speed = result["outputs.hp_speed"]
    assert speed[-1] - speed[0] > 1e-3 * speed[0]  # the step moved the engine


def test_engine_parameter_through_the_fmu_moves_the_steady_state_and_the_step(big_fmus,
                                                                              engine):
    """Combustion efficiency 0.98 -> 0.97 through the FMU: its Newton finds Python's new
    steady state, and the step matches Python's plant with that efficiency."""
    changed = plants.load("engine", {"combustion_efficiency": 0.97})
    result, python = _step("engine", changed, big_fmus["engine"],
                           {"parameters.combustion_efficiency": 0.97})
    errors = _match_errors(changed, result, python)
    assert max(errors.values()) < MATCH, _worst(errors)
    k = engine.output_index("tit")
    before = engine.output(engine.nominal_state())[k]
    after = changed.output(changed.nominal_state())[k]
    assert abs(after - before) > 1e-3 * before  # the parameter matters ...
    assert result["outputs.tit"][0] == pytest.approx(after, rel=1e-8)  # ... as in Python


def test_turboshaft_fuel_current_step_matches_simulate(big_fmus):
    plant = plants.load("turboshaft")
    result, python = _step("turboshaft", plant, big_fmus["turboshaft"])
    errors = _match_errors(plant, result, python)
    assert max(errors.values()) < MATCH, _worst(errors)
    speed = result["outputs.engine_hp_speed"]
    assert speed[-1] - speed[0] > 1e-4 * speed[0]  # the step moved the engine


# ------------------------------------------------------------------- the CLI option


def test_cli_opt_level_is_the_casadi_part_s_level_and_only_for_fmus(tmp_path, capsys):
    from turboctl.cli import main

    fmu = tmp_path / "igv.fmu"
    assert main(["export", "--plant", "igv", "--fmu", str(fmu), "--opt-level", "0"]) == 0
    assert "gcc -O0" in fmpy.read_model_description(str(fmu)).generationTool
    capsys.readouterr()
    assert main(["export", "--loop", "igv", "--out", str(tmp_path / "c"),
                 "--opt-level", "0"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--opt-level" in err
    assert not (tmp_path / "c").exists()
    with pytest.raises(plant_fmu.ExportError, match="optimization '-O3'"):
        plant_fmu.write_fmu("igv", tmp_path / "x.fmu", optimization="-O3")
