"""Render validation results as a self-contained HTML report, ``summary.json`` and CSV.

The report appears whole or not at all: it is written into a temporary folder beside the
target and moved into place at the end.
"""

from __future__ import annotations

import base64
import contextlib
import datetime as _dt
import html
import io
import json
import os
import re
import shutil
import tempfile
from pathlib import Path

from plants.units import format_value
from validation.results import Check, Section

__all__ = ["render_report", "summary", "write_report"]

CSS = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;
color:#222}
h1{border-bottom:2px solid #444} h2{border-bottom:1px solid #aaa;margin-top:2em}
table{border-collapse:collapse;margin:0.8em 0;font-size:0.9em}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:left} th{background:#f0f0f0}
.pass{color:#0a6e0a;font-weight:bold} .fail{color:#b00000;font-weight:bold}
figure{margin:1em 0} figcaption{font-size:0.9em;color:#555}
img{max-width:100%} .summary td{font-size:1em}
"""


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "x"


def _figure_png(spec) -> str:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    if spec.figure is not None:
        fig = spec.figure
    else:
        fig = Figure(figsize=(7.5, 4.2))
        spec.draw(fig)
        rows = max((ax.get_subplotspec().get_geometry()[0] for ax in fig.axes
                    if ax.get_subplotspec() is not None), default=1)
        if rows > 2:  # stacked panels get room to read
            fig.set_size_inches(7.5, 1.5 * rows + 1.0)
        fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    if spec.figure is not None:
        import matplotlib.pyplot as plt

        plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _value(check: Check) -> str:
    if check.value is None:
        return ""
    return format_value(check.value, 4)


def _checks_table(checks: list[Check]) -> str:
    if not checks:
        return ""
    rows = ["<table class='checks'><tr><th>check</th><th>result</th><th>value</th>"
            "<th>limit</th><th>unit</th><th>detail</th></tr>"]
    for c in checks:
        cls, word = ("pass", "pass") if c.passed else ("fail", "FAIL")
        limit = "" if c.limit is None else f"{c.relation} {c.limit}"
        rows.append(f"<tr><td>{html.escape(c.name)}</td><td class='{cls}'>{word}</td>"
                    f"<td>{_value(c)}</td><td>{html.escape(str(limit))}</td>"
                    f"<td>{html.escape(c.unit)}</td><td>{html.escape(c.detail)}</td></tr>")
    rows.append("</table>")
    return "\n".join(rows)


def _table(table) -> str:
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in table.columns)
    body = []
    for row in table.rows:
        cells = []
        for c in table.columns:
            v = row.get(c, "")
            text = format_value(v, 5) if isinstance(v, float) else str(v)
            cells.append(f"<td>{html.escape(text)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return (f"<h4>{html.escape(table.title)}</h4><table class='data'><tr>{head}</tr>"
            + "".join(body) + "</table>")


def _section_html(section: Section, level: int = 2, progress=None) -> str:
    status = "pass" if section.passed else "fail"
    parts = [f"<section id='{_slug(section.key)}' data-section='{_slug(section.key)}'>",
             f"<h{level}>{html.escape(section.title)} "
             f"<span class='{status}'>[{'pass' if section.passed else 'FAIL'}]</span></h{level}>"]
    if section.text:
        parts.append(f"<p>{html.escape(section.text)}</p>")
    parts.append(_checks_table(section.checks))
    for table in section.tables:
        parts.append(_table(table))
    for spec in section.figures:
        parts.append(f"<figure data-figure='{_slug(spec.name)}'>"
                     f"<img alt='{html.escape(spec.name)}' "
                     f"src='data:image/png;base64,{_figure_png(spec)}'/>"
                     f"<figcaption>{html.escape(spec.caption)}</figcaption></figure>")
        if progress:
            progress(f"figure {spec.name}")
    for sub in section.subsections:
        parts.append(_section_html(sub, min(level + 1, 5), progress))
    parts.append("</section>")
    return "\n".join(parts)


def summary(sections: list[Section]) -> dict:
    """``summary.json``: every check as ``{name, passed, value, limit, unit}``, grouped by
    section (loop or study)."""
    groups = {}
    for s in sections:
        groups[s.key] = {"title": s.title, "passed": s.passed,
                         "checks": [c.as_dict() for c in s.all_checks()]}
    checks = [c for s in sections for c in s.all_checks()]
    return {"generated": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "passed": all(c.passed for c in checks),
            "n_checks": len(checks),
            "n_failed": sum(not c.passed for c in checks),
            "groups": groups}


def render_report(sections: list[Section], title: str, progress=None) -> str:
    summ = summary(sections)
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
    body = [f"<h1>{html.escape(title)}</h1>",
            f"<p>Generated {summ['generated']} by turboctl.</p>",
            f"<section id='summary' data-section='summary'><h2>Summary: "
            f"<span class='{'pass' if summ['passed'] else 'fail'}'>{verdict}</span></h2>",
            "<table class='summary'><tr><th>section</th><th>checks</th><th>failed</th></tr>",
            *rows, "</table></section>"]
    for s in sections:
        body.append(_section_html(s, 2, progress))
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'>"
            f"<title>{html.escape(title)}</title><style>{CSS}</style></head><body>"
            + "\n".join(body) + "</body></html>\n")


def write_report(sections: list[Section], out_dir: str | os.PathLike,
                 title: str = "turboctl report", progress=None) -> Path:
    """Write ``index.html``, ``summary.json`` and ``data/<section>/<curve>.csv`` into
    ``out_dir``, atomically (temporary folder, then a rename)."""
    out = Path(out_dir).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        (tmp / "index.html").write_text(render_report(sections, title, progress))
        (tmp / "summary.json").write_text(json.dumps(summary(sections), indent=2))
        for s in sections:
            for path, curve in s.all_curves():
                target = tmp / "data" / Path(*[_slug(p) for p in path.split("/")])
                target.mkdir(parents=True, exist_ok=True)
                (target / f"{_slug(curve.name)}.csv").write_text(curve.csv())
        if out.exists():
            old = out.with_name(f".{out.name}.old")
            if old.exists():
                shutil.rmtree(old)
            os.replace(out, old)
            os.replace(tmp, out)
            shutil.rmtree(old)
        else:
            os.replace(tmp, out)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            shutil.rmtree(tmp)
        raise
    return out
