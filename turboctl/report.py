"""Render validation results as a self-contained HTML report, ``summary.json`` and CSV.

The report appears whole or not at all: it is written into a temporary folder beside the
target and swapped into place at the end (:func:`validation.files.atomic_folder`).

The marker rule: a report folder is replaced only when it is empty or is a turboctl
report nobody added to, i.e. its ``summary.json`` holds ``"format": "turboctl-report/1"``
(:data:`REPORT_FORMAT`) and its ``"files"`` list names every file in the folder. Any other
non-empty folder, a file, or the working folder is refused (:func:`is_report_folder`).
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import json
import os
import re
from pathlib import Path

from validation.files import atomic_folder, check_output_folder, folder_files
from validation.results import Check, Section

from .common import dump_json, provenance, stamp_comment
from .report_html import (
    CSS,
    checks_table,
    data_table,
    provenance_block,
    requirements_table,
    shipped_designs,
)

# Heavy imports (linearize, design, validation's studies, python-control, scipy,
# matplotlib) stay inside the functions that use them: `turboctl --help` loads every
# command module, and they would add about a second to it.

__all__ = ["render_report", "render_figures", "summary", "write_report", "is_report_folder",
           "check_report_folder", "REPORT_FORMAT", "REPORT_MARKER"]

#: The format tag of ``summary.json``: the marker of a folder turboctl wrote.
REPORT_FORMAT = "turboctl-report/1"
#: The marker rule, as the refusal message states it.
REPORT_MARKER = f'summary.json with "format": "{REPORT_FORMAT}" listing every file'

def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "x"


def render_figures(sections: list[Section]) -> None:
    """Render every figure of ``sections`` (and their subsections) now, keeping the PNG on
    its :class:`~validation.results.FigureSpec` (``spec.png``) for :func:`write_report`:
    the report calls it in the worker process that computed the sections
    (:func:`validation.report_content.build_sections`), so figures render on every core."""
    for section in sections:
        for spec in section.figures:
            spec.png = _figure_png(spec)
        render_figures(section.subsections)


def _figure_png(spec) -> str:
    if getattr(spec, "png", None):  # rendered where it was computed (render_figures)
        return spec.png
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .report_figures import DPI, FIGSIZE, PANEL_HEIGHT, figure_style

    with figure_style():
        if spec.figure is not None:
            fig = spec.figure
        else:
            fig = Figure(figsize=FIGSIZE)
            # drawn on an Agg canvas from the start: tight_layout and savefig (same dpi)
            # then share one renderer and its text-extent cache (same pixels, ~10 % less
            # time than tight_layout on the default canvas's throwaway renderer)
            FigureCanvasAgg(fig)
            spec.draw(fig)
            rows = max((ax.get_subplotspec().get_geometry()[0] for ax in fig.axes
                        if ax.get_subplotspec() is not None), default=1)
            if rows > 2:  # stacked panels get room to read
                fig.set_size_inches(fig.get_size_inches()[0], PANEL_HEIGHT * rows + 1.0)
            fig.tight_layout()
            # no layout engine left on the figure (tight_layout leaves a placeholder):
            # with one, savefig draws the whole figure once more before printing it
            fig.set_layout_engine(None)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=DPI)
    if spec.figure is not None:
        import matplotlib.pyplot as plt

        plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _checks_table(checks: list[Check], ids: dict | None = None) -> str:
    return checks_table(checks, ids)


def _table(table) -> str:
    return data_table(table)


def _section_html(section: Section, level: int = 2, progress=None,
                  ids: dict | None = None) -> str:
    status = "pass" if section.passed else "fail"
    parts = [f"<section id='{_slug(section.key)}' data-section='{_slug(section.key)}'>",
             f"<h{level}>{html.escape(section.title)} "
             f"<span class='{status}'>[{'pass' if section.passed else 'FAIL'}]</span></h{level}>"]
    if section.text:
        parts.append(f"<p>{html.escape(section.text)}</p>")
    parts.append(_checks_table(section.checks, ids))
    for table in section.tables:
        parts.append(_table(table))
    for spec in section.figures:
        parts.append(f"<figure data-figure='{_slug(spec.name)}'>"
                     f"<img alt='{html.escape(spec.caption or spec.name)}' "
                     f"src='data:image/png;base64,{_figure_png(spec)}'/>"
                     f"<figcaption>{html.escape(spec.caption)}</figcaption></figure>")
        if progress:
            progress(f"figure {spec.name}")
    for sub in section.subsections:
        parts.append(_section_html(sub, min(level + 1, 5), progress, ids))
    parts.append("</section>")
    return "\n".join(parts)


def summary(sections: list[Section]) -> dict:
    """``summary.json``: every check as ``{name, passed, value, limit, unit}`` (a check
    without a value also has its ``reason``), grouped by section (loop or study), and the
    requirements (:mod:`validation.requirements`) with their worst check."""
    from validation.requirements import requirements

    groups = {}
    for s in sections:
        groups[s.key] = {"title": s.title, "passed": s.passed,
                         "checks": [c.as_dict() for c in s.all_checks()]}
    checks = [c for s in sections for c in s.all_checks()]
    return {"generated": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "passed": all(c.passed for c in checks),
            "n_checks": len(checks),
            "n_failed": sum(not c.passed for c in checks),
            "groups": groups,
            "requirements": [r.as_dict() for r in requirements(sections)]}


def render_report(sections: list[Section], title: str, progress=None,
                  stamp: dict | None = None) -> str:
    from validation.requirements import requirements

    summ = summary(sections)
    reqs = requirements(sections)
    ids = {id(c): r.id for r in reqs for c, _k, _t in r.checks}
    rows = []
    for s in sections:
        checks = s.all_checks()
        failed = [c.name for c in checks if not c.passed]
        cls = "pass" if not failed else "fail"
        rows.append(f"<tr><td><a href='#{_slug(s.key)}'>{html.escape(s.title)}</a></td>"
                    f"<td class='{cls}'>{len(checks) - len(failed)}/{len(checks)} passed</td>"
                    f"<td>{html.escape('; '.join(failed))}</td></tr>")
    verdict = ("all checks passed" if summ["passed"]
               else f"{summ['n_failed']} of {summ['n_checks']} checks failed")
    n_req_failed = sum(not r.passed for r in reqs)
    body = [f"<h1>{html.escape(title)}</h1>",
            f"<p>Generated {summ['generated']} by turboctl{_stamp_text(stamp)}.</p>",
            f"<section id='summary' data-section='summary'><h2>Summary: "
            f"<span class='{'pass' if summ['passed'] else 'fail'}'>{verdict}</span></h2>",
            f"<p>{len(reqs) - n_req_failed} of {len(reqs)} requirements met. Each "
            "requirement's worst value is that of its worst check over the envelope (every "
            "grid point, day and case); its ID links to the section holding that check, "
            "and each check row names its requirement.</p>",
            ("<p class='fail'>Requirements not met: "
             + ", ".join(f"<a href='#req-{html.escape(r.id)}'>{html.escape(r.id)}</a>"
                         for r in reqs if not r.passed) + "</p>") if n_req_failed else "",
            requirements_table(reqs),
            "<h3>By section</h3>",
            "<div class='scroll'><table class='summary'><thead><tr><th>section</th>"
            "<th>checks</th><th>failed</th></tr></thead><tbody>",
            *rows, "</tbody></table></div></section>",
            provenance_block(stamp, shipped_designs() if stamp else None)]
    for s in sections:
        body.append(_section_html(s, 2, progress, ids))
    return ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{html.escape(title)}</title><style>{CSS}</style></head><body>"
            + "\n".join(body) + "</body></html>\n")


def _stamp_text(stamp: dict | None) -> str:
    if not stamp:
        return ""
    text = f" {stamp.get('version', '')}"
    if stamp.get("command"):
        text += f" ({stamp['command']})"
    return html.escape(text)


def is_report_folder(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a folder turboctl wrote as a report and nobody added to: its
    ``summary.json`` carries :data:`REPORT_FORMAT` (any ``turboctl-report/`` version) and
    lists every file the folder holds."""
    folder = Path(path)
    try:
        data = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    if not isinstance(data, dict) or not str(data.get("format", "")).startswith(
            "turboctl-report/"):
        return False
    listed = data.get("files")
    if not isinstance(listed, list):
        return False
    return set(folder_files(folder)) <= {str(f) for f in listed}


