"""The report in a real browser: ``index.html`` of the session's quick report opened in
headless Chromium (Debian's ``chromium``, its own ``--headless`` mode, no browser
download; ``.ci/run`` installs it) at 1280 px: no error on the console or in loading, no
horizontal page overflow (wide tables scroll inside their wrapper), every image decoded,
every summary link landing on an element id. Screenshots of the summary and of one loop
section are saved in ``test-artifacts/report-browser/`` (git ignores it).

How the page is read: a checking script is injected at the top of a copy of the page,
Chromium loads it (``--dump-dom``) and the script's findings are read back from the DOM.
A deliberately broken copy (a broken image, a dangling summary link, a page-wide block,
a script error)
must fail every one of these assertions, so the probe is shown able to fail.
"""

from __future__ import annotations

import html
import json
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

WIDTH = 1280

_PROBE = """<script>
window.__errors = [];
(function () {
  var error = console.error;
  console.error = function () {
    window.__errors.push('console.error: ' + Array.from(arguments).join(' '));
    error.apply(console, arguments);
  };
  window.addEventListener('error', function (e) {
    var t = e.target;
    window.__errors.push(t && t !== window && (t.src || t.href)
      ? 'failed to load: ' + String(t.src || t.href).slice(0, 120)
      : 'uncaught: ' + e.message);
  }, true);
  window.addEventListener('load', function () {
    var doc = document.documentElement;
    var links = Array.from(document.querySelectorAll('#summary a[href^="#"]'));
    var images = Array.from(document.images);
    var wide = Array.from(document.querySelectorAll('body *')).filter(function (el) {
      var r = el.getBoundingClientRect();
      return r.right > window.innerWidth + 1 && !el.closest('.scroll');
    }).slice(0, 5).map(function (el) { return el.tagName + '.' + el.className; });
    var out = {
      errors: window.__errors,
      innerWidth: window.innerWidth,
      scrollWidth: Math.max(doc.scrollWidth, document.body.scrollWidth),
      images: images.map(function (i) { return {alt: i.alt, naturalWidth: i.naturalWidth,
                                                 complete: i.complete}; }),
      summaryLinks: links.length,
      brokenLinks: links.map(function (a) { return a.getAttribute('href').slice(1); })
        .filter(function (id) { return !document.getElementById(id); }),
      tooWide: wide
    };
    var pre = document.createElement('pre');
    pre.id = '__probe';
    pre.textContent = JSON.stringify(out);
    document.body.appendChild(pre);
  });
})();
</script>"""


def chromium() -> str | None:
    """The Chromium executable (``$CHROMIUM``, else ``chromium`` on the path)."""
    return os.environ.get("CHROMIUM") or shutil.which("chromium") or (
        "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None)


def _run(args: list[str], height: int = 1000, timeout: float = 120.0) -> str:
    exe = chromium()
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
           "--no-first-run", "--disable-extensions", f"--window-size={WIDTH},{height}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                          check=True).stdout


def _injected(page: Path, target: Path, extra_head: str = "") -> Path:
    text = page.read_text(encoding="utf-8")
    text, n = re.subn(r"<head>", "<head>" + _PROBE + extra_head, text, count=1)
    assert n == 1, f"{page}: no <head>"
    target.write_text(text, encoding="utf-8")
    return target


def inspect_page(page: Path, workdir: Path) -> dict:
    """The probe's findings on ``page`` (see the module docstring)."""
    copy = _injected(Path(page), Path(workdir) / f"probe-{Path(page).name}")
    dom = _run(["--virtual-time-budget=10000", "--dump-dom", copy.as_uri()])
    m = re.search(r'<pre id="__probe">(.*?)</pre>', dom, re.S)
    assert m, "the probe did not report (the page did not finish loading?)"
    return json.loads(html.unescape(m.group(1)))


def screenshot(page: Path, png: Path, section: str | None = None,
               height: int = 1800) -> Path:
    """A PNG of the page's top, or of ``section`` (its id) alone, ``WIDTH`` px wide."""
    extra = ("" if section is None else
             f"<style>body > *:not(#{section}){{display:none !important}}</style>")
    with tempfile.TemporaryDirectory() as tmp:
        copy = _injected(Path(page), Path(tmp) / "page.html", extra)
        _run(["--virtual-time-budget=10000", f"--screenshot={png}", copy.as_uri()], height)
    return Path(png)


pytestmark = [pytest.mark.xdist_group("quick_report"),
              # in CI (.ci/run installs Debian's chromium) a missing browser is a failure,
              # not a skip: the browser check must run there
              pytest.mark.skipif(chromium() is None and not os.environ.get("CI"),
                                 reason="needs Debian's chromium (.ci/run installs it: "
                                 "apt-get install chromium)")]

ARTIFACTS = Path(__file__).resolve().parent.parent / "test-artifacts" / "report-browser"


@pytest.fixture(scope="module")
def artifacts():
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS


@pytest.fixture(scope="module")
def probe(quick_report, tmp_path_factory):
    return inspect_page(quick_report.out / "index.html", tmp_path_factory.mktemp("probe"))


def _problems(found: dict) -> list[str]:
    out = [f"error: {e}" for e in found["errors"]]
    if found["scrollWidth"] > found["innerWidth"]:
        out.append(f"page overflows: {found['scrollWidth']} px > {found['innerWidth']} px "
                   f"({', '.join(found['tooWide'])})")
    out += [f"image not loaded: {i['alt']}" for i in found["images"]
            if not i["complete"] or i["naturalWidth"] <= 0]
    out += [f"summary link to a missing id: #{h}" for h in found["brokenLinks"]]
    return out


def test_report_in_chromium(probe):
    assert _problems(probe) == []
    assert probe["innerWidth"] == WIDTH
    assert len(probe["images"]) >= 24
    assert probe["summaryLinks"] >= 30      # every requirement and every section


def test_screenshots_saved(quick_report, artifacts):
    page = quick_report.out / "index.html"
    top = screenshot(page, artifacts / "summary.png", height=1600)
    loop = screenshot(page, artifacts / "loop_igv.png", section="loop_igv", height=3200)
    for png in (top, loop):
        data = png.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000, png


def test_a_broken_report_fails(quick_report, tmp_path):
    """A broken image, a summary link to nothing and a page-wide block: each found."""
    text = (quick_report.out / "index.html").read_text(encoding="utf-8")
    text = text.replace("src='data:image/png;base64,", "src='data:image/png;base64,AAAA", 1)
    text = text.replace("<td><a href='#", "<td><a href='#no-such-section-", 1)
    text = text.replace("</h1>", "</h1><div style='width:2400px'>wide</div>", 1)
    text = text.replace("</body>", "<script>no_such_function()</script></body>", 1)
    broken = tmp_path / "index.html"
    broken.write_text(text, encoding="utf-8")
    problems = _problems(inspect_page(broken, tmp_path))
    assert any(p.startswith("page overflows") for p in problems), problems
    assert any(p.startswith("image not loaded") for p in problems), problems
    assert any(p.startswith("summary link to a missing id: #no-such-section-")
               for p in problems), problems
    assert any("no_such_function" in p for p in problems), problems
