"""The report's HTML presentation: stylesheet (screen and print), the requirement
summary, the provenance block, check and data tables with human headers and units.

Pure rendering of the result objects (:mod:`validation.results`,
:mod:`validation.requirements`); no numerics. Tables sit in a ``div.scroll`` wrapper so
that a wide one scrolls inside itself and never widens the page.
"""

from __future__ import annotations

import html
import re
from pathlib import Path

from plants.units import format_value

__all__ = ["CSS", "human_header", "checks_table", "data_table", "requirements_table",
           "provenance_block", "shipped_designs", "cell"]

CSS = """
:root{--pass:#0a6e0a;--fail:#b00000;--rule:#ccc}
html{-webkit-text-size-adjust:100%}
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;
color:#222;line-height:1.4}
p,figcaption,td{overflow-wrap:break-word}
h1{border-bottom:2px solid #444} h2{border-bottom:1px solid #aaa;margin-top:2em}
.scroll{max-width:100%;overflow-x:auto;margin:0.8em 0}
table{border-collapse:collapse;font-size:0.9em}
td,th{border:1px solid var(--rule);padding:3px 8px;text-align:left;vertical-align:top}
th{background:#f0f0f0} td.num{text-align:right;font-variant-numeric:tabular-nums;
white-space:nowrap}
table.checks td:first-child{min-width:18em}
table.data td:first-child{white-space:nowrap}
table.requirements td:first-child,td.pass,td.fail{white-space:nowrap}
.pass{color:var(--pass);font-weight:bold} .fail{color:var(--fail);font-weight:bold}
tr.failrow td{background:#fff0f0}
.reason{color:#555;font-style:italic}
figure{margin:1.2em 0;break-inside:avoid} figcaption{font-size:0.95em;color:#444}
img{max-width:100%;height:auto}
.provenance{font-size:0.85em;color:#444} .provenance td{font-family:monospace}
nav.toc a{margin-right:1em}
@media print{
  @page{size:A4;margin:14mm}
  body{max-width:none;margin:0;padding:0;font-size:10pt}
  a{color:inherit;text-decoration:none}
  .scroll{overflow:visible}
  table{font-size:8pt;page-break-inside:auto} tr{break-inside:avoid}
  thead{display:table-header-group}
  h2{break-before:page} #summary h2,#provenance h2{break-before:auto}
  h2,h3,h4{break-after:avoid}
  figure,img{break-inside:avoid}
  nav.toc{display:none}
}
"""

#: words for identifiers used as table headers
_WORDS = {
    "lin": "linear", "nl": "nonlinear", "up": "nonlinear up", "down": "nonlinear down",
    "rise": "rise time", "settle": "settling time", "overshoot": "overshoot",
    "tit": "TIT", "hp": "HP", "lp": "LP", "pt": "PT", "igv": "IGV", "pts": "PTS",
    "fcu": "FCU", "hpc": "HPC", "lpc": "LPC", "sfc": "SFC", "afr": "AFR",
}
#: unit suffixes of identifiers -> display unit
_UNITS = {"ms": "ms", "s": "s", "pct": "%", "a": "A", "hz": "Hz", "deg": "deg", "db": "dB",
          "k": "K", "kw": "kW", "w": "W", "rpm": "rpm", "m": "m", "mm": "mm", "n": "N",
          "pa": "Pa", "bar": "bar", "kg_s": "kg/s", "kg_h": "kg/h", "m3_s": "m^3/s",
          "rad_s": "rad/s",
          "v": "V"}


def human_header(name: str) -> str:
    """``rise_lin_ms`` -> ``rise time, linear [ms]``; a header with spaces (already words)
    is kept."""
    text = str(name)
    if " " in text or "_" not in text:   # words already: join snake_case words only
        return re.sub(r"(?<=[a-z])_(?=[a-z])", " ", text)
    tokens = text.split("_")
    unit = ""
    for n in (2, 1):
        tail = "_".join(tokens[-n:]).lower()
        if len(tokens) > n and tail in _UNITS:
            unit, tokens = _UNITS[tail], tokens[:-n]
            break
    words = [_WORDS.get(t.lower(), t) for t in tokens]
    if len(words) >= 2 and tokens[0] in ("rise", "settle", "overshoot"):
        words = [words[0] + ","] + words[1:]
    out = " ".join(words)
    return f"{out} [{unit}]" if unit else out


def cell(value, digits: int = 5) -> str:
    """A table cell: numbers right-aligned with ``digits`` significant digits."""
    if isinstance(value, bool) or value is None:
        text = "" if value is None else ("yes" if value else "no")
        return f"<td>{html.escape(text)}</td>"
    if isinstance(value, (int, float)):
        return f"<td class='num'>{html.escape(format_value(float(value), digits))}</td>"
    return f"<td>{html.escape(str(value))}</td>"


def _wrap(table: str) -> str:
    return f"<div class='scroll'>{table}</div>"


_RELATION_WORDS = {"<=": "<=", ">=": ">=", "in": "in", "is true": "holds", "min": ">=",
                   "max": "<=", "required": ">="}


def limit_text(check) -> str:
    if check.limit is None:
        return "reported" if check.relation != "is true" else "must hold"
    rel = _RELATION_WORDS.get(check.relation, check.relation)
    lim = check.limit if isinstance(check.limit, str) else format_value(float(check.limit), 4)
    return f"{rel} {lim} {check.unit}".strip()


