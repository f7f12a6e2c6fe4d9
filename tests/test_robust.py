"""Robustness: uncertainty files, Monte Carlo of the shipped loops, yield, worst case.

Sample counts are small (the statistics are checked on the machinery, the documented
yields come from bench/bench_robust.py); the evaluations are the real ones."""

import json
import math

import numpy as np
import pytest

import plants
from linearize.executor import run_samples
from plants.errors import ParameterError
from plants.uncertainty import (
    OperatingVariable,
    effective_bulk_modulus,
    load_uncertainty,
    sample_unit,
    walther_viscosity_ratio,
)
from validation.robust import (
    SampleTask,
    clopper_pearson,
    evaluate_sample,
    robust_context,
    robust_run,
)

IGV_OPERATING = {"supply_pressure": OperatingVariable("supply_pressure", "Pa", "bar", 0.0,
                                                      40e5, 37e5),
                 "stroke_fraction": OperatingVariable("stroke_fraction", "", "", 0.0, 1.0, 0.5)}


@pytest.fixture(scope="module")
def igv():
    return plants.load("igv")


def _write(tmp_path, text):
    path = tmp_path / "u.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("text, message", [
    ("[paramters]\n", "unknown table 'paramters' (did you mean 'parameters'?)"),
    ('[parameters]\npiston_mas = { distribution = "uniform", low = "2 kg", high = "3 kg" }\n',
     "unknown parameter 'piston_mas' (did you mean 'piston_mass'?)"),
    ('[parameters]\npiston_mass = { distribution = "uniform", low = "2 m", high = "3 m" }\n',
     "piston_mass: low"),
    ('[parameters]\npiston_mass = { distribution = "gaussian", sigma = "1 kg" }\n',
     "distribution 'gaussian' is not one of normal, uniform, tolerance"),
    ('[parameters]\npiston_mass = { distribution = "normal", sigma = "0.1 kg", sigmma = 1 }\n',
     "unknown key 'sigmma' (did you mean 'sigma'?)"),
    ('[parameters]\npiston_mass = { distribution = "uniform", low = "4 kg", high = "5 kg" }\n',
     "nominal 3 kg lies outside"),
    ('[parameters]\npiston_mass = { distribution = "normal", sigma = "1 kg", '
     'range = ["1 kg", "3000 kg"] }\n', "declared range (0, 1000] kg"),
    ('[parameters]\npiston_mass = { distribution = "tolerance", tolerance = "nan kg" }\n',
     "piston_mass: tolerance"),
    ('[drivers]\nt = { kind = "oil_temp", distribution = "uniform", low = 0, high = 1 }\n',
     "kind 'oil_temp' is not one of"),
    ('[operating]\nsupply_presure = { distribution = "uniform", low = "15 bar", '
     'high = "37 bar" }\n', "did you mean 'supply_pressure'?"),
    ('[operating]\nsupply_pressure = { distribution = "uniform", low = "15 bar", '
     'high = "370 bar" }\n', "declared range"),
])
def test_uncertainty_file_errors_name_the_culprit(tmp_path, igv, text, message):
    with pytest.raises(ParameterError) as err:
        load_uncertainty(igv, _write(tmp_path, text), operating=IGV_OPERATING)
    assert message in str(err.value)
    assert "u.toml" in str(err.value)


def test_shipped_files_load_and_the_nominal_sample_is_the_shipped_plant(igv):
    for name in ("igv", "pts", "fcu", "engine"):
        plant = igv if name == "igv" else plants.load(name)
        u = load_uncertainty(plant, operating=IGV_OPERATING if name in ("igv", "pts") else
                             {"pump_speed": OperatingVariable("pump_speed", "rad/s", "rpm",
                                                              0.0, 932.0, 466.0),
                              "valve_fraction": OperatingVariable("valve_fraction", "", "",
                                                                  0.0, 1.0, 0.39),
                              "fuel_fraction": OperatingVariable("fuel_fraction", "", "",
                                                                 0.1, 1.2, 1.0)})
        assert all(e.provenance in ("seed", "public", "assumed") and e.source
                   for e in u.entries), name
        overrides, _ = u.realize(u.nominal(), plant.params)
        for key, value in overrides.items():  # drivers at nominal leave the shipped values
            assert value == pytest.approx(getattr(plant.params, key), rel=1e-12), (name, key)
        lo, hi = u.box()
        for i in range(20):
            x = u.sample(3, i)
            assert np.all(x >= lo) and np.all(x <= hi)


