"""Seed reproduction: the toolbox's counterparts of the seed paper's figures, each with its
claim checked (Figs 2, 3 engine; Fig 10 FCU; Figs 13, 16, 17, 18, 19 EHSA)."""

from __future__ import annotations

import numpy as np

import plants
from linearize import hold_stroke, trim

from .engine_studies import STUDIES
from .metrics import overshoot_duration, peak_speed, travel_time
from .results import (
    Curve,
    FigureSpec,
    Section,
    check_between,
    check_ge,
    check_le,
    check_true,
    guarded,
)

__all__ = ["fig10", "fig13", "fig16", "fig17", "fig18_19", "SEED_FIGURES", "seed_sections"]


# the seed figures' titles: the figure, the plant and the manoeuvre
_T10 = "Fig 10: FCU metered flow after a 0 -> 0.4 A current step"
_T13 = "Fig 13: IGV EHSA open loop, current steps from the null"
_T17 = "Fig 17: IGV EHSA, 0.3 -> 0 A at 37 and 15 bar supply"
_T18 = "Figs 18-19: IGV EHSA, steps 0.3 -> 0.1 A and 0.3 -> 0.7 A"


def _ehsa_step(plant, current, duration, x0=None, n=1201):
    t = np.linspace(0.0, duration, n)
    r = plant.simulate(t, inputs={"current": current}, x0=x0)
    return t, r.outputs[plant.output_index("piston_position")], r


def _line_figure(title, x_label, y_label, curve: Curve, scale=1.0, x_scale=1.0):
    def draw(fig):
        ax = fig.add_subplot(111)
        for label, y in curve.columns.items():
            ax.plot(np.asarray(curve.x) * x_scale, np.asarray(y) * scale, label=label)
        ax.set_xlabel(x_label)
        ax.set_ylabel(y_label)
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    return draw


def fig13(quick: bool = False) -> Section:
    """Open-loop EHSA response to current steps from the null (seed Fig 13)."""
    igv = plants.load("igv")
    stroke = igv.params.stroke
    below = [0.0, 0.1, 0.2, 0.25] if quick else [0.0, 0.05, 0.1, 0.15, 0.2, 0.25]
    above = [0.4, 0.7] if quick else [0.35, 0.5, 0.7]
    duration = 3.0
    columns, speeds, finals = {}, {}, {}
    t = None
    for current in below + above:
        t, y, _ = _ehsa_step(igv, current, duration)
        columns[f"{current:g} A"] = y
        speeds[current] = peak_speed(t, y)
        finals[current] = y[-1]
    curve = Curve("fig13_ehsa_open_loop", "time_s",
                  t, {f"stroke_m_{k}": v for k, v in columns.items()})
    checks = [
        check_le("fig13: currents below null end at the extended seat (max deviation)",
                 max(abs(finals[c] - stroke) for c in below) / stroke * 100, 0.2, "% stroke"),
        check_le("fig13: currents above null end at the retracted seat (max deviation)",
                 max(abs(finals[c]) for c in above) / stroke * 100, 0.2, "% stroke"),
        check_true("fig13: travel speed falls monotonically from 0 A toward the null",
                   all(speeds[a] > speeds[b] for a, b in zip(below, below[1:])),
                   ", ".join(f"{c:g} A: {speeds[c] * 1e3:.1f} mm/s" for c in below)),
        check_ge("fig13: speed at 0 A over speed at 0.25 A", speeds[0.0] / speeds[0.25], 2.0,
                 "-"),
    ]
    plot = Curve(curve.name, "time_s", t, columns)
    return Section("fig13", "Fig 13: EHSA open loop, current steps from the null",
                   "IGV EHSA at 37 bar from rest at mid-stroke; steps to the currents shown.",
                   checks=checks, curves=[curve],
                   figures=[FigureSpec("fig13", "Piston stroke after current steps from the "
                                       "null (0.3 A)", _line_figure(
                                           _T13,
                                           "time [s]", "piston stroke [mm]", plot, 1e3))])


