"""The report's requirement summary (validation/requirements.py, turboctl/report_html.py):
stable IDs, the worst value is the worst of the requirement's checks, a failing check
shows as a failing requirement, every check is filed, null values carry their reason.

The synthetic sections below are built by hand (their expected worst values are written
out, not taken from the implementation); one test reads the session's quick report."""

import json
import re

import pytest

from turboctl.report import render_report, summary
from validation.requirements import RULES, requirements
from validation.results import Check, Section, check_ge, check_le, check_true


def _loop_sections(pm_values, failing_rise=False):
    """A loop section shaped like the report's: spec checks at grid points and small-step
    checks (names as validation.loop_validation writes them)."""
    schedule = Section("loop_igv_schedule", "Gain schedule", checks=[
        Check(f"grid {p}: spec phase margin: >= 60 deg", v >= 60, v, 60.0, "deg", ">=")
        for p, v in pm_values.items()])
    rise = 12.0 if failing_rise else 3.0
    steps = Section("loop_igv_steps", "Small steps", checks=[
        check_le("grid 15 bar, stroke 20 %: rise time (mean of both directions) vs linear",
                 1.0, 10.0, "%"),
        check_le("grid 37 bar, stroke 80 %: rise time (mean of both directions) vs linear",
                 rise, 10.0, "%")])
    return [Section("loop_igv", "Loop IGV", subsections=[schedule, steps])]


def _by_id(reqs):
    return {r.id: r for r in reqs}


def test_ids_are_stable_and_unique():
    ids = [r.id for r in RULES]
    assert len(ids) == len(set(ids))
    for rid in ids:
        assert re.fullmatch(r"(\{L\}|[A-Z]+)(-[A-Z0-9]+)+", rid), rid
    # the same checks in another order and with other values give the same IDs
    a = {r.id for r in requirements(_loop_sections({"15 bar": 70.0, "37 bar": 65.0}))}
    b = {r.id for r in requirements(_loop_sections({"37 bar": 50.0, "15 bar": 80.0}, True))}
    assert a == b == {"IGV-PM-1", "IGV-NL-1"}


def test_worst_value_is_the_worst_check():
    reqs = _by_id(requirements(_loop_sections({"15 bar, stroke 20 %": 70.0,
                                               "37 bar, stroke 80 %": 62.5,
                                               "26 bar, stroke 50 %": 66.0})))
    pm = reqs["IGV-PM-1"]
    worst, key, _title = pm.worst
    assert worst.value == 62.5                      # the smallest phase margin
    assert pm.as_dict()["worst"]["where"] == "grid 37 bar, stroke 80 %"
    assert pm.anchor == "loop_igv_schedule" and key == "loop_igv_schedule"
    assert pm.passed and pm.n_failed == 0
    assert reqs["IGV-NL-1"].worst[0].value == 3.0   # the largest deviation (<= limit)


def test_a_failing_check_fails_its_requirement():
    reqs = _by_id(requirements(_loop_sections({"15 bar": 70.0, "37 bar": 55.0}, True)))
    assert not reqs["IGV-PM-1"].passed and reqs["IGV-PM-1"].n_failed == 1
    assert reqs["IGV-PM-1"].worst[0].value == 55.0
    assert not reqs["IGV-NL-1"].passed and reqs["IGV-NL-1"].worst[0].value == 12.0
    sections = _loop_sections({"15 bar": 70.0, "37 bar": 55.0}, True)
    page = render_report(sections, "t")
    row = re.search(r"<tr id='req-IGV-PM-1'.*?</tr>", page, re.S).group(0)
    assert "FAIL" in row and "55 deg" in row and "href='#loop_igv_schedule'" in row
    assert "Requirements not met" in page
    doc = summary(sections)
    listed = {r["id"]: r for r in doc["requirements"]}
    assert listed["IGV-PM-1"]["passed"] is False
    assert listed["IGV-PM-1"]["worst"]["value"] == 55.0


def test_a_failed_check_is_worse_than_any_passed_one():
    sec = Section("transient_accel", "T", checks=[
        check_le("accel hot: TIT peak", 1690.0, 1700.0, "K"),       # passes, close
        check_le("accel cold: TIT peak", float("nan"), 1700.0, "K"),  # fails, no value
    ])
    (req,) = requirements([sec])
    assert req.id == "ENG-TR-TIT-1" and not req.passed
    worst = req.as_dict()["worst"]
    assert worst["where"] == "accel cold" and worst["value"] is None
    assert "nan" in worst["reason"]