def check_report_folder(path: str | os.PathLike, option: str = "--out") -> Path:
    """Check up front that ``path`` may receive a report (see the module's marker rule);
    returns it resolved. Raises :class:`~validation.errors.OutputError` otherwise."""
    return check_output_folder(path, is_report_folder, option, REPORT_MARKER)


def write_report(sections: list[Section], out_dir: str | os.PathLike,
                 title: str = "turboctl report", progress=None,
                 stamp: dict | None = None) -> Path:
    """Write ``index.html``, ``summary.json`` and ``data/<section>/<curve>.csv`` into
    ``out_dir``, atomically (temporary folder, then a swap under a lock; see
    :func:`validation.files.atomic_folder`).

    ``out_dir`` must be new, empty, or a report folder (:func:`is_report_folder`);
    anything else raises :class:`~validation.errors.OutputError` before anything is written.
    ``stamp`` is the provenance stamp (default: :func:`turboctl.common.provenance`); it
    heads every CSV and is ``summary.json``'s ``"provenance"``. ``summary.json`` is
    strict JSON (non-finite values are ``null``, listed in ``"nulls"``).
    """
    stamp = provenance() if stamp is None else stamp
    comment = stamp_comment(stamp)
    with atomic_folder(out_dir, is_report_folder, "--out", REPORT_MARKER) as tmp:
        (tmp / "index.html").write_text(render_report(sections, title, progress, stamp),
                                        encoding="utf-8")
        for s in sections:
            for path, curve in s.all_curves():
                target = tmp / "data" / Path(*[_slug(p) for p in path.split("/")])
                target.mkdir(parents=True, exist_ok=True)
                (target / f"{_slug(curve.name)}.csv").write_text(comment + curve.csv(),
                                                                 encoding="utf-8")
        doc = {"format": REPORT_FORMAT, **summary(sections),
               "files": sorted([*folder_files(tmp), "summary.json"])}
        (tmp / "summary.json").write_text(dump_json(doc, stamp=stamp) + "\n",
                                          encoding="utf-8")
    return Path(out_dir).resolve()