def test_distributions_truncated_and_seeded_by_index(tmp_path, igv):
    u = load_uncertainty(igv, _write(tmp_path, (
        '[parameters]\n'
        'piston_mass = { distribution = "normal", sigma = "0.5 kg", range = ["2.5 kg", "4 kg"] }\n'
        'discharge_coefficient = { distribution = "tolerance", relative_tolerance = 0.1 }\n')))
    x = np.array([u.sample(7, i) for i in range(2000)])
    assert x[:, 0].min() >= 2.5 and x[:, 0].max() <= 4.0
    assert x[:, 1].min() >= 0.585 and x[:, 1].max() <= 0.715
    # a tolerance is a Cp = 1 process: sigma = t / 3 (truncated at 3 sigma: 0.986 sigma)
    assert np.std(x[:, 1]) == pytest.approx(0.065 / 3 * 0.986, rel=0.06)
    # sample i depends only on (seed, i): the same alone or in any order
    assert np.array_equal(u.sample(7, 1234), u.from_unit(sample_unit(7, 1234, 2)))
    assert not np.array_equal(u.sample(7, 1), u.sample(8, 1))


def test_driver_laws_against_published_values():
    # ISO VG 32 (32 cSt at 40 C, 5.4 at 100 C): about 100 cSt at 20 C... ASTM D341 chart
    # reading for VI 100 oils: 20 C about 3x the 40 C viscosity
    ratio = walther_viscosity_ratio(293.15, 313.15, 313.15, 32e-6, 373.15, 5.4e-6)
    assert 2.5 < ratio < 3.2
    assert walther_viscosity_ratio(373.15, 313.15, 313.15, 32e-6, 373.15, 5.4e-6) == \
        pytest.approx(5.4 / 32, rel=1e-9)
    # 1 % free air at 20 bar takes 1.6 GPa oil to about a fifth (Merritt's example shape)
    k = effective_bulk_modulus(1.6e9, 0.01, 20e5, 1.4)
    assert k == pytest.approx(1 / (0.99 / 1.6e9 + 0.01 / 2.8e6), rel=1e-12)
    assert k < 0.3e9


def test_clopper_pearson_interval():
    lo, hi = clopper_pearson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(1 - 0.025 ** 0.1, rel=1e-9)
    lo, hi = clopper_pearson(10, 10)
    assert hi == 1.0 and lo == pytest.approx(0.025 ** 0.1, rel=1e-9)
    lo, hi = clopper_pearson(50, 100)
    assert lo == pytest.approx(0.3983, abs=1e-3) and hi == pytest.approx(0.6017, abs=1e-3)


@pytest.fixture(scope="module")
def igv_run():
    """8 IGV samples with the nonlinear step, the shipped schedule, seed 0."""
    ctx = robust_context("igv", seed=0, step_duration=0.2)
    return ctx, robust_run(ctx, 8, jobs=1, worst_budget=20)


def test_shipped_igv_yield_and_worst_case(igv_run):
    ctx, result = igv_run
    # as documented (docs/robustness.md): the shipped IGV schedule meets its spec on
    # every sample of the shipped uncertainty
    assert result.yields["overall"]["yield"] == 1.0 and result.passed
    assert result.yields["overall"]["interval"][0] == pytest.approx(0.025 ** (1 / 8))
    assert {"nonlinear_overshoot", "phase_margin_deg", "gain_margin_db"} <= set(result.yields)
    wc = result.worst_case
    mc_min = min(o.result["metrics"]["disk_margin"] for o in result.outcomes)
    assert wc["monte_carlo_minimum"] == mc_min
    assert wc["value"] <= mc_min and wc["evaluations"] <= 20
    assert wc["checks"] is not None and "nonlinear_overshoot" in wc["checks"]
    # the worst sample is reproduced alone from (seed, index)
    worst = result.worst_sample("disk_margin")
    assert evaluate_sample(ctx, worst.index) == worst.result
    # the sensitivity's two estimates agree in sign on the strongest driver
    top = next(r for r in result.sensitivity if r["metric"] == "disk_margin")
    assert top["finite_difference"] < 0
    d = result.to_dict()
    json.dumps(d, allow_nan=True)
    assert d["worst_samples"]["disk_margin"]["index"] == worst.index
    assert result.samples_csv().count("\n") == 9


