"""turboctl report --out DIR: the whole validation as one self-contained HTML report."""

from __future__ import annotations

import sys

from validation.errors import DataError

from ..common import add_allow_fail_option, load_plant, output_folder, provenance
from ..progress import ProgressBar

# Heavy imports (numpy, turboctl.report, linearize, design, validation's studies,
# python-control, scipy, matplotlib) stay inside the functions that use them: `turboctl
# --help` loads every command module, and must load none of them (tests/test_startup.py).


def report_folder(text: str):
    """argparse ``type`` of ``--out``: a folder replaced only when it is a report
    (:func:`turboctl.report.is_report_folder`); turboctl.report, which imports numpy, is
    loaded when a report command line is parsed, not when the parser is built."""
    from ..report import REPORT_MARKER, is_report_folder

    return output_folder(is_report_folder, REPORT_MARKER)(text)


def register(sub):
    p = sub.add_parser(
        "report", help="validate every design on the nonlinear plants and write the report",
        description="Compute every check (loop designs, nonlinear validation, engine "
        "studies, seed reproduction) on the shipped defaults and write DIR/index.html "
        "(figures embedded), DIR/summary.json and DIR/data/**.csv. The folder appears whole "
        "or not at all. DIR must be new, empty or a turboctl report nobody added files to "
        "(its summary.json carries \"format\": \"turboctl-report/1\" and lists every "
        "file); anything else is refused before computing. Exit status 1 if any check "
        "fails, unless --allow-fail.")
    p.add_argument("--out", default="report", metavar="DIR",
                   type=report_folder,
                   help="output folder (default: ./report)")
    p.add_argument("--quick", action="store_true", help="coarse grids, fewer cases")
    add_allow_fail_option(p, "checks fail")
    p.add_argument("--data", nargs="+", metavar="FILE",
                   help="measured records (CSV) to compare with a plant in a section")
    p.add_argument("--data-plant", default="igv", metavar="P",
                   help="the plant the records belong to (default igv)")
    p.add_argument("--fit", action="append", metavar="NAME[:LO:HI]",
                   help="with --data: also estimate this parameter (repeatable)")
    p.add_argument("--design", action="append", metavar="FILE",
                   help="a design or schedule artifact ('design --json', 'schedule --json') "
                   "validated in its loop's section instead of the shipped default "
                   "(repeatable; a schedule must be over the report's grid)")
    p.add_argument("--robust", type=_count, metavar="N",
                   help="add robustness sections: N Monte Carlo samples of the igv, pts and "
                   "fcu loops over their uncertainty files (docs/robustness.md)")

    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def _count(text: str) -> int:
    import argparse

    from plants.units import parse_count

    class BadCount(argparse.ArgumentTypeError, ValueError):
        """argparse shows its message (one line, exit 2)."""

    try:
        return parse_count(text)
    except ValueError as exc:
        raise BadCount(str(exc)) from None


def check_data(args) -> None:
    """Read and check the measured records and the --fit parameters before computing
    anything (inside the report a failure would only be a failed check, a minute later)."""
    if args.fit and not args.data:
        raise DataError("report --fit: give the records with --data FILE...")
    if not args.data:
        return
    from validation.data import read_records

    plant = load_plant(args.data_plant)
    read_records(list(args.data), plant)
    if args.fit:
        from validation.estimation import free_parameters  # imports scipy: only when asked

        free_parameters(plant, args.fit)


def run(args):
    bar = ProgressBar(1, "report")
    if not (args.data or args.fit or args.design):  # nothing to refuse up front: say so now
        bar.note("loading the toolbox")
    from validation.report_content import build_sections, load_loop_artifacts, report_steps

    from ..report import render_figures, summary, write_report

    check_data(args)
    data = {"plant": args.data_plant, "files": args.data, "free": args.fit} if args.data \
        else None
    artifacts = load_loop_artifacts(args.design)
    bar.total = report_steps(args.quick, data, artifacts) + 1
    sections = build_sections(args.quick, progress=bar, data=data, artifacts=artifacts,
                              render=render_figures)
    if args.robust:
        from validation.robust import robust_sections

        sections += robust_sections(args.robust)
    out = write_report(sections, args.out, title="turboctl validation report",
                       stamp=provenance())
    bar("written")
    summ = summary(sections)
    verdict = ("all checks passed" if summ["passed"]
               else f"{summ['n_failed']} of {summ['n_checks']} checks FAILED")
    print(f"report: {out / 'index.html'}  ({verdict})")
    for group, g in summ["groups"].items():
        for c in g["checks"]:
            if not c["passed"]:
                print(f"  FAIL [{group}] {c['name']}: {c['value']} {c['unit']} "
                      f"(limit {c['relation']} {c['limit']}) {c['detail']}", file=sys.stderr)
    return 0 if (summ["passed"] or args.allow_fail) else 1