def test_every_check_is_filed_once():
    secs = [Section("engine", "E", subsections=[
        Section("engine_load", "Load", checks=[check_le("load 50 % -> 100 %: PT speed droop",
                                                        9.0, 10.0, "%")]),
        Section("engine_misc", "Misc", checks=[check_ge("something new", 2.0, 1.0)])])]
    reqs = requirements(secs)
    assert sum(len(r.checks) for r in reqs) == 2
    assert {r.id for r in reqs} == {"GOV-DR-1", "ENGINE-MISC-X"}   # catch-all, stable


def test_null_values_have_reasons():
    checks = [check_true("holds", True), check_true("fails", False),
              check_le("inf", float("inf"), 1.0), check_ge("nan", float("nan"), 1.0),
              Check("not computed", False, None, None, "", "", "SolverError: boom")]
    for c in checks:
        d = c.as_dict()
        assert d["value"] is None and d["reason"], c.name
    assert "SolverError: boom" in checks[-1].as_dict()["reason"]
    assert "+inf" in checks[2].as_dict()["reason"]
    assert "reason" not in check_le("finite", 0.5, 1.0).as_dict()


pytestmark_quick = pytest.mark.xdist_group("quick_report")


@pytestmark_quick
def test_quick_report_summary(quick_report):
    data = json.loads((quick_report.out / "summary.json").read_text())
    reqs = {r["id"]: r for r in data["requirements"]}
    # the loops' design requirements, the governor's and the transients' are named
    for rid in ("IGV-PM-1", "IGV-GM-1", "PTS-PM-1", "FCU-GM-1", "FCU-BW-1", "IGV-NL-1",
                "GOV-DR-1", "ENG-TR-TIT-1", "SEED-FIG10-1"):
        assert rid in reqs, rid
    # every check is filed under exactly one requirement; no check left to a catch-all
    assert sum(r["n_checks"] for r in reqs.values()) == data["n_checks"]
    assert [r for r in reqs if r.endswith("-X")] == []
    # worst phase margin: the smallest over the nominal point and every grid point
    pms = [c["value"] for g in data["groups"].values() for c in g["checks"]
           if c["name"].startswith(("nominal", "grid")) and "igv" in g["title"].lower()
           and "spec phase margin" in c["name"]]
    assert len(pms) >= 5 and reqs["IGV-PM-1"]["worst"]["value"] == min(pms)
    # no null without its reason
    for g in data["groups"].values():
        for c in g["checks"]:
            assert c["value"] is not None or c.get("reason"), c["name"]
    html = (quick_report.out / "index.html").read_text()
    for rid in reqs:
        assert f"id='req-{rid}'" in html


#: axis labels that name a quantity without a unit on purpose
_UNITLESS = {"selected loop"}


@pytestmark_quick
def test_every_figure_names_its_quantities_and_units(quick_report):
    """Every drawn figure of the quick report: a title, an x label on some axes, a y label
    on every axes, each label with its unit in brackets; time in ms where the data are
    milliseconds (the TIT zoom)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    def specs(section):
        yield from section.figures
        for sub in section.subsections:
            yield from specs(sub)

    missing = []
    n = 0
    for top in quick_report.sections:
        for spec in specs(top):
            if spec.draw is None:
                continue
            fig = Figure()
            spec.draw(fig)
            n += 1
            axes = [ax for ax in fig.axes if ax.has_data()]
            xlabels = [ax.get_xlabel() for ax in axes if ax.get_xlabel()]
            titles = [ax.get_title() for ax in axes if ax.get_title()]
            if fig._suptitle is not None:
                titles.append(fig._suptitle.get_text())
            labels = xlabels + [ax.get_ylabel() for ax in axes]
            if not xlabels or not titles or not all(ax.get_ylabel() for ax in axes):
                missing.append(f"{spec.name}: a label or title missing")
            missing += [f"{spec.name}: {label!r} has no unit" for label in labels
                        if label and label not in _UNITLESS and "[" not in label]
            if re.fullmatch(r"Fig \d+", " ".join(titles).strip()):
                missing.append(f"{spec.name}: title only {titles}")
            if spec.name == "engine_fuel_tit_zoom":
                assert xlabels and "[ms]" in xlabels[-1]
    assert n >= 24 and missing == []