def test_marginal_design_yield_below_100_percent(tmp_path):
    from design.artifacts import default_artifact_path

    d = json.loads(default_artifact_path("igv", "schedule").read_text())
    # three times the shipped gains: about 10 dB of gain margin left, PM near 60 deg
    d["gains"]["kp"] = [3.0 * k for k in np.ravel(d["gains"]["kp"])]
    path = tmp_path / "marginal.schedule.json"
    path.write_text(json.dumps(d))
    ctx = robust_context("igv", seed=0, artifact=str(path), nonlinear=False)
    result = robust_run(ctx, 8, jobs=1, worst=False, sensitivities=False)
    y = result.yields["overall"]
    assert 0.0 < y["yield"] < 1.0
    assert not result.passed
    assert y["interval"][0] < y["yield"] < y["interval"][1]


def test_identical_results_in_process_on_two_workers_and_on_dask():
    distributed = pytest.importorskip("dask.distributed")
    ctx = robust_context("igv", seed=5, nonlinear=False)
    task = SampleTask(ctx)
    one = run_samples(task, 4, jobs=1)
    two = run_samples(task, 4, jobs=2, batch=1)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        on_dask = run_samples(task, 4, scheduler=cluster.scheduler_address, batch=1)
    assert [o.result for o in one] == [o.result for o in two] == [o.result for o in on_dask]
    assert all(o.ok for o in one)


