"""The engine across its envelope: the one-way driven load (constant torque and the
vehicle drivetrain characteristic), ground idle and the operating line trimmed by the
built-in continuation, lean flameout and the overspeed flags, and their CLI forms
(``NAME=70 %``, ``--initial FILE``). docs/plants/engine.md: Load, Idle, Flameout."""

import json
import math

import numpy as np
import pytest

import plants
from linearize import ground_idle, nominal_operating_point, trim
from plants.engine.combustor import burning_fraction
from plants.engine.load import drivetrain_torque, one_way_factor
from turboctl.cli import main

RPM = math.pi / 30.0
RATED_POWER = 1118.5e3
PT_RATED = 22500 * RPM


@pytest.fixture(scope="module")
def engine():
    return plants.load("engine")


@pytest.fixture(scope="module")
def design(engine):
    return nominal_operating_point(engine)


@pytest.fixture(scope="module")
def vehicle(engine):
    """The design fuel flow driving the drivetrain at full demand, no constant torque."""
    return trim(engine, fix={"load_torque": 0.0, "load_demand": 1.0})


def outputs(engine, r):
    return {name: np.asarray(r.outputs[k]) for k, name in enumerate(engine.output_names)}


# ------------------------------------------------------------------------ load
def test_the_drivetrain_absorbs_rated_power_at_rated_output_speed(vehicle):
    # c of plants/data/engine.toml is derived so; the trim is the check of that derivation
    assert vehicle.output("shaft_power") == pytest.approx(RATED_POWER, rel=1e-4)
    assert vehicle.output("output_speed") == pytest.approx(3000 * RPM, rel=1e-4)


def test_the_load_torque_is_the_quadratic_characteristic(engine, design):
    prm = engine.params
    a, b, c = (prm.drivetrain_torque_constant, prm.drivetrain_torque_linear,
               prm.drivetrain_torque_quadratic)
    assert a == pytest.approx(107.0) and b == 0.0
    for fraction in (0.3, 0.7, 1.0):
        x = design.states.copy()
        x[engine.state_index("pt_speed")] = fraction * PT_RATED
        u = engine.input_vector({"load_torque": 500.0, "load_demand": 0.8}, base=design.inputs)
        y = engine.output(x, u)
        w = y[engine.output_index("output_speed")]
        torque = y[engine.output_index("shaft_power")] / w
        assert torque == pytest.approx(500.0 + 0.8 * (a + b * w + c * w * w), rel=1e-9)
        assert drivetrain_torque(w, a, b, c) == pytest.approx(a + c * w * w)


def test_random_states_with_the_drivetrain_load_stay_finite(engine, design):
    rng = np.random.default_rng(13)
    k = engine.input_index("load_demand")
    for _ in range(100):
        x = design.states * rng.uniform(-0.5, 3.0, engine.nstates)
        u = design.inputs.copy()
        u[k] = rng.uniform(0.0, 1.2)
        u[engine.input_index("fuel_flow")] *= rng.uniform(0.0, 3.0)
        assert np.all(np.isfinite(engine.rhs(x, u)))
        assert np.all(np.isfinite(engine.output(x, u)))


def test_the_load_fades_at_standstill_and_never_drives(engine, design):
    assert float(one_way_factor(0.0, 3.0)) == 0.0
    assert float(one_way_factor(314.0, 3.0)) == 1.0
    # below standstill the factor turns negative: the torque opposes any motion
    assert float(one_way_factor(-1.0, 3.0)) < 0.0
    # so the load absorbs power at any shaft speed, never delivers it
    u = engine.input_vector({"load_demand": 1.0}, base=design.inputs)
    for w in (-50.0, -1.0, 0.0, 1.0, 50.0):
        x = design.states.copy()
        x[engine.state_index("pt_speed")] = w
        assert engine.output(x, u)[engine.output_index("shaft_power")] >= 0.0


def test_a_load_dump_overspeeds_the_power_turbine(engine, design):
    t = np.linspace(0.0, 3.0, 151)
    r = engine.simulate(t, {"load_torque": lambda s: design.input("load_torque") * (s < 0.5)},
                        x0=design, breakpoints=[0.5])
    y = outputs(engine, r)
    assert y["pt_overspeed"][0] < 1e-6
    assert y["pt_overspeed"].max() > 0.99  # no protection yet
    assert y["pt_overspeed_margin"].min() < 0.0


def test_a_drivetrain_dump_and_step(engine, vehicle):
    t = np.linspace(0.0, 3.0, 151)
    r = engine.simulate(t, {"load_demand": lambda s: 1.0 * (s < 0.5)}, x0=vehicle,
                        breakpoints=[0.5])
    assert outputs(engine, r)["pt_overspeed"].max() > 0.99
    # a step to 1.2: the PT slows to the speed where the steeper load balances it
    t = np.linspace(0.0, 20.0, 101)
    r = engine.simulate(t, {"load_demand": 1.2}, x0=vehicle)
    w = outputs(engine, r)["pt_speed"]
    assert w[-1] < 0.97 * PT_RATED
    assert abs(w[-1] - w[-2]) < 1e-3 * PT_RATED  # settled


