"""Steady-state studies of the engine: seed Figs 2 and 3 and a part-load operating line.

Every point is a trimmed steady state of the engine plant (:func:`linearize.trim` on the
plant's exact graph), reached by continuation from the design point (each trim starts
from the previous point). The command line shows them (``turboctl static --plant engine
--study fig2``) and the report includes Figs 2-3; both read :data:`STUDIES`.

- **Figs 2-3** (HPC pressure ratio and output shaft power against air-fuel ratio at the
  constant HP rotor speed 44,500 rpm, TIT limit 2200 K marked): at each air-fuel ratio
  the trim fixes the HP speed (44,500 rpm), the PT speed (22,500 rpm, i.e. 3000 rpm at
  the output shaft: a speed-governed load) and the air-fuel ratio (an output
  equation), and solves for the fuel flow, the PTS angle (which holds the gas generator
  at constant speed by shifting expansion between the gas generator turbines and the
  PT) and the load torque, with the IGV at its nominal angle. Points where the PTS
  angle leaves its actuator's +-20 deg are kept but marked.
- **Operating line**: PT speed fixed (3000 rpm output), output shaft power fixed at
  10-100 % of 1118.5 kW, fuel flow and load torque solved, IGV and PTS nominal.
- **Operating line across the ambient days** (:func:`ambient_operating_lines`): at each
  day (:data:`plants.atmosphere.ENVELOPE_DAYS`: -30 C, ISA, +50 C at sea level, ISA at
  3000 m) from ground idle to the maximum (rated power, or the rating TIT or the HP-speed
  limit, whichever comes first), in corrected parameters, with the collapse onto the
  ISA day's corrected line checked (``turboctl static --plant engine --study
  operating-line --day hot``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from matplotlib.figure import Figure

import plants
from linearize import ground_idle, trim
from linearize.errors import TrimError
from plants.atmosphere import ENVELOPE_DAYS, ambient_day
from plants.errors import TurboctlError

from .results import check_between, check_ge, check_le, check_true

__all__ = ["EngineStudy", "afr_sweep", "fig2", "fig3", "operating_line",
           "ambient_operating_lines", "corrected_line_deviation", "corrected_governor_days",
           "day_operating_line", "STUDIES", "AMBIENT_STUDIES"]

RPM = math.pi / 30.0
HP_SPEED = 44500 * RPM
PT_SPEED = 22500 * RPM
RATED_POWER = 1118.5e3
PTS_RANGE = math.radians(20.0)


@dataclass
class EngineStudy:
    """A steady-state study: rows of trimmed points, checks and a figure.

    Attributes
    ----------
    key, title, text : str
    table : list of dict
        One row per trimmed point, display units in the keys.
    checks : list of validation.results.Check
    """

    key: str
    title: str
    text: str
    table: list[dict]
    checks: list = field(default_factory=list)
    _draw: object = None

    def column(self, name: str) -> np.ndarray:
        return np.array([row[name] for row in self.table], dtype=float)

    def figure(self, fig=None):
        """Draw the study into ``fig`` (a matplotlib Figure; a new one if None) and
        return it."""
        if fig is None:
            fig = Figure(figsize=(7, 5))
        self._draw(self, fig)
        return fig


def _sweep_point(op, free_angle: str, tit_limit: float) -> dict:
    return {
        "air_fuel_ratio": op.output("air_fuel_ratio"),
        "hpc_pressure_ratio": op.output("hpc_pressure_ratio"),
        "overall_pressure_ratio": op.output("overall_pressure_ratio"),
        "shaft_power [kW]": op.output("shaft_power") / 1e3,
        "tit [K]": op.output("tit"),
        "fuel_flow [kg/h]": op.output("fuel_flow") * 3600.0,
        "air_flow [kg/s]": op.output("air_flow"),
        f"{free_angle} [deg]": math.degrees(op.input(free_angle)),
        "lp_speed [rpm]": op.state("lp_speed") / RPM,
        "hp_speed [rpm]": op.state("hp_speed") / RPM,
        "sfc [kg/kWh]": op.output("sfc") * 3.6e6,
        "hpc_surge_margin": op.output("hpc_surge_margin"),
        "lpc_surge_margin": op.output("lpc_surge_margin"),
        "tit_over_limit": bool(op.output("tit") > tit_limit),
        "pts_in_range": bool(abs(op.input("pts_angle")) <= PTS_RANGE + 1e-12),
    }


AFR_SWEEP_TEXT = (
    "Each point is a trimmed steady state at constant HP rotor speed 44,500 rpm and PT "
    "speed 22,500 rpm (3000 rpm output, a speed-governed load), with the air-fuel ratio "
    "fixed as an output equation; the trim solves for fuel flow, PTS angle (which holds "
    "the gas generator speed by shifting expansion between its turbines and the PT) and "
    "load torque, the IGV at its nominal angle, continuing from the design point in steps "
    "of 1 in AFR. Open circles: the PTS angle is beyond its actuator's +-20 deg. The "
    "dashed line marks the seed's TIT limit 2200 K.")

_SWEEPS: dict = {}
_DEFAULT: list = []


def _engine(plant):
    """The given plant, or the shipped engine (loaded once, so Figs 2 and 3 share a sweep)."""
    if plant is not None:
        return plant
    if not _DEFAULT:
        _DEFAULT.append(plants.load("engine"))
    return _DEFAULT[0]


def afr_sweep(plant=None, afr_low: float = 21.0, afr_high: float = 60.0,
              step: float = 1.0) -> list[dict]:
    """Trimmed points at constant HP speed over a range of air-fuel ratios (Figs 2-3).

    Returns the rows sorted by air-fuel ratio; a branch of the continuation stops where
    the trim fails (the message is kept in the last row of that branch as ``note``).
    """
    plant = _engine(plant)
    key = (id(plant), afr_low, afr_high, step)
    if key in _SWEEPS:
        return _SWEEPS[key]
    design = trim(plant)
    fix = {"hp_speed": HP_SPEED, "pt_speed": PT_SPEED}
    free = ["fuel_flow", "pts_angle", "load_torque"]
    start = trim(plant, fix=dict(fix, air_fuel_ratio=round(design.output("air_fuel_ratio"))),
                 free=free, initial=design, bounds={"pts_angle": (-1.0, 1.0)})
    limit = float(plant.params.tit_limit)
    rows = []
    a0 = round(design.output("air_fuel_ratio"))
    rows.append(_sweep_point(start, "pts_angle", limit))

    def solve(afr, initial):
        return trim(plant, fix=dict(fix, air_fuel_ratio=afr), free=free, initial=initial,
                    bounds={"pts_angle": (-1.0, 1.0)})

    for direction in (-1, 1):
        points = [(a0, start)]
        a = a0 + direction * step
        while afr_low - 1e-9 <= a <= afr_high + 1e-9:
            try:
                op = _continue(solve, points, a)
            except TrimError as exc:
                rows[-1]["note"] = f"continuation stopped at AFR {a:g}: {exc}"
                break
            points.append((a, op))
            rows.append(_sweep_point(op, "pts_angle", limit))
            a += direction * step
    rows.sort(key=lambda r: r["air_fuel_ratio"])
    _SWEEPS[key] = rows
    return rows


def _continue(solve, points, target, halvings: int = 3):
    """One continuation step to ``target``: a secant predictor through the last two
    points, the trim as corrector; on failure the step is halved (up to ``halvings``
    times) through intermediate points."""
    def predict(a):
        (a1, p1), = points[-1:]
        if len(points) < 2:
            return p1
        a0, p0 = points[-2]
        w = (a - a1) / (a1 - a0)
        return (p1.states + w * (p1.states - p0.states),
                p1.inputs + w * (p1.inputs - p0.inputs))

    try:
        return solve(target, predict(target))
    except TrimError:
        if halvings == 0:
            raise
    mid = 0.5 * (points[-1][0] + target)
    op_mid = _continue(solve, points, mid, halvings - 1)
    return _continue(solve, points + [(mid, op_mid)], target, halvings - 1)


def _afr_at_tit_limit(rows, limit):
    afr = np.array([r["air_fuel_ratio"] for r in rows])
    tit = np.array([r["tit [K]"] for r in rows])
    if tit.max() < limit or tit.min() > limit:
        return None
    order = np.argsort(tit)
    return float(np.interp(limit, tit[order], afr[order]))


def _afr_figure(ycol, ylabel, title):
    def draw(study, fig):
        rows = study.table
        afr = study.column("air_fuel_ratio")
        y = study.column(ycol)
        ok = np.array([r["pts_in_range"] for r in rows])
        ax = fig.add_subplot(111)
        ax.plot(afr, y, "-", color="C0", label="trimmed, PTS within +-20 deg")
        ax.plot(afr[~ok], y[~ok], "o", mfc="none", color="C1",
                label="PTS beyond its +-20 deg stroke")
        limit_afr = study.limit_afr
        if limit_afr is not None:
            ax.axvline(limit_afr, color="C3", ls="--",
                       label=f"TIT = {study.tit_limit:.0f} K (AFR {limit_afr:.1f})")
        design = study.design
        ax.plot([design["air_fuel_ratio"]], [design[ycol]], "ks",
                label="design point (TIT 1463 K)")
        ax.set_xlabel("air-fuel ratio [-]")
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    return draw


def _afr_study(key, ycol, ylabel, title, plant):
    plant = _engine(plant)
    rows = afr_sweep(plant)
    limit = float(plant.params.tit_limit)
    limit_afr = _afr_at_tit_limit(rows, limit)
    design = trim(plant)
    design_row = _sweep_point(design, "pts_angle", limit)
    below = [r for r in rows if r["tit [K]"] <= limit]
    y = np.array([r[ycol] for r in below])
    afr = np.array([r["air_fuel_ratio"] for r in below])
    order = np.argsort(afr)
    monotone = bool(np.all(np.diff(y[order]) < 0))
    checks = [
        check_true(f"{ycol} rises as the air-fuel ratio falls (TIT <= {limit:.0f} K)",
                   monotone),
        check_true("TIT limit reached inside the sweep", limit_afr is not None,
                   f"AFR at the limit: {limit_afr:.2f}" if limit_afr else ""),
        check_between("HP speed held at 44,500 rpm",
                      max(abs(r["hp_speed [rpm]"] - 44500) for r in rows), 0.0, 1.0, "rpm"),
    ]
    if key == "fig2":
        # richer at constant speed: the HPC climbs its speed line toward the stall line
        sm = np.array([r["hpc_surge_margin"] for r in below])[order]
        checks.append(check_true(
            f"HPC surge margin falls as the air-fuel ratio falls (TIT <= {limit:.0f} K)",
            bool(np.all(np.diff(sm) > 0)),
            f"margin {sm[-1]:.3f} at AFR {afr[order][-1]:g}, {sm[0]:.3f} at AFR "
            f"{afr[order][0]:g}"))
    study = EngineStudy(key, title, AFR_SWEEP_TEXT, rows, checks,
                        _afr_figure(ycol, ylabel, title))
    study.limit_afr = limit_afr
    study.tit_limit = limit
    study.design = design_row
    return study


def fig2(plant=None) -> EngineStudy:
    """Seed Fig 2: HPC pressure ratio against air-fuel ratio at HP speed 44,500 rpm."""
    return _afr_study("fig2", "hpc_pressure_ratio", "HPC pressure ratio p2/px [-]",
                      "Fig 2: HPC pressure ratio at 44,500 rpm", plant)


def fig3(plant=None) -> EngineStudy:
    """Seed Fig 3: output shaft power against air-fuel ratio at HP speed 44,500 rpm."""
    return _afr_study("fig3", "shaft_power [kW]", "output shaft power [kW]",
                      "Fig 3: output shaft power at 44,500 rpm", plant)


def _operating_line_figure(study, fig):
    p = study.column("power fraction [%]")
    panels = [("sfc [kg/kWh]", "SFC [kg/kWh]"), ("tit [K]", "TIT [K]"),
              (("hp_speed [rpm]", "lp_speed [rpm]"), "spool speed [rpm]"),
              ("overall_pressure_ratio", "overall pressure ratio [-]")]
    for k, (col, label) in enumerate(panels):
        ax = fig.add_subplot(2, 2, k + 1)
        for c in (col if isinstance(col, tuple) else (col,)):
            ax.plot(p, study.column(c), "-o", ms=3, label=c.split(" ")[0])
        ax.set_xlabel("output power [% of 1118.5 kW]")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        if isinstance(col, tuple):
            ax.legend(fontsize="small")
    fig.suptitle("Part-load operating line (PT at 3000 rpm output, IGV and PTS nominal)")
    fig.tight_layout()


def operating_line(plant=None, fractions=None, step: float = 0.025) -> EngineStudy:
    """Part-load operating line from 100 % down to 10 % of rated power.

    Each point: PT speed fixed at 22,500 rpm (3000 rpm output), output power fixed,
    fuel flow and load torque solved, IGV and PTS at their nominal angles. The trims
    step down by ``step`` (continuation); the table keeps the ``fractions``.
    """
    plant = _engine(plant)
    fractions = fractions or [1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1]
    keep = {round(f, 6) for f in fractions}
    lowest = min(fractions)
    n = int(round((1.0 - lowest) / step))
    path = sorted({round(1.0 - k * step, 6) for k in range(n + 1)} | keep, reverse=True)
    op = trim(plant)
    rows = []
    for frac in path:
        op = trim(plant, fix={"pt_speed": PT_SPEED, "shaft_power": frac * RATED_POWER},
                  free=["fuel_flow", "load_torque"], initial=op)
        if frac in keep:
            rows.append({
                "power fraction [%]": 100 * frac,
                "shaft_power [kW]": op.output("shaft_power") / 1e3,
                "fuel_flow [kg/h]": op.output("fuel_flow") * 3600,
                "sfc [kg/kWh]": op.output("sfc") * 3.6e6,
                "thermal_efficiency": op.output("thermal_efficiency"),
                "tit [K]": op.output("tit"),
                "hp_speed [rpm]": op.state("hp_speed") / RPM,
                "lp_speed [rpm]": op.state("lp_speed") / RPM,
                "pt_speed [rpm]": op.state("pt_speed") / RPM,
                "overall_pressure_ratio": op.output("overall_pressure_ratio"),
                "air_flow [kg/s]": op.output("air_flow"),
                "lpc_surge_margin": op.output("lpc_surge_margin"),
                "hpc_surge_margin": op.output("hpc_surge_margin"),
            })
    sfc = np.array([r["sfc [kg/kWh]"] for r in rows])
    tit = np.array([r["tit [K]"] for r in rows])
    checks = [
        check_true("SFC rises as power falls", bool(np.all(np.diff(sfc) > 0))),
        check_true("TIT falls with power", bool(np.all(np.diff(tit) < 0))),
        check_true("no surge-side point on the line",
                   all(min(r["lpc_surge_margin"], r["hpc_surge_margin"]) > 0 for r in rows)),
    ]
    return EngineStudy("operating-line", "Part-load operating line 10-100 %",
                       operating_line.__doc__.split("\n\n")[1].strip(), rows, checks,
                       _operating_line_figure)


STUDIES = {"fig2": fig2, "fig3": fig3, "operating-line": operating_line}


# ------------------------------------------------------- the line across the ambient days
#: TIT of the maximum rating [K]: the calibrated design point's 1190 C at rated power on
#: the ISA day. The engine is flat-rated: its maximum holds this TIT where rated power
#: would need more (a hot or high day); the seed's 2200 K (``tit_limit``) is the
#: manufacturer's absolute maximum, the limiters' transient limit, not a rating.
RATING_TIT = 1463.15
#: the gas generator's corrected quantities whose collapse onto the ISA line is checked
GAS_GENERATOR_COLUMNS = ("fuel_flow_corrected [kg/h]", "air_flow_corrected [kg/s]",
                         "tit_corrected [K]")
POWER_COLUMN = "shaft_power_corrected [kW]"
#: largest accepted relative deviation from the ISA day's corrected line at the same
#: corrected HP speed. Corrected parameters collapse exactly only for a perfect gas of
#: constant gamma with every power scaling with the flow; the engine has variable c_p
#: (the cold day's compressor gas has another gamma) and a fixed 65 kW accessory draw on
#: the HP spool, which at 3000 m (delta 0.69) is a larger share of the corrected power.
#: Measured (docs/plants/engine.md, Ambient and corrected parameters): air flow within
#: 1.4 %, corrected TIT within 3.6 %, fuel flow within 6.6 %, corrected power at the ISA
#: line's corrected PT speed within 10 %
COLLAPSE_TOLERANCE = 0.12
_LINE_FRACTIONS = tuple(round(0.1 * k, 6) for k in range(2, 11))


def _corrected_row(day, label, limit, op) -> dict:
    return {
        "day": day.name,
        "ambient [C]": day.temperature - 273.15,
        "altitude [m]": day.altitude,
        "point": label,
        "limit": limit,
        "shaft_power [kW]": op.output("shaft_power") / 1e3,
        "power fraction [%]": 100.0 * op.output("shaft_power") / RATED_POWER,
        "hp_speed [rpm]": op.output("hp_speed") / RPM,
        "hp_speed_corrected [rpm]": op.output("hp_speed_corrected") / RPM,
        "pt_speed [rpm]": op.output("pt_speed") / RPM,
        "pt_speed_corrected [rpm]": op.output("pt_speed_corrected") / RPM,
        "tit [K]": op.output("tit"),
        "fuel_flow [kg/h]": op.output("fuel_flow") * 3600.0,
        "sfc [kg/kWh]": op.output("sfc") * 3.6e6,
        "shaft_power_corrected [kW]": op.output("shaft_power_corrected") / 1e3,
        "fuel_flow_corrected [kg/h]": op.output("fuel_flow_corrected") * 3600.0,
        "air_flow_corrected [kg/s]": op.output("air_flow_corrected"),
        "tit_corrected [K]": op.output("tit_corrected"),
        "hpc_surge_margin": op.output("hpc_surge_margin"),
        "lpc_surge_margin": op.output("lpc_surge_margin"),
        "flameout": op.output("flameout"),
    }


def _maximum(plant, amb, below, over, tit_limit, hp_limit):
    """The first limit above the last in-limit point ``below``: each limit the point
    ``over`` (the next one) exceeds is trimmed (TIT or HP speed held at its limit, PT
    held); the one of lower power is reached first."""
    found = []
    for name, signal, limit in (("TIT", "tit", tit_limit), ("HP speed", "hp_speed", hp_limit)):
        if over.output(signal) <= limit:
            continue
        try:
            op = trim(plant, fix={**amb, "pt_speed": PT_SPEED, signal: limit},
                      free=["fuel_flow", "load_torque"], initial=below)
        except TurboctlError:
            continue
        found.append((op.output("shaft_power"), name, op))
    if not found:
        raise TrimError(f"the limit above {below.output('shaft_power') / 1e3:.0f} kW could "
                        f"not be trimmed")
    return min(found, key=lambda f: f[0])[1:]


def day_operating_line(plant, day, *, tit_limit: float = RATING_TIT,
                       hp_limit: float | None = None, fractions=_LINE_FRACTIONS,
                       beyond: bool = False) -> list[dict]:
    """One day's line: ground idle (HP and PT speeds at their idle values), then the PT
    held at rated speed at ``fractions`` of the rated (ISA sea level) power up to the
    maximum: rated power, or the first of the TIT (``tit_limit``) and HP-speed
    (``hp_limit``, default the plant's ``hp_speed_limit``) limits. Each point is one
    :func:`linearize.trim`; the first starts from the ISA design point (the ambient and
    power targets are reached by the trim's own continuation), the others from the
    previous point. ``beyond``: keep trimming past the limits (a reference line).

    Raises
    ------
    TrimError (or another TurboctlError)
        A point that does not trim.
    """
    hp_limit = float(plant.params.hp_speed_limit) if hp_limit is None else hp_limit
    amb = day.inputs()
    rows = [_corrected_row(day, "ground idle", "", ground_idle(plant, fix=amb))]
    op = None
    for frac in fractions:
        nxt = trim(plant, fix={**amb, "pt_speed": PT_SPEED, "shaft_power": frac * RATED_POWER},
                   free=["fuel_flow", "load_torque"], initial=op)
        # 0.01 % (0.15 K) of slack: the ISA day's rated point is at the rating TIT itself
        over = (nxt.output("tit") > tit_limit * (1 + 1e-4)
                or nxt.output("hp_speed") > hp_limit * (1 + 1e-9))
        if over and not beyond:
            if op is None:
                raise TrimError(f"the line's first point ({100 * frac:.0f} % power) is "
                                f"already beyond the TIT or HP-speed limit")
            name, top = _maximum(plant, amb, op, nxt, tit_limit, hp_limit)
            rows.append(_corrected_row(day, "maximum", name, top))
            return rows
        op = nxt
        rows.append(_corrected_row(day, f"{100 * frac:.0f} %", "", op))
    if not beyond:
        rows[-1]["point"], rows[-1]["limit"] = "maximum", "rated power"
    return rows


def corrected_line_deviation(rows, reference, column) -> tuple[float, int]:
    """Largest relative deviation of ``column`` in ``rows`` from the ``reference`` line
    (rows of the ISA day), both against corrected HP speed, interpolated linearly in the
    reference; only the PT-held points (not idle) inside the reference's speed range
    count. Returns ``(deviation, points compared)``."""
    ref = [r for r in reference if r["point"] != "ground idle"]
    x = np.array([r["hp_speed_corrected [rpm]"] for r in ref])
    y = np.array([r[column] for r in ref])
    order = np.argsort(x)
    x, y = x[order], y[order]
    worst, n = 0.0, 0
    for r in rows:
        xc = r["hp_speed_corrected [rpm]"]
        if r["point"] == "ground idle" or not x[0] <= xc <= x[-1]:
            continue
        y_ref = float(np.interp(xc, x, y))
        worst = max(worst, abs(r[column] / y_ref - 1.0))
        n += 1
    return worst, n


def _deviation_column(line, reference, column, label):
    """Each PT-held row of ``line`` gains ``label``: its relative deviation [%] from the
    ``reference`` line in ``column`` at the same corrected HP speed (None outside it)."""
    for r in line:
        dev, n = corrected_line_deviation([r], reference, column)
        r[label] = 100.0 * dev if n else None


def _collapse_checks(plant, day, line, reference, tolerance) -> list:
    """The day's corrected line against the ISA reference: the gas generator's corrected
    quantities as trimmed; the corrected power both as trimmed (a column, for the record:
    the PT runs at another corrected speed) and re-trimmed at the same HP speed with the
    PT at the reference's corrected speed (checked)."""
    checks = []
    for col in GAS_GENERATOR_COLUMNS:
        dev, n = corrected_line_deviation(line, reference, col)
        checks.append(check_between(
            f"{day.name}: {col.split(' [')[0]} on the ISA corrected line", dev, 0.0,
            tolerance, "", f"largest relative deviation over {n} points at the same "
            f"corrected HP speed"))
    _deviation_column(line, reference, POWER_COLUMN, "power deviation [%]")
    pt_corrected = PT_SPEED * math.sqrt(day.temperature / 288.15)
    op, retrimmed = None, []
    try:
        for r in line:
            if r["point"] == "ground idle":
                continue
            op = trim(plant, fix={**day.inputs(), "hp_speed": r["hp_speed [rpm]"] * RPM,
                                  "pt_speed": pt_corrected},
                      free=["fuel_flow", "load_torque"], initial=op)
            retrimmed.append((r, _corrected_row(day, r["point"], "", op)))
    except TurboctlError as exc:
        return checks + [check_true(f"{day.name}: corrected shaft power at the ISA "
                                    f"line's corrected PT speed", False,
                                    f"{type(exc).__name__}: {exc}")]
    for r, q in retrimmed:
        dev, n = corrected_line_deviation([q], reference, POWER_COLUMN)
        r["power deviation at corrected PT speed [%]"] = 100.0 * dev if n else None
    dev, n = corrected_line_deviation([q for _, q in retrimmed], reference, POWER_COLUMN)
    held = max([0.0] + [r["power deviation [%]"] or 0.0 for r in line])
    checks.append(check_between(
        f"{day.name}: corrected shaft power on the ISA corrected line (PT at "
        f"{pt_corrected / RPM:.0f} rpm, the reference's corrected PT speed)", dev, 0.0,
        tolerance, "", f"largest relative deviation over {n} points; with the PT held at "
        f"22,500 rpm instead: {held:.1f} %"))
    return checks


def _ambient_figure(study, fig):
    panels = [("shaft_power_corrected [kW]", "corrected shaft power [kW]"),
              ("fuel_flow_corrected [kg/h]", "corrected fuel flow [kg/h]"),
              ("air_flow_corrected [kg/s]", "corrected air flow [kg/s]"),
              ("tit_corrected [K]", "corrected TIT T4/theta [K]")]
    days = list(dict.fromkeys(r["day"] for r in study.table))
    for k, (col, label) in enumerate(panels):
        ax = fig.add_subplot(2, 2, k + 1)
        ref = study.reference
        ax.plot([r["hp_speed_corrected [rpm]"] for r in ref], [r[col] for r in ref], "-",
                color="0.7", lw=3, label="ISA reference line")
        for j, d in enumerate(days):
            rows = [r for r in study.table if r["day"] == d]
            line = [r for r in rows if r["point"] != "ground idle"]
            ax.plot([r["hp_speed_corrected [rpm]"] for r in line], [r[col] for r in line],
                    "-o", ms=3, color=f"C{j}", label=d)
            for r in rows:
                if r["point"] == "ground idle":
                    ax.plot(r["hp_speed_corrected [rpm]"], r[col], "s", mfc="none",
                            color=f"C{j}")
                if r["point"] == "maximum":
                    ax.plot(r["hp_speed_corrected [rpm]"], r[col], "*", ms=10,
                            color=f"C{j}")
        ax.set_xlabel("corrected HP speed [rpm]")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        if k == 0:
            ax.legend(fontsize="small")
    fig.suptitle("Operating line per day in corrected parameters (square: ground idle, "
                 "star: maximum)")
    fig.tight_layout()


def ambient_operating_lines(plant=None, days=ENVELOPE_DAYS, *, tit_limit: float = RATING_TIT,
                            tolerance: float = COLLAPSE_TOLERANCE) -> EngineStudy:
    """The operating line from ground idle to the maximum at each of ``days``
    (:class:`plants.atmosphere.AmbientDay`; default the four envelope days), plotted in
    corrected parameters, and its collapse onto the ISA day's corrected line.

    At each day: ground idle, then the PT held at 22,500 rpm from 20 % to 100 % of the
    rated (ISA sea-level) power in 10 % steps, ended by the first limit met: rated power,
    the rating TIT (:data:`RATING_TIT`, 1190 C) or the HP-speed limit (105 %). A point
    that does not trim is a failed check with the reason, not an abort. Checks: each line
    trims; the corrected fuel flow, air flow and TIT (the gas generator) of every PT-held
    point lie within ``tolerance`` of the ISA line (trimmed on to 120 % power as a
    reference) at the same corrected HP speed; so does the corrected shaft power once the
    PT too runs at the ISA line's corrected speed (the PT's physical speed is held, so on
    another day its corrected speed differs by ``1/sqrt(theta)``; each point is re-trimmed
    at the same HP speed with ``pt_speed = 22,500 rpm sqrt(theta)``); SFC falls as power
    rises; no point of the PT-held line on the surge side; the hot day's maximum is
    TIT-limited (when it is among ``days``).
    """
    plant = _engine(plant)
    isa = ambient_day("isa")
    reference = day_operating_line(plant, isa, tit_limit=tit_limit, beyond=True,
                                   fractions=tuple(round(0.05 * k, 6) for k in range(1, 25)))
    rows, checks = [], []
    for day in days:
        try:
            line = day_operating_line(plant, day, tit_limit=tit_limit)
        except TurboctlError as exc:
            checks.append(check_true(f"{day.name}: operating line trims from ground idle "
                                     f"to the maximum", False, f"{type(exc).__name__}: {exc}"))
            continue
        rows += line
        top = line[-1]
        checks.append(check_true(
            f"{day.name}: operating line trims from ground idle to the maximum", True,
            f"maximum {top['shaft_power [kW]']:.0f} kW, limited by {top['limit']}"))
        if day.name != "isa":
            checks += _collapse_checks(plant, day, line, reference, tolerance)
        pts = [r for r in line if r["point"] != "ground idle"]
        sfc = np.array([r["sfc [kg/kWh]"] for r in pts])
        checks.append(check_true(f"{day.name}: SFC falls as power rises",
                                 bool(np.all(np.diff(sfc) < 0))))
        # ground idle (PT at 50 %, vanes nominal) sits beyond the LPC's stall-incidence
        # line on every day; the vane schedules are what move it (docs/plants/engine.md)
        margin = min(min(r["lpc_surge_margin"], r["hpc_surge_margin"]) for r in pts)
        checks.append(check_ge(f"{day.name}: no surge-side point on the PT-held line",
                               margin, 0.0, "", "smallest LPC/HPC surge margin; ground "
                               f"idle's LPC margin: {line[0]['lpc_surge_margin']:.3f}"))
        if day.name == "hot":
            checks.append(check_true("hot: the maximum is TIT-limited (flat rating)",
                                     top["limit"] == "TIT",
                                     f"limited by {top['limit']}"))
    names = ", ".join(d.label() for d in days)
    study = EngineStudy(
        "operating-line", f"Operating line from ground idle to maximum: {names}",
        ambient_operating_lines.__doc__.split("\n\n")[1].strip(), rows, checks,
        _ambient_figure)
    study.reference = reference
    study.days = tuple(days)
    return study


# --------------------------------------- the governor scheduled on corrected HP speed
def _scheduled_closed_loop(engine, outer, gs, op):
    """The lag-based closed-loop engine (:func:`validation.engine_closed_loop.
    closed_loop_engine`, vanes at their nominal angles as in the linear design) with the
    governor's gains frozen at the schedule's value at ``op`` (corrected HP speed and
    engine-face temperature of the trimmed engine point), the limiters as designed."""
    from design.governor import corrected_schedule_controller

    from .engine_closed_loop import closed_loop_engine

    ctrl = corrected_schedule_controller(gs, float(op.output("hp_speed_corrected")),
                                         float(op.output("T1")), warn=False)
    sel = outer["selection"].replaced({"governor": (ctrl.gains["kp"], ctrl.gains["ki"], 1)},
                                      bias=float(op.input("fuel_flow")))
    return closed_loop_engine(engine, dict(outer, selection=sel, operating_point=op),
                              schedules=False)


def _closed_loop_step(cl, op, ambient, step: float, t_step: float, duration: float) -> dict:
    """A PT-speed reference step of ``step`` (fraction) on the closed loop ``cl``, from
    the engine point ``op`` (its steady state: the integrators at zero, the FCU lag at the
    point's fuel flow). Returns 2 % settling time [s], overshoot [%], the error left at
    the end [% of the step], the largest ``selected`` index."""
    P = cl.plant
    u = P.input_vector({**ambient, "load_torque": float(op.input("load_torque"))})
    sel = cl.outer["selection"]
    wf = float(op.input("fuel_flow"))
    # the selection at rest at the point: integrals at the point's fuel flow, sensors at
    # the measured values (a zero sensor state would start the trim far from the point)
    x = np.concatenate([op.states, [wf],
                        [float(op.input("igv_angle")), float(op.input("pts_angle"))],
                        sel.initial_state(wf, {s: float(op.output(s)) for s in
                                               sel.sensors})])
    start = trim(P, fix=dict(zip(P.input_names, map(float, u))), initial=(x, u))
    ref = float(start.input("pt_speed_reference"))
    t = np.linspace(0.0, duration, int(round(duration / 0.01)) + 1)
    r = P.simulate(t, x0=start, inputs={
        **ambient, "load_torque": float(op.input("load_torque")),
        "pt_speed_reference": lambda s: ref * (1.0 + step if s >= t_step else 1.0)})
    y = (np.asarray(r.outputs[P.output_index("pt_speed")]) - ref) / (step * ref)
    sel = np.rint(np.asarray(r.outputs[P.output_index("selected")]))
    after = t >= t_step
    outside = np.flatnonzero(after & (np.abs(y - 1.0) > 0.02))
    return {"settling_time_s": float(t[outside[-1]] - t_step) if outside.size else 0.0,
            "overshoot_pct": max(0.0, 100.0 * (float(y.max()) - 1.0)),
            "final_error_pct": 100.0 * abs(float(y[-1]) - 1.0),
            # a limiter loop selected (indices 1 .. n-1); the acceleration/deceleration
            # schedules (n, n + 1) may bound the demand: protection, not another loop
            "selected": float(np.max(np.where(sel < len(cl.outer["selection"].names) - 0.5,
                                              sel, 0.0))),
            "schedule_share": float(np.mean(sel >= len(cl.outer["selection"].names) - 0.5))}


def corrected_governor_days(plant=None, days=ENVELOPE_DAYS, speeds=None, schedule=None, *,
                            step: float = -0.01, duration: float = 8.0) -> EngineStudy:
    """The governor scheduled on corrected HP speed, one table for every day, checked at
    ``days`` and corrected HP ``speeds`` [rad/s] (default
    :data:`design.governor.VALIDATION_SPEEDS`, 37,000-41,500 rpm: inside every day's
    PT-held line).

    The schedule (default :func:`design.governor.corrected_governor_schedule` on the ISA
    day) acts on the corrected PT-speed error. At each day and speed: the linear loop
    (engine trimmed there, linearized exactly, FCU lag, sampled ECU) with the scheduled
    gains against the governor spec (PM, GM, bandwidth, 2 % settling); and the lag-based
    nonlinear closed-loop engine (validation.engine_closed_loop, limiters active, vanes
    nominal as in the design) with the gains frozen at the schedule's value there, a
    PT-speed reference step of ``step`` (-1 %: a speed-down step, whose fuel cut stays
    clear of the acceleration schedule; an up-step at 3000 m touches it, the schedule's
    headroom over the steady line being 12 % there): 2 % settling within the spec's
    settling time, no limiter loop selected.
    """
    from design import engine_outer_loop
    from design.governor import (
        VALIDATION_SPEEDS,
        corrected_governor_schedule,
        corrected_operating_point,
        validate_corrected_schedule,
    )
    from design.registry import default_spec

    from .engine_closed_loop import engine_design

    if plant is None:
        engine, outer = engine_design()
    else:
        engine, outer = plant, engine_outer_loop(plant=plant)
    speeds = tuple(VALIDATION_SPEEDS if speeds is None else speeds)
    gs = schedule or corrected_governor_schedule(plant=engine)
    spec = getattr(gs, "loop_spec", None) or default_spec("governor")
    linear = validate_corrected_schedule(gs, {d: speeds for d in days}, plant=engine,
                                         spec=spec)
    rows, checks = [], []
    for day in days:
        got = []
        for r in (r for r in linear if r["day"] == day.name):
            row = {"day": day.name, "corrected_hp_speed [rpm]": r["corrected_hp_speed"] / RPM,
                   "hp_speed [rpm]": r.get("hp_speed", math.nan) / RPM,
                   "shaft_power [kW]": r.get("power", math.nan) / 1e3,
                   "kp [kg/s per rad/s]": r.get("kp"), "ki [kg/s per rad]": r.get("ki"),
                   "phase_margin [deg]": r.get("phase_margin_deg"),
                   "gain_margin [dB]": r.get("gain_margin_db"),
                   "bandwidth [rad/s]": r.get("bandwidth"),
                   "settling (linear) [s]": r.get("settling_time_s"),
                   "spec met (linear)": r["met"]}
            try:
                op = corrected_operating_point(engine, r["corrected_hp_speed"], day)
                cl = _scheduled_closed_loop(engine, outer, gs, op)
                res = _closed_loop_step(cl, op, day.inputs(), step, 0.5, duration)
            except TurboctlError as exc:
                res = {"error": f"{type(exc).__name__}: {exc}"}
            row.update({"settling (closed loop) [s]": res.get("settling_time_s"),
                        "overshoot (closed loop) [%]": res.get("overshoot_pct"),
                        "limiter selected": res.get("selected", 0.0) > 0.5,
                        "note": res.get("error") or r.get("error") or
                        ",".join(r.get("missed", []))})
            got.append(row)
        rows += got
        checks += _governor_day_checks(day.name, got, spec, step)
    study = EngineStudy(
        "corrected-governor", "Governor scheduled on corrected HP speed at "
        + ", ".join(d.label() for d in days),
        corrected_governor_days.__doc__.split("\n\n")[1].strip(), rows, checks,
        _governor_days_figure)
    study.schedule = gs
    study.days = tuple(days)
    return study


def _governor_day_checks(name, got, spec, step: float = -0.01) -> list:
    def worst(key, fn=min):
        vals = [r[key] for r in got if r.get(key) is not None]
        return fn(vals) if vals and len(vals) == len(got) else math.nan

    n = len(got)
    return [
        check_ge(f"{name}: phase margin (scheduled governor, linear)",
                 worst("phase_margin [deg]"), spec.phase_margin_deg or 0.0, "deg",
                 f"smallest over {n} corrected speeds"),
        check_ge(f"{name}: gain margin (scheduled governor, linear)",
                 worst("gain_margin [dB]"), spec.gain_margin_db or 0.0, "dB",
                 f"smallest over {n} corrected speeds"),
        check_ge(f"{name}: bandwidth (scheduled governor, linear)",
                 worst("bandwidth [rad/s]"), spec.bandwidth or 0.0, "rad/s",
                 f"smallest over {n} corrected speeds"),
        check_true(f"{name}: every governor spec met (linear)",
                   n > 0 and all(r["spec met (linear)"] for r in got),
                   "; ".join(r["note"] for r in got if r["note"])),
        check_le(f"{name}: closed-loop {step * 100:+g} % PT-speed step, 2 % settling",
                 worst("settling (closed loop) [s]", max), spec.settling_time or 4.0, "s",
                 "largest over the speeds; lag-based nonlinear closed-loop engine"),
        check_true(f"{name}: no limiter loop selected during the step (the schedules may "
                   f"bound it)",
                   n > 0 and not any(r["limiter selected"] for r in got)),
    ]


def _governor_days_figure(study, fig):
    ax1, ax2 = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2)
    gs = study.schedule
    x = np.asarray(gs.axes[0]) / RPM
    ax1.plot(x, gs.gains["kp"] * 1e4, "-o", label="kp [1e-4 kg/s per rad/s]")
    ax1.plot(x, gs.gains["ki"] * 1e5, "-s", label="ki [1e-5 kg/s per rad]")
    ax1.set_xlabel("corrected HP speed [rpm]")
    ax1.set_title("one table (ISA day); on a day the gains are times 1/sqrt(theta)",
                  fontsize=9)
    ax1.legend(fontsize="small")
    ax1.grid(True, alpha=0.3)
    for j, d in enumerate(study.days):
        rows = [r for r in study.table if r["day"] == d.name]
        xs = [r["corrected_hp_speed [rpm]"] for r in rows]
        ax2.plot(xs, [r["phase_margin [deg]"] for r in rows], "-o", color=f"C{j}",
                 label=f"{d.name}: PM [deg]")
        ax2.plot(xs, [10 * r["bandwidth [rad/s]"] for r in rows], "--^", color=f"C{j}",
                 label=f"{d.name}: 10 x BW [rad/s]")
    ax2.axhline(60.0, color="r", ls=":", lw=1)
    ax2.axhline(20.0, color="r", ls=":", lw=1)
    ax2.set_xlabel("corrected HP speed [rpm]")
    ax2.legend(fontsize="small", ncol=2)
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()


#: the studies over the ambient days (``days=`` a tuple of AmbientDay): the command line's
#: ``static --study corrected-governor [--day ...]``; ``operating-line`` with an ambient
#: option is :func:`ambient_operating_lines`
AMBIENT_STUDIES = {"operating-line": ambient_operating_lines,
                   "corrected-governor": corrected_governor_days}