def _cli(capsys, *args):
    from turboctl.cli import main

    code = main(["robust", *args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_robust_refuses_bad_input_in_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("TURBOCTL_SCHEDULER", raising=False)
    bad = tmp_path / "bad.toml"
    bad.write_text('[parameters]\npiston_mas = { distribution = "uniform", low = 1, high = 2 }\n')
    for args, message in [
        (["--loop", "igvv", "--out", "o"], "invalid choice"),
        (["--loop", "igv", "--samples", "0", "--out", "o"], "count must be >= 1"),
        (["--loop", "igv", "--uncertainty", str(bad), "--out", "o"], "did you mean 'piston_mass'"),
        (["--loop", "igv", "--scheduler", "nowhere", "--out", "o"], "not a Dask scheduler"),
        (["--loop", "igv", "--yield-target", "120%", "--out", "o"], "must lie in 0 .. 1"),
    ]:
        try:
            code, _out, err = _cli(capsys, *args)
        except SystemExit as exc:  # argparse refusals
            code, err = exc.code, capsys.readouterr().err
        assert code == 2, (args, err)
        assert message in err and err.count("\n") == 1, (args, err)
        assert not (tmp_path / "o").exists()
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "notes.txt").write_text("mine")
    code, _out, err = _cli(capsys, "--loop", "igv", "--out", "foreign")
    assert code == 2 and "not written by turboctl" in err
    assert (tmp_path / "foreign" / "notes.txt").read_text() == "mine"


def test_cli_robust_writes_and_resumes(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("TURBOCTL_SCHEDULER", raising=False)
    args = ["--loop", "igv", "--samples", "3", "--jobs", "1", "--no-nonlinear",
            "--worst-case-budget", "0", "--no-sensitivity", "--out", "r"]
    code, out_text, err = _cli(capsys, *args)
    assert code == 0, err
    assert "yield overall" in out_text and "verdict:" in out_text
    assert "3/3 samples" in err  # progress on stderr
    out = tmp_path / "r"
    data = json.loads((out / "robust.json").read_text())
    assert data["format"] == "turboctl-robust/1" and data["samples"] == 3
    assert data["provenance"]["shipped_parameters"]["plants/data/igv.uncertainty.toml"]
    for name in ("samples.csv", "sensitivity.csv", "histograms.png", "cdf.png"):
        assert (out / name).stat().st_size > 0
    lines = (out / "samples.jsonl").read_text().splitlines()
    # a rerun resumes: nothing is evaluated again, the results are the same
    code, _out, err = _cli(capsys, *args)
    assert code == 0, err
    assert (out / "samples.jsonl").read_text().splitlines() == lines
    assert json.loads((out / "robust.json").read_text())["yields"] == data["yields"]
    # other inputs (another seed) are refused before computing, the folder untouched
    code, _out, err = _cli(capsys, *args, "--seed", "1")
    assert code == 2 and "other inputs" in err
    assert (out / "samples.jsonl").read_text().splitlines() == lines
    assert math.isfinite(data["yields"]["overall"]["yield"])


def test_robust_tuning_is_no_worse_than_nominal_on_its_model_set():
    from validation.robust import robust_tune

    ctx = robust_context("pts", seed=0, nonlinear=False)
    r = robust_tune(ctx, models=3, budget=12, validation=3)
    assert r["structure"] == "p" and r["models"] == 4
    assert r["robust"]["worst_slack_tuning_set"] >= r["nominal"]["worst_slack_tuning_set"]
    assert r["nominal"]["gains"].keys() == r["robust"]["gains"].keys()


def test_report_section_carries_the_yield_as_a_check(tmp_path):
    from turboctl.report import write_report
    from validation.robust import robust_sections

    sections = robust_sections(2, loops=("igv",), worst_budget=4, jobs=1)
    (section,) = sections
    names = [c.name for c in section.checks]
    assert names[0].startswith("igv: overall yield over 2 samples")
    assert section.checks[0].value == 100.0 and section.checks[0].limit == 95.0
    assert any("worst case" in n for n in names)
    out = write_report(sections, tmp_path / "rep", title="robust", stamp={})
    html = (out / "index.html").read_text()
    assert "Robustness: IGV" in html and "Yield per check" in html
    # the yield and the worst case carry requirement IDs of their own, shared with the
    # report's summary (validation.requirements.RULES), not the section's catch-all
    from validation.requirements import requirements
    ids = {r.id for r in requirements(sections)}
    assert {"IGV-ROB-1", "IGV-ROB-2"} <= ids and not any(i.endswith("-X") for i in ids)


def test_design_robust_refuses_options_that_do_not_apply(capsys):
    from turboctl.cli import main

    code = main(["design", "--loop", "igv", "--robust", "--spec", "pm=70"])
    err = capsys.readouterr().err
    assert code == 2 and "--spec does not apply" in err and err.count("\n") == 1


def test_discrete_h2_norm_and_signal_sources(tmp_path, igv):
    from validation.robust import h2_discrete

    theta = np.logspace(-6, np.log10(np.pi), 4000)
    z = np.exp(1j * theta)
    # 1 / (1 - a z^-1): sum of a^(2k) = 1 / (1 - a^2)
    assert h2_discrete(1 / (1 - 0.8 / z), theta) == pytest.approx((1 / (1 - 0.64)) ** 0.5,
                                                                  rel=1e-3)
    u = load_uncertainty(igv, _write(tmp_path, (
        '[signals]\nlvdt_noise = { distribution = "uniform", low = "0 mV", high = "2 mV" }\n'
        'ecu_delay_jitter = { distribution = "uniform", low = "0 ms", high = "0.2 ms" }\n')))
    assert u.names == ["lvdt_noise", "ecu_delay_jitter"]
    _overrides, operating = u.realize(u.sample(0, 0), igv.params)
    assert 0 <= operating["lvdt_noise"] <= 2e-3 and 0 <= operating["ecu_delay_jitter"] <= 2e-4
    with pytest.raises(ParameterError, match="did you mean 'lvdt_noise'"):
        load_uncertainty(igv, _write(tmp_path, '[signals]\nlvdt_nois = { distribution = '
                                               '"uniform", low = 0, high = "1 mV" }\n'))