@pytest.mark.parametrize("load", ["constant", "vehicle"])
def test_a_fuel_cut_runs_down_physically(engine, design, vehicle, load):
    start = design if load == "constant" else vehicle
    t = np.linspace(0.0, 8.0, 161)
    r = engine.simulate(t, {"fuel_flow": lambda s: start.input("fuel_flow") * (s < 0.5)},
                        x0=start, breakpoints=[0.5])  # no SimulationError
    y = outputs(engine, r)
    after = t > 0.6
    assert np.all(y["flameout"][after] > 0.99)
    assert y["flameout"][0] < 1e-9
    for name in ("tit", "T1", "Tx", "T2", "T3", "T5", "T6", "T8", "T9"):
        assert y[name].min() > 150.0, name
    for name in ("p1", "px", "p2", "p3", "p4", "p5", "p6", "p8"):
        assert y[name].min() > 0.9e5, name
    # no heat: the combustion loss is the whole fuel heat (none here), the spools run down
    assert y["hp_speed"][-1] < 0.3 * y["hp_speed"][0]
    assert y["lp_speed"][-1] < 0.3 * y["lp_speed"][0]
    assert np.all(np.diff(y["pt_speed"]) <= 1e-9 * PT_RATED)
    assert y["pt_speed"].min() >= 0.0  # the one-way load never turns it backwards
    if load == "constant":
        assert y["pt_speed"][-1] < 0.01 * PT_RATED  # to a standstill


# ------------------------------------------------------------------- flameout
def test_the_flame_goes_out_below_the_lean_limit(engine, design):
    prm = engine.params
    far_lean, band = prm.flameout_fuel_air_ratio, prm.flameout_band
    assert float(burning_fraction(far_lean, 1.0, far_lean, band)) == pytest.approx(0.5)
    assert float(burning_fraction(far_lean - 5 * band, 1.0, far_lean, band)) < 1e-4
    assert design.output("flameout") < 1e-9
    air = design.output("air_flow")
    u = engine.input_vector({"fuel_flow": 0.7 * far_lean * air}, base=design.inputs)
    y = engine.output(design.states, u)
    assert y[engine.output_index("flameout")] > 0.99
    heat = y[engine.output_index("heat_added")]
    assert y[engine.output_index("combustion_loss")] == pytest.approx(heat, rel=1e-3)


def test_overspeed_flags_at_their_limits(engine, design):
    for state, flag, limit in (("hp_speed", "hp_overspeed", 1.05),
                               ("pt_speed", "pt_overspeed", 1.10)):
        for over, expected in ((limit + 0.01, 1.0), (limit - 0.01, 0.0)):
            x = design.states.copy()
            x[engine.state_index(state)] = over * design.state(state)
            y = engine.output(x, design.inputs)
            assert y[engine.output_index(flag)] == pytest.approx(expected, abs=1e-3)


# --------------------------------------------------------- idle, operating line
@pytest.fixture(scope="module")
def idle(engine):
    return ground_idle(engine)


def test_ground_idle(engine, idle):
    assert idle.output("hp_speed") == pytest.approx(0.62 * 44500 * RPM, rel=1e-9)
    assert idle.output("pt_speed") == pytest.approx(0.5 * PT_RATED, rel=1e-9)
    # public: about 10 US gal/h at idle (38 L/h, ~30 kg/h of JP-8); not calibrated to it
    assert 25.0 < idle.input("fuel_flow") * 3600 < 40.0
    assert idle.output("fuel_air_ratio") > 1.3 * engine.params.flameout_fuel_air_ratio
    assert idle.output("flameout") < 1e-6
    assert 0.0 < idle.output("shaft_power") < 0.05 * RATED_POWER


# HP speed along the operating line from the studies' own 2.5 % hand continuation
# (docs/plants/engine.md, operating line): an independent route to the same points.
# The reference is the model itself (validation.engine_studies.operating_line), recomputed
# after the variable-c_p recalibration (issue 13): the test checks that trim's built-in
# continuation lands on the same points as the hand continuation.
HP_ALONG_THE_LINE = {0.1: 35396, 0.3: 38496, 0.5: 40621, 0.7: 42331, 0.9: 43815}


@pytest.mark.parametrize("fraction", sorted(HP_ALONG_THE_LINE))
def test_the_operating_line_trims_from_the_design_point(engine, fraction):
    op = trim(engine, fix={"pt_speed": PT_RATED, "shaft_power": fraction * RATED_POWER},
              free=["fuel_flow", "load_torque"])
    assert op.output("shaft_power") == pytest.approx(fraction * RATED_POWER, rel=1e-6)
    assert op.output("hp_speed") / RPM == pytest.approx(HP_ALONG_THE_LINE[fraction], abs=2.0)