def value_cell(check) -> str:
    """The value with its unit, or the reason it has none."""
    if check.value is not None:
        return cell(check.value, 4)
    return f"<td class='reason'>{html.escape(check.value_reason)}</td>"


def checks_table(checks, ids: dict | None = None) -> str:
    """The checks of a section: name, result, value (or why none), limit with unit,
    requirement ID, detail."""
    if not checks:
        return ""
    ids = ids or {}
    rows = ["<table class='checks'><thead><tr><th>check</th><th>result</th><th>value</th>"
            "<th>unit</th><th>limit</th><th>requirement</th><th>detail</th></tr></thead>"
            "<tbody>"]
    for c in checks:
        cls, word = ("pass", "pass") if c.passed else ("fail", "FAIL")
        rid = ids.get(id(c), "")
        rows.append(f"<tr class='{'' if c.passed else 'failrow'}'>"
                    f"<td>{html.escape(c.name)}</td><td class='{cls}'>{word}</td>"
                    f"{value_cell(c)}<td>{html.escape(c.unit)}</td>"
                    f"<td>{html.escape(limit_text(c))}</td>"
                    f"<td><a href='#req-{html.escape(rid)}'>{html.escape(rid)}</a></td>"
                    f"<td>{html.escape(c.detail)}</td></tr>")
    rows.append("</tbody></table>")
    return _wrap("\n".join(rows))


def data_table(table) -> str:
    head = "".join(f"<th>{html.escape(human_header(c))}</th>" for c in table.columns)
    body = []
    for row in table.rows:
        body.append("<tr>" + "".join(cell(row.get(c, "")) for c in table.columns) + "</tr>")
    return (f"<h4>{html.escape(table.title)}</h4>"
            + _wrap(f"<table class='data'><thead><tr>{head}</tr></thead><tbody>"
                    + "".join(body) + "</tbody></table>"))


def requirements_table(reqs) -> str:
    """One row per requirement: ID (the evidence's link), what it requires, the limit,
    the worst value over the envelope, where it occurs, checks passed, result."""
    rows = ["<table class='requirements'><thead><tr><th>ID</th><th>requirement</th>"
            "<th>limit</th><th>worst value</th><th>where (operating point / case)</th>"
            "<th>checks</th><th>result</th></tr></thead><tbody>"]
    for r in reqs:
        c, key, title = r.worst
        where = _where(c.name, title)
        value = (f"{format_value(float(c.value), 4)} {html.escape(c.unit)}"
                 if c.value is not None else
                 f"<span class='reason'>{html.escape(c.value_reason)}</span>")
        limit = html.escape(limit_text(c)) + (" (per point)" if _limit_varies(r) else "")
        cls, word = ("pass", "pass") if r.passed else ("fail", "FAIL")
        rows.append(f"<tr id='req-{html.escape(r.id)}' class='{'' if r.passed else 'failrow'}'>"
                    f"<td><a href='#{html.escape(r.anchor)}'>{html.escape(r.id)}</a></td>"
                    f"<td>{html.escape(r.title)}</td><td>{limit}</td><td class='num'>{value}"
                    f"</td><td>{html.escape(where)}</td>"
                    f"<td class='num'>{len(r.checks) - r.n_failed}/{len(r.checks)}</td>"
                    f"<td class='{cls}'>{word}</td></tr>")
    rows.append("</tbody></table>")
    return _wrap("\n".join(rows))


def _where(name: str, section_title: str) -> str:
    from validation.requirements import check_location

    where = check_location(name, section_title)
    return where if where == section_title else f"{where} ({section_title})"


def _limit_varies(req) -> bool:
    return len({(c.relation, str(c.limit)) for c, _k, _t in req.checks
                if c.limit is not None}) > 1


def shipped_designs() -> dict:
    """SHA-256 of the shipped design and schedule artifacts (``design/data/*.json``) the
    loop sections validate unless ``--design`` replaces them."""
    import hashlib

    import design

    folder = Path(design.__file__).resolve().parent / "data"
    return {f"design/data/{f.name}": hashlib.sha256(f.read_bytes()).hexdigest()
            for f in sorted(folder.glob("*.json"))}


def provenance_block(stamp: dict | None, designs: dict | None = None) -> str:
    """Version, command, date, and the SHA-256 of every input file the run read (given
    files, shipped parameter sets, shipped design artifacts)."""
    if not stamp:
        return ""
    rows = []
    for key in ("tool", "version", "command", "date", "seed"):
        if stamp.get(key) not in (None, ""):
            rows.append(f"<tr><th>{key}</th><td>{html.escape(str(stamp[key]))}</td></tr>")
    groups = [(stamp.get("files"), "input file"),
              (stamp.get("shipped_parameters"), "shipped parameters"),
              (designs, "shipped design")]
    for files, label in groups:
        files = files or {}
        items = files.items() if isinstance(files, dict) else enumerate(files)
        for name, digest in items:
            rows.append(f"<tr><th>{label}</th><td>{html.escape(str(name))}<br>sha256 "
                        f"{html.escape(str(digest))}</td></tr>")
    return ("<section id='provenance' data-section='provenance'><h2>Provenance</h2>"
            "<div class='provenance'>" + _wrap("<table>" + "".join(rows) + "</table>")
            + "</div></section>")


def slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "x"