def fig16(quick: bool = False) -> Section:
    """Settling time against current at 37 bar (seed Fig 16 claims)."""
    igv = plants.load("igv")
    stroke = igv.params.stroke
    currents = [0.0, 0.15, 0.25, 0.35, 0.5] if quick else [0.0, 0.1, 0.2, 0.25, 0.35, 0.4,
                                                           0.5, 0.7]
    times = {}
    for current in currents:
        t, y, _ = _ehsa_step(igv, current, 4.0, n=2001)
        target = 0.95 * stroke if current < igv.params.null_current else 0.05 * stroke
        times[current] = travel_time(t, y, target)
    null = igv.params.null_current
    below = [times[c] for c in currents if c < null]  # currents rising toward the null
    above = [times[c] for c in reversed(currents) if c > null]  # falling toward it
    curve = Curve("fig16_travel_time", "current_A", np.array(currents),
                  {"time_to_95pct_of_travel_s": np.array([times[c] for c in currents])})
    checks = [check_true("fig16: travel time grows as the current nears the null (0.3 A)",
                         all(a < b for side in (below, above)
                             for a, b in zip(side, side[1:])),
                         ", ".join(f"{c:g} A: {times[c]:.3f} s" for c in currents))]
    return Section("fig16", "Fig 16: speed falls near the null current",
                   "Time to cover the half stroke from mid-stroke at 37 bar.",
                   checks=checks, curves=[curve],
                   figures=[FigureSpec("fig16", "Travel time against current",
                                       _scatter("Fig 16: IGV EHSA travel time against the current",
                                                "solenoid current [A]",
                                                "time to 95 % of travel [s]", curve))])


def _scatter(title, xl, yl, curve):
    def draw(fig):
        ax = fig.add_subplot(111)
        for label, y in curve.columns.items():
            ax.plot(curve.x, y, "o-", label=label)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
    return draw


def fig17(quick: bool = False) -> Section:
    """0.3 -> 0 A at 37 and 15 bar; null independent of supply (seed Fig 17)."""
    columns, times, nulls = {}, {}, {}
    t = None
    for bar in (37, 15):
        plant = plants.load("igv", {"supply_pressure": f"{bar} bar"})
        stroke = plant.params.stroke
        t, y, _ = _ehsa_step(plant, 0.0, 1.0, n=2001)
        columns[f"{bar} bar"] = y
        times[bar] = travel_time(t, y, 0.95 * stroke)
        op = hold_stroke(plant, stroke / 2)
        nulls[bar] = op.input("current")
    curve = Curve("fig17_supply_pressure", "time_s", t,
                  {f"stroke_m_{k}": v for k, v in columns.items()})
    checks = [
        check_ge("fig17: half-stroke time at 15 bar over 37 bar", times[15] / times[37], 1.2,
                 "-", f"37 bar {times[37]:.3f} s, 15 bar {times[15]:.3f} s"),
        check_le("fig17: null current at 37 bar, |i - 0.3 A|", abs(nulls[37] - 0.3), 0.005,
                 "A", f"{nulls[37]:.5f} A"),
        check_le("fig17: null current at 15 bar, |i - 0.3 A|", abs(nulls[15] - 0.3), 0.005,
                 "A", f"{nulls[15]:.5f} A"),
    ]
    return Section("fig17", "Fig 17: supply pressure 37 and 15 bar",
                   "Step 0.3 A -> 0 A from rest at mid-stroke; null current trimmed at both "
                   "pressures (piston held at mid-stroke, zero load).", checks=checks,
                   curves=[curve],
                   figures=[FigureSpec("fig17", "0.3 -> 0 A at two supply pressures",
                                       _line_figure(_T17,
                                                    "time [s]", "piston stroke [mm]",
                                                    Curve("", "", t, columns), 1e3))])