def test_from_idle_to_maximum_and_back(engine, idle, design):
    top = trim(engine, fix={"pt_speed": PT_RATED, "shaft_power": RATED_POWER},
               free=["fuel_flow", "load_torque"], initial=idle)
    assert top.input("fuel_flow") == pytest.approx(design.input("fuel_flow"), rel=1e-6)
    back = ground_idle(engine, initial=top)
    assert back.input("fuel_flow") == pytest.approx(idle.input("fuel_flow"), rel=1e-6)


def test_the_vehicle_operating_line(engine):
    op = trim(engine, fix={"pt_speed": PT_RATED, "shaft_power": 0.3 * RATED_POWER,
                           "load_torque": 0.0}, free=["fuel_flow", "load_demand"])
    assert op.output("shaft_power") == pytest.approx(0.3 * RATED_POWER, rel=1e-6)
    assert 0.25 < op.input("load_demand") < 0.35


# ------------------------------------------------------------------------ CLI
def run(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_percent_of_rated_and_initial_file(tmp_path, capsys):
    code, out, _ = run(["trim", "--plant", "engine", "--fix", "pt_speed=100 %", "--fix",
                        "shaft_power=40 %", "--free", "fuel_flow", "--free", "load_torque",
                        "--json"], capsys)
    assert code == 0
    point = json.loads(out)
    assert point["outputs"]["shaft_power"] == pytest.approx(0.4 * RATED_POWER, rel=1e-6)
    path = tmp_path / "op40.json"
    path.write_text(out)
    code, out, _ = run(["trim", "--plant", "engine", "--fix", "pt_speed=22500 rpm", "--fix",
                        "shaft_power=45 %", "--free", "fuel_flow", "--free", "load_torque",
                        "--initial", str(path), "--json"], capsys)
    assert code == 0
    assert json.loads(out)["outputs"]["shaft_power"] == pytest.approx(0.45 * RATED_POWER,
                                                                      rel=1e-6)
    code, out, _ = run(["linearize", "--plant", "engine", "--at", "pt_speed=100 %", "--at",
                        "shaft_power=40 %", "--free", "fuel_flow", "--free", "load_torque",
                        "--initial", str(path)], capsys)
    assert code == 0 and "21 states" in out


def test_design_starts_the_engine_trim_from_an_initial_point(tmp_path, capsys):
    code, out, _ = run(["trim", "--plant", "engine", "--fix", "hp_speed=62 %", "--fix",
                        "pt_speed=50 %", "--free", "fuel_flow", "--free", "load_torque",
                        "--json"], capsys)
    assert code == 0
    idle = tmp_path / "idle.json"
    idle.write_text(out)
    argv = ["design", "--loop", "governor", "--at", "fuel_fraction=0.5"]
    code, plain, _ = run(argv, capsys)
    code_i, started, _ = run(argv + ["--initial", str(idle)], capsys)
    assert code == code_i == 0
    # the same operating point, reached from idle instead of the design point
    line = next(k for k in plain.splitlines() if k.startswith("operating point"))
    assert line in started.splitlines()


@pytest.mark.parametrize("argv, culprit", [
    (["trim", "--plant", "igv", "--fix", "current=50 %"], "declares no rated value"),
    (["trim", "--plant", "igv", "--initial", "ENGINE"], "plant 'engine', not 'igv'"),
    (["trim", "--plant", "engine", "--initial", "MISSING"], "cannot read"),
    (["design", "--loop", "igv", "--initial", "ENGINE"], "does not trim the engine"),
    (["design", "--loop", "governor", "--initial", "ENGINE"], "does not trim the engine"),
])
def test_bad_percent_and_initial_are_refused(tmp_path, capsys, argv, culprit):
    engine_file = tmp_path / "engine.json"
    engine_file.write_text(json.dumps({"plant": "engine", "states": {}, "inputs": {}}))
    argv = [str(engine_file) if a == "ENGINE" else
            str(tmp_path / "missing.json") if a == "MISSING" else a for a in argv]
    code, out, err = run(argv, capsys)
    assert code == 2
    assert culprit in err and len(err.strip().splitlines()) == 1


# ------------------------------------------- the continuation on another plant
def test_a_stopped_pump_trims_to_the_fcu_at_rest():
    """Before the damped continuation this trim failed (its cause named); it now finds
    the FCU at rest: no pump flow, no delivery (tests/test_hostile_errors.py keeps the
    refusal for a delivery asked of a stopped pump)."""
    fcu = plants.load("fcu")
    op = trim(fcu, fix={"pump_speed": 0.0})
    assert abs(op.output("delivered_mass_flow")) < 1e-5
    assert abs(op.output("pump_flow")) < 1e-9
