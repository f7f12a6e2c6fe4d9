"""The report's requirements: every check filed under a requirement with a stable ID.

A requirement (``IGV-PM-1``: the IGV loop's phase margin) collects the checks that
evidence it over the envelope (every grid point, every day, every case); its worst value
is that of its worst check, where it occurs is that check's operating point or case (the
part of its name before the first ``": "``) and its section, and it passes when every one
of its checks passes. The IDs come from a fixed rule table (:data:`RULES`), so they do
not change from run to run or between ``--quick`` and the full report; a check no rule
names is filed under its section's catch-all ID (``<SECTION KEY>-X``, also stable), so
nothing is dropped.

Which check is the worst: a failed check before any passed one; among those, the
smallest margin to its limit relative to the limit (``<=``: ``(limit - value) /
|limit|``, ``>=``: ``(value - limit) / |limit|``, ``in [lo, hi]``: the distance to the
nearer bound over the interval's width); a check without a value (a yes/no check) has no
margin and ranks after the numeric ones of the same outcome. With one limit for the whole
group (the usual case) this is the largest value of a ``<=`` requirement and the
smallest of a ``>=`` one.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from .results import Check, Section

__all__ = ["Requirement", "RULES", "requirements", "check_location", "section_slug"]


def section_slug(key: str) -> str:
    """The HTML id of a section (the report writer's anchor for ``key``)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", key).strip("_") or "x"


@dataclass(frozen=True)
class Rule:
    """``id`` (``{L}`` is the loop's name, upper case), what it requires, where it looks
    (a regular expression on the innermost section key) and what it matches (a regular
    expression searched in the check's name)."""

    id: str
    title: str
    section: str
    check: str


_LOOP = r"loop_(?P<loop>[a-z0-9]+)"

#: The rule table: the first rule whose section and check expressions match files the
#: check. Append new rules at the end of their family; never renumber one.
RULES: tuple[Rule, ...] = (
    # ---- position loops: linear design (nominal point and every schedule grid point)
    Rule("{L}-ST-1", "{L} loop: closed loop stable", _LOOP, r"spec (closed loop )?stable\b"),
    Rule("{L}-BW-1", "{L} loop: closed-loop bandwidth", _LOOP, r"spec bandwidth\b"),
    Rule("{L}-PM-1", "{L} loop: phase margin", _LOOP, r"spec phase[ _]margin"),
    Rule("{L}-GM-1", "{L} loop: gain margin", _LOOP, r"spec gain[ _]margin"),
    Rule("{L}-DM-1", "{L} loop: disk margin", _LOOP, r"spec disk[ _]margin"),
    Rule("{L}-OS-1", "{L} loop: step overshoot (linear)", _LOOP, r"spec overshoot"),
    Rule("{L}-SSE-1", "{L} loop: steady-state error (linear)", _LOOP,
         r"spec steady[-_]state[ _]error"),
    Rule("{L}-LD-1", "{L} loop: load-force error (linear)", _LOOP,
         r"spec load(-force|_)[ _]?error"),
    Rule("{L}-SPEC-1", "{L} loop: other design specs", _LOOP, r"spec \w"),
    Rule("{L}-SCH-1", "{L} schedule: specs met at every grid point", _LOOP,
         r"specs met at every grid point"),
    Rule("{L}-SCH-2", "{L} schedule: gains smooth between neighbours", _LOOP,
         r"smoothness of"),
    # ---- position loops: nonlinear plant under the sampled ECU
    Rule("{L}-NL-1", "{L} nonlinear small steps: rise time within 10 % of linear", _LOOP,
         r"rise time .*vs linear"),
    Rule("{L}-NL-2", "{L} nonlinear small steps: settling time within 10 % of linear",
         _LOOP, r"settling time .*vs linear"),
    Rule("{L}-NL-3", "{L} nonlinear small steps: overshoot close to linear", _LOOP,
         r"overshoot, nonlinear - linear"),
    Rule("{L}-NL-4", "{L} nonlinear small steps: steady-state error", _LOOP,
         r"steady-state error \(nonlinear"),
    Rule("{L}-LS-1", "{L} full move: final error", _LOOP, r"full move.*final error"),
    Rule("{L}-LS-2", "{L} full move: overshoot with anti-windup", _LOOP,
         r"full move: overshoot"),
    Rule("{L}-LS-3", "{L} full move: current saturation (reported)", _LOOP,
         r"full move: current saturated"),
    Rule("{L}-DIST-1", "{L} supply-pressure drop: peak position deviation", _LOOP,
         r"supply .*peak deviation"),
    Rule("{L}-DIST-2", "{L} load-force step: peak position deviation", _LOOP,
         r"load step .*peak deviation"),
    Rule("{L}-DIST-3", "{L} load-force step: residual error", _LOOP,
         r"load step .*residual error"),
    Rule("{L}-DIST-4", "{L} pump-speed change: peak valve deviation", _LOOP,
         r"pump speed .*peak .*deviation"),
    Rule("{L}-DIST-5", "{L} pump-speed change: metered-flow change", _LOOP,
         r"pump speed .*flow change"),
    # ---- engine governor (load acceptance, with and without limiters)
    Rule("GOV-DR-1", "Governor: PT speed droop on load acceptance", r"engine_load",
         r"PT speed droop"),
    Rule("GOV-OS-1", "Governor: PT speed overshoot on load rejection", r"engine_load",
         r"PT speed overshoot"),
    Rule("GOV-RC-1", "Governor: recovery to the speed band", r"engine_load", r"recovery to"),
    Rule("GOV-TIT-1", "Governor: TIT below its limit", r"engine_load", r"TIT peak"),
    Rule("GOV-HP-1", "Governor: HP speed below its limit", r"engine_load", r"HP speed peak"),
    Rule("GOV-NUM-1", "Governor: simulation finite (no NaN)", r"engine_load", r"NaN"),
    Rule("GOV-SG-1", "Governor: no surge", r"engine_load", r"surge flag"),
    # ---- TIT limiter
    Rule("LIM-TIT-1", "TIT limiter: TIT peak near the lowered limit", r"engine_limiter",
         r"TIT peak (within|above)"),
    Rule("LIM-TIT-2", "TIT limiter: engaged (selected)", r"engine_limiter",
         r"TIT limiter selected"),
    Rule("LIM-TIT-3", "TIT limiter: TIT held at the limit", r"engine_limiter",
         r"TIT held at the limit"),
    Rule("LIM-TIT-4", "TIT limiter: power limited by TIT", r"engine_limiter",
         r"PT speed below the reference"),
    # ---- protection transients (acceleration / deceleration schedules, load dump)
    Rule("PROT-FS-1", "Protection: fuel flow within the acceleration schedule",
         r"engine_protection", r"within the acceleration schedule"),
    Rule("PROT-TIT-1", "Protection: TIT below its limit", r"engine_protection", r"TIT peak"),
    Rule("PROT-NUM-1", "Protection: simulation finite (no NaN)", r"engine_protection",
         r"no NaN"),
    Rule("PROT-SM-1", "Protection: HPC surge margin above its requirement",
         r"engine_protection", r"HPC surge margin"),
    Rule("PROT-SM-2", "Protection: LPC surge margin above its requirement",
         r"engine_protection", r"LPC surge margin"),
    Rule("PROT-SEL-1", "Protection: acceleration / deceleration schedule engaged",
         r"engine_protection", r"schedule selected"),
    Rule("PROT-ACC-1", "Protection: acceleration time to 95 % power", r"engine_protection",
         r"time to 95 %"),
    Rule("PROT-FO-1", "Protection: fuel-air ratio above flameout", r"engine_protection",
         r"fuel-air ratio above flameout"),
    Rule("PROT-FO-2", "Protection: no flameout", r"engine_protection", r"flameout flag"),
    Rule("PROT-REV-1", "Protection: no reverse rotation", r"engine_protection",
         r"reverse rotation"),
    Rule("PROT-IDLE-1", "Protection: HP speed above idle on deceleration",
         r"engine_protection", r"above 95 % of its idle"),
    Rule("PROT-OS-1", "Protection: PT overspeed on load dump", r"engine_protection",
         r"overspeed limit"),
    Rule("PROT-RC-1", "Protection: PT speed back to its reference after the dump",
         r"engine_protection", r"back within"),
    # ---- engine open loop: effect of fuel and of air flow
    Rule("ENG-FUEL-1", "Fuel steps: spool and PT time constants", r"engine_fuel",
         r"time constant"),
    Rule("ENG-FUEL-2", "Fuel steps: responses in the expected direction", r"engine_fuel",
         r"(rises|falls)$"),
    Rule("ENG-FUEL-3", "Fuel steps: TIT response time", r"engine_fuel", r"TIT response time"),
    Rule("ENG-AIR-1", "Vane steps: no surge", r"engine_air", r"surge flag"),
    Rule("ENG-AIR-2", "Vane steps: sensitivities of the expected sign", r"engine_air",
         r"^sign of"),
    Rule("ENG-AIR-3", "Vane steps: power held by the governor", r"engine_air",
         r"power held"),
    # ---- engine transients on the coupled plant, over the days
    Rule("ENG-TR-RUN-1", "Transients: steady states trimmed and runs completed",
         r"transient_", r"(steady states trimmed|run completed)"),
    Rule("ENG-TR-DOM-1", "Transients: stay in the physical domain", r"transient_",
         r"physical domain"),
    Rule("ENG-TR-SM-1", "Transients: LPC surge margin above its requirement", r"transient_",
         r"LPC surge margin"),
    Rule("ENG-TR-SM-2", "Transients: HPC surge margin above its requirement", r"transient_",
         r"HPC surge margin"),
    Rule("ENG-TR-TIT-1", "Transients: TIT below the transient limit", r"transient_",
         r"TIT peak"),
    Rule("ENG-TR-HP-1", "Transients: HP speed below its limit", r"transient_",
         r"HP speed peak"),
    Rule("ENG-TR-ACC-1", "Transients: idle -> maximum time to 95 % power", r"transient_",
         r"time to 95 % power"),
    Rule("ENG-TR-FO-1", "Transients: no flameout", r"transient_", r"flameout"),
    Rule("ENG-TR-REV-1", "Transients: no reverse rotation", r"transient_",
         r"reverse rotation|never negative"),
    Rule("ENG-TR-IDLE-1", "Transients: HP speed above ground idle", r"transient_",
         r"above its ground idle"),
    Rule("ENG-TR-OS-1", "Transients: PT overspeed peak", r"transient_", r"PT overspeed"),
    Rule("ENG-TR-DR-1", "Transients: PT speed droop on load acceptance", r"transient_",
         r"PT speed droop"),
    Rule("ENG-TR-RC-1", "Transients: recovery to the speed band", r"transient_",
         r"recovery to"),
    # ---- seed reproduction: one requirement per figure (its claims)
    Rule("SEED-FIG2-1", "Seed Fig 2: HPC pressure ratio against air-fuel ratio", r"^fig2$",
         r"."),
    Rule("SEED-FIG3-1", "Seed Fig 3: shaft power against air-fuel ratio", r"^fig3$", r"."),
    Rule("SEED-FIG10-1", "Seed Fig 10: FCU metered-flow step", r"^fig10$", r"."),
    Rule("SEED-FIG13-1", "Seed Fig 13: EHSA open-loop current steps", r"^fig13$", r"."),
    Rule("SEED-FIG16-1", "Seed Fig 16: EHSA speed near the null current", r"^fig16$", r"."),
    Rule("SEED-FIG17-1", "Seed Fig 17: EHSA at two supply pressures", r"^fig17$", r"."),
    Rule("SEED-FIG18-1", "Seed Figs 18-19: EHSA steps from the null", r"^fig18_19$", r"."),
    # ---- measured data
    Rule("DATA-FIT-1", "Measured data: the fit lowers the cost", r"^data$", r"fit: cost"),
    # ---- robustness (turboctl report --robust N: validation.robust.robust_sections)
    Rule("{L}-ROB-1", "{L} loop: overall yield over the uncertainty (Monte Carlo)",
         r"robust_(?P<loop>[a-z0-9]+)", r"overall yield"),
    Rule("{L}-ROB-2", "{L} loop: specs met at the worst case over the uncertainty box",
         r"robust_(?P<loop>[a-z0-9]+)", r"worst case over the box"),
)


@dataclass
class Requirement:
    """One requirement and its evidence: the checks filed under it."""

    id: str
    title: str
    checks: list = field(default_factory=list)   # [(Check, section key, section title)]

    @property
    def passed(self) -> bool:
        return all(c.passed for c, _k, _t in self.checks)

    @property
    def n_failed(self) -> int:
        return sum(not c.passed for c, _k, _t in self.checks)

    @property
    def worst(self) -> tuple[Check, str, str]:
        """``(check, section key, section title)`` of the worst check (module docstring)."""
        return min(self.checks, key=lambda item: _rank(item[0]))

    @property
    def anchor(self) -> str:
        """The HTML id of the worst check's section (the evidence)."""
        return section_slug(self.worst[1])

    def as_dict(self) -> dict:
        c, key, title = self.worst
        limits = {(str(x.relation), str(x.limit)) for x, _k, _t in self.checks
                  if x.limit is not None}
        worst = c.as_dict()
        return {"id": self.id, "title": self.title, "passed": self.passed,
                "n_checks": len(self.checks), "n_failed": self.n_failed,
                "worst": {"check": c.name, "value": worst["value"],
                          **({"reason": worst["reason"]} if "reason" in worst else {}),
                          "limit": worst["limit"], "relation": c.relation, "unit": c.unit,
                          "passed": bool(c.passed), "where": check_location(c.name, title),
                          "section": key, "anchor": section_slug(key)},
                "limit_varies": len(limits) > 1}


def check_location(name: str, section_title: str = "") -> str:
    """Where a check was made: the operating point or case its name starts with (before
    the first ``": "``), else the section's title."""
    head, sep, _rest = name.partition(": ")
    if sep and not head.startswith(("spec ", "schedule ")):
        return head
    return section_title


def _margin(c: Check) -> float | None:
    """The check's relative margin to its limit (negative: violated); None without one."""
    if c.value is None or c.limit is None:
        return None
    v = float(c.value)
    if c.relation in ("<=", "max"):
        lim = float(c.limit)
        return (lim - v) / (abs(lim) or 1.0)
    if c.relation in (">=", "min", "required"):
        lim = float(c.limit)
        return (v - lim) / (abs(lim) or 1.0)
    if c.relation == "in":
        bounds = re.findall(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?", str(c.limit))
        if len(bounds) == 2:
            lo, hi = map(float, bounds)
            return min(v - lo, hi - v) / ((hi - lo) or 1.0)
    return None


def _rank(c: Check) -> tuple:
    m = _margin(c)
    return (bool(c.passed), m is None, m if m is not None else math.inf)


def _walk(section: Section):
    for c in section.checks:
        yield c, section.key, section.title
    for sub in section.subsections:
        yield from _walk(sub)


def _file(check: Check, key: str) -> tuple[str, str]:
    for rule in RULES:
        m = re.search(rule.section, key)
        if m and re.search(rule.check, check.name):
            loop = m.groupdict().get("loop") or ""
            return rule.id.format(L=loop.upper()), rule.title.format(L=loop.upper())
    return f"{section_slug(key).upper().replace('_', '-')}-X", f"Other checks of {key}"


def requirements(sections: list[Section]) -> list[Requirement]:
    """Every check of ``sections`` filed under its requirement, in the order of first
    appearance (the report's order)."""
    out: dict[str, Requirement] = {}
    for top in sections:
        for check, key, title in _walk(top):
            rid, rtitle = _file(check, key)
            out.setdefault(rid, Requirement(rid, rtitle)).checks.append((check, key, title))
    return list(out.values())