def fig18_19(quick: bool = False) -> Section:
    """Steps 0.3 -> 0.1 A and 0.3 -> 0.7 A at 37 bar (seed Figs 18-19)."""
    igv = plants.load("igv")
    mid = igv.params.stroke / 2
    columns, speeds = {}, {}
    t = None
    for current in (0.1, 0.7):
        t, y, _ = _ehsa_step(igv, current, 0.4, n=801)
        columns[f"{current:g} A"] = y
        speeds[current] = (y[np.argmax(np.abs(y - mid) > 0.01)] - mid)
    curve = Curve("fig18_19_steps", "time_s", t,
                  {f"stroke_m_{k}": v for k, v in columns.items()})
    checks = [check_true("fig18/19: 0.3->0.1 A extends and 0.3->0.7 A retracts",
                         columns["0.1 A"][-1] > mid + 0.01 and columns["0.7 A"][-1] < mid - 0.01)]
    return Section("fig18_19", "Figs 18-19: steps 0.3 -> 0.1 A and 0.3 -> 0.7 A",
                   "IGV EHSA at 37 bar. The seed compares these with rig measurements "
                   "(deviation 8-16 %); `turboctl compare` does that for user data.",
                   checks=checks, curves=[curve],
                   figures=[FigureSpec("fig18_19", "Steps from the null",
                                       _line_figure(_T18,
                                                    "time [s]", "piston stroke [mm]",
                                                    Curve("", "", t, columns), 1e3))])


def fig10(quick: bool = False) -> Section:
    """FCU metered flow after a 0 -> 0.4 A current step (seed Fig 10)."""
    fcu = plants.load("fcu")

    start = trim(fcu, fix={"current": 0.0})
    t = np.linspace(0.0, 0.05, 5001)
    r = fcu.simulate(t, inputs={"current": 0.4}, x0=start)
    q = r.outputs[fcu.output_index("metered_flow")]
    duration = overshoot_duration(t, q)
    curve = Curve("fig10_fcu_step", "time_s", t, {"metered_flow_m3_s": q})
    checks = [check_between("fig10: metered-flow overshoot duration", duration * 1e3, 1.0, 5.0,
                            "ms", "time above the final value; seed: about 2 ms"),
              check_le("fig10: settled (last 10 ms within 0.5 % of final)",
                       float(np.max(np.abs(q[-1000:] / q[-1] - 1))) * 100, 0.5, "%")]
    return Section("fig10", "Fig 10: FCU metered flow, current step 0 -> 0.4 A",
                   "From the steady state at 0 A, nominal pump speed.", checks=checks,
                   curves=[curve],
                   figures=[FigureSpec("fig10", "Metered flow after the current step",
                                       _line_figure(_T10,
                                                    "time after the step [ms]",
                                                    "metered flow [L/min]",
                                                    Curve("", "", t, {"metered flow": q}),
                                                    6e4, 1e3))])


SEED_FIGURES = {"fig10": fig10, "fig13": fig13, "fig16": fig16, "fig17": fig17,
                "fig18_19": fig18_19}


def seed_sections(quick: bool = False, progress=None) -> list[Section]:
    """Every seed figure available for the plants present."""
    out = []
    for key, fn in SEED_FIGURES.items():
        out.extend(guarded(key, f"seed {key}", lambda fn=fn: fn(quick)))
        if progress:
            progress(key)
    for key in ("fig2", "fig3"):
        if key in STUDIES:
            out.extend(guarded(key, f"seed {key}",
                               lambda k=key: _engine_study_section(k, STUDIES[k])))
            if progress:
                progress(key)
    return out


def _engine_study_section(key, fn) -> Section:
    result = fn()
    section = Section(key, getattr(result, "title", key), getattr(result, "text", ""))
    section.checks.extend(getattr(result, "checks", []))
    curve = _table_curve(f"{key}_sweep", getattr(result, "table", None))
    if curve is not None:
        section.curves.append(curve)
    if hasattr(result, "figure"):
        section.figures.append(FigureSpec(key, getattr(result, "title", key),
                                          lambda fig, r=result: r.figure(fig)))
    return section


def _table_curve(name: str, rows) -> Curve | None:
    """A study's rows as a curve (its CSV): the air-fuel ratio (or the first numeric
    column) as x, every other numeric column beside it, units from the headers."""
    rows = list(rows or [])
    if not rows:
        return None
    keys = [k for k in rows[0] if all(isinstance(r.get(k), (int, float))
                                      and not isinstance(r.get(k), bool) for r in rows)]
    if not keys:
        return None
    x = "air_fuel_ratio" if "air_fuel_ratio" in keys else keys[0]

    def column(k):
        return k.replace(" [", "_").replace("]", "").replace(" ", "_").replace("/", "_per_")

    return Curve(name, column(x), np.array([float(r[x]) for r in rows]),
                 {column(k): np.array([float(r[k]) for r in rows]) for k in keys if k != x})
