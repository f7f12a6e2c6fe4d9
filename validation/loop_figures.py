"""How a loop section presents its linear design: spec checks named in words, the
operating point and the metrics in display units, Bode (crossovers and margins marked),
Nichols and Nyquist charts of the discrete loop transfer.

Only presentation: the numbers come from the design (:mod:`design.analysis`) and the
frequency response the section computed; nothing here decides a pass or a fail that the
design did not.
"""

from __future__ import annotations

import math

import numpy as np

from plants.units import from_si

from .results import Check, FigureSpec

__all__ = ["SPEC_TEXT", "METRIC_TEXT", "spec_checks", "operating_point_rows",
           "metric_table_rows", "loop_frequency_figures"]

#: spec row name -> words (check names and the requirement rules use these)
SPEC_TEXT = {
    "stable": "stable", "bandwidth": "bandwidth", "phase_margin_deg": "phase margin",
    "gain_margin_db": "gain margin", "disk_margin": "disk margin",
    "overshoot_pct": "overshoot", "steady_state_error": "steady-state error",
    "load_error": "load-force error", "settling_time_s": "settling time",
}

#: metric key -> (words, SI unit of the stored value, display unit, note); the value is
#: shown through :func:`plants.units.from_si`, so no conversion factor is written by hand
METRIC_TEXT = {
    "phase_margin_deg": ("phase margin", "deg", "deg", ""),
    "gain_margin_db": ("gain margin (gain increase)", "dB", "dB", ""),
    "gain_reduction_margin_db": ("gain-reduction margin", "dB", "dB",
                                 "the gain decrease that destabilizes the loop"),
    "crossover_hz": ("gain crossover frequency", "Hz", "Hz", "|L| = 0 dB"),
    "phase_crossover_hz": ("phase crossover frequency", "Hz", "Hz",
                           "phase of L = -180 deg"),
    "disk_margin": ("disk margin alpha (balanced, skew 0)", "", "",
                    "1 / max |S - T| / 2 (python-control disk_margins)"),
    "disk_gain_margin_db": ("disk gain margin", "dB", "dB", ""),
    "disk_phase_margin_deg": ("disk phase margin", "deg", "deg", ""),
    "peak_sensitivity": ("peak sensitivity Ms", "", "",
                         "max |1/(1+L)| on the Bode grid; 1/Ms is the distance to -1"),
    "peak_complementary_sensitivity": ("peak complementary sensitivity Mt", "", "",
                                       "max |L/(1+L)| on the Bode grid"),
    "bandwidth_hz": ("closed-loop bandwidth (-3 dB)", "Hz", "Hz", ""),
    "steady_state_error": ("steady-state error (share of the step)", "", "%", ""),
    "overshoot_pct": ("step overshoot", "%", "%", ""),
    "settling_time_s": ("settling time (2 %)", "s", "ms", ""),
    "rise_time_s": ("rise time (10-90 %)", "s", "ms", ""),
    "peak_command_per_unit": ("peak current command per unit step", "A/m", "A/m",
                              "the current a 1 m reference step would ask for (linear)"),
    "load_error": ("load-force error 0.2 s after the step", "m", "mm", ""),
    "load_error_steady": ("steady load-force error", "m", "mm", ""),
    "spectral_radius": ("closed-loop spectral radius", "", "", "< 1: stable"),
}

_BOX = {"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.85}
_RELATION = {"min": ">=", "max": "<=", "required": ">="}


def spec_checks(label: str, table) -> list[Check]:
    """One check per spec row: ``"<label>: spec phase margin: >= 60 deg"``."""
    out = []
    for row in table:
        if row.name == "stable":   # a yes/no spec: the closed-loop poles inside the circle
            out.append(Check(f"{label}: spec closed loop stable", bool(row.met), None, None,
                             "", "is true", "discrete closed-loop poles inside the unit "
                             "circle"))
            continue
        words = SPEC_TEXT.get(row.name, row.name.replace("_", " "))
        rel = _RELATION.get(row.kind, row.kind)
        achieved = float(row.achieved) if row.achieved is not None else math.nan
        reason = ("" if math.isfinite(achieved) else
                  f"achieved value {achieved!r}: unbounded (no crossing on the grid)"
                  if not math.isnan(achieved) else "not computed")
        out.append(Check(f"{label}: spec {words}: {rel} {row.required:g} {row.unit}",
                         bool(row.met), achieved if math.isfinite(achieved) else None,
                         float(row.required), row.unit, rel, "", reason))
    return out


def operating_point_rows(definition, plant, point: dict) -> list[dict]:
    """The operating point in display units: a scheduling variable by its label
    (``stroke 50 %``), a plant signal in its display unit (``pump speed 4450 rpm``)."""
    rows = []
    names = set(definition.variable_names)
    for k, v in point.items():
        v = float(v)
        if k in names:
            var = definition.variable(k)
            unit = var.display_unit or ("%" if var.display_scale == 100 else var.unit) or "-"
            rows.append({"variable": f"{k.replace('_', ' ')} ({var.description})"
                         if var.description else k.replace("_", " "),
                         "value": v * var.display_scale, "unit": unit})
            continue
        try:
            sig = plant.signal(k)
        except (KeyError, ValueError, LookupError):
            rows.append({"variable": k.replace("_", " "), "value": v, "unit": "SI"})
            continue
        unit = sig.display_unit or sig.unit
        try:
            value = from_si(v, sig.unit, unit) if unit != sig.unit else v
        except (ValueError, KeyError):
            value, unit = v, sig.unit
        rows.append({"variable": k.replace("_", " "), "value": value, "unit": unit or "-"})
    return rows


def metric_table_rows(metrics: dict, reasons: dict | None = None) -> list[dict]:
    """Achieved metrics with words, display units and, for a value that is not a
    number, the reason (the design's ``*_null_reason`` or the infinity's meaning)."""
    reasons = dict(reasons or {})
    for k, v in metrics.items():
        if k.endswith("_null_reason"):
            reasons[k[:-len("_null_reason")]] = str(v)
    rows = []
    for k, v in metrics.items():
        if k.endswith("_null_reason") or isinstance(v, bool) or k == "stable":
            continue
        if v is not None and not isinstance(v, (int, float)):
            continue
        words, si_unit, unit, note = METRIC_TEXT.get(k, (k.replace("_", " "), "", "", ""))
        if v is None or not math.isfinite(float(v)):
            why = reasons.get(k) or (
                "infinite: no crossing of the critical level on the frequency grid"
                if v is not None and not math.isnan(float(v)) else "not computed")
            value = "-inf" if v is not None and float(v) == -math.inf else (
                "+inf" if v is not None and float(v) == math.inf else "n/a")
            rows.append({"metric": words, "value": value, "unit": unit or "-",
                         "note": why if not note else f"{note}; {why}"})
        else:
            shown = float(v) if unit == si_unit else from_si(float(v), si_unit, unit)
            rows.append({"metric": words, "value": shown, "unit": unit or "-", "note": note})
    return rows


def _crossings(x: np.ndarray, y: np.ndarray, level: float) -> list[float]:
    """x where y crosses ``level`` (linear interpolation in log x)."""
    out = []
    d = y - level
    for k in np.flatnonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0):
        f = d[k] / (d[k] - d[k + 1])
        out.append(float(10 ** (np.log10(x[k]) + f * (np.log10(x[k + 1]) - np.log10(x[k])))))
    return out


def loop_frequency_figures(name: str, f_hz: np.ndarray, resp: np.ndarray,
                           metrics: dict) -> list[FigureSpec]:
    """Bode (gain crossover, phase crossover and both margins marked), Nichols and
    Nyquist (unit circle, -1, the 1/Ms circle) of the discrete loop transfer ``resp`` on
    ``f_hz``."""
    mag_db = 20 * np.log10(np.abs(resp))
    phase = np.unwrap(np.angle(resp)) * 180 / np.pi
    # the phase branch whose -180 deg crossing is the critical one
    shift = 360.0 * np.round((phase[0] + 180.0) / 360.0) if phase[0] > 0 else 0.0
    phase = phase - shift
    pm = metrics.get("phase_margin_deg")
    gm = metrics.get("gain_margin_db")
    ms = metrics.get("peak_sensitivity")
    upper = name.upper()
    wc = _crossings(f_hz, mag_db, 0.0)
    w180 = [f for level in (-180.0, -540.0) for f in _crossings(f_hz, phase, level)]

    def fmt(v, unit):
        return "n/a" if v is None or not math.isfinite(v) else f"{v:.1f} {unit}"

    def bode(fig):
        a1 = fig.add_subplot(211)
        a2 = fig.add_subplot(212, sharex=a1)
        a1.semilogx(f_hz, mag_db, "C0-", label="|L|")
        a2.semilogx(f_hz, phase, "C0-", label="phase of L")
        a1.axhline(0.0, color="k", lw=0.8)
        a2.axhline(-180.0, color="k", lw=0.8)
        for f in wc[:1]:
            ph = float(np.interp(np.log10(f), np.log10(f_hz), phase))
            for ax in (a1, a2):
                ax.axvline(f, color="C2", ls="--", lw=1.0)
            a2.annotate("", xy=(f, ph), xytext=(f, -180.0),
                        arrowprops={"arrowstyle": "<->", "color": "C2", "lw": 1.5})
            a2.text(f * 1.15, 0.5 * (ph - 180.0), f"PM {fmt(pm, 'deg')} at {f:.3g} Hz",
                    color="C2", va="center", bbox=_BOX)
        for f in w180[:1]:
            mg = float(np.interp(np.log10(f), np.log10(f_hz), mag_db))
            for ax in (a1, a2):
                ax.axvline(f, color="C3", ls=":", lw=1.2)
            a1.annotate("", xy=(f, mg), xytext=(f, 0.0),
                        arrowprops={"arrowstyle": "<->", "color": "C3", "lw": 1.5})
            a1.text(f * 1.15, 0.5 * mg, f"GM {fmt(gm, 'dB')} at {f:.3g} Hz", color="C3",
                    va="center", bbox=_BOX)
        a1.set_ylabel("|L| [dB]")
        a2.set_ylim(max(float(np.min(phase)), -450.0) - 10.0, float(np.max(phase)) + 20.0)
        a2.set_ylabel("phase of L [deg]")
        a2.set_xlabel("frequency [Hz]")
        a1.set_title(f"{upper} loop transfer L (discrete): PM {fmt(pm, 'deg')}, "
                     f"GM {fmt(gm, 'dB')}")
        for ax in (a1, a2):
            ax.grid(True, which="both", alpha=0.3)

    def nichols(fig):
        ax = fig.add_subplot(111)
        ax.plot(phase, mag_db, "C0-", label="L (discrete loop)")
        ax.plot([-180.0], [0.0], "r+", ms=14, mew=2, label="critical point (-180 deg, 0 dB)")
        for f in wc[:1]:
            ph = float(np.interp(np.log10(f), np.log10(f_hz), phase))
            ax.plot([ph], [0.0], "o", color="C2", label=f"gain crossover {f:.3g} Hz "
                    f"(PM {fmt(pm, 'deg')})")
        for f in w180[:1]:
            mg = float(np.interp(np.log10(f), np.log10(f_hz), mag_db))
            ax.plot([-180.0], [mg], "s", color="C3", label=f"phase crossover {f:.3g} Hz "
                    f"(GM {fmt(gm, 'dB')})")
        ax.set_xlabel("phase of L [deg]")
        ax.set_ylabel("|L| [dB]")
        ax.set_ylim(max(float(np.min(mag_db)), -60.0), min(float(np.max(mag_db)), 60.0))
        ax.set_title(f"{upper} Nichols chart of the loop transfer (discrete)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best")

    def nyquist(fig):
        ax = fig.add_subplot(111)
        ax.plot(resp.real, resp.imag, "C0-", label=r"$L(e^{j\omega T})$, $\omega > 0$")
        ax.plot(resp.real, -resp.imag, "C0--", lw=0.8, label=r"mirror, $\omega < 0$")
        th = np.linspace(0, 2 * np.pi, 200)
        ax.plot(np.cos(th), np.sin(th), "k:", lw=0.8, label="unit circle")
        if ms is not None and math.isfinite(ms) and ms > 0:
            ax.plot(-1 + np.cos(th) / ms, np.sin(th) / ms, "C3--", lw=1.0,
                    label=f"distance 1/Ms = {1 / ms:.2f} around -1")
        ax.plot([-1.0], [0.0], "r+", ms=14, mew=2, label="critical point -1")
        ax.set_xlim(-3, 3)
        ax.set_ylim(-3, 3)
        ax.set_aspect("equal")
        ax.set_xlabel("real part of L [-]")
        ax.set_ylabel("imaginary part of L [-]")
        ax.set_title(f"{upper} Nyquist of the loop transfer (discrete, zoom on -1)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="lower right", fontsize="small")

    return [FigureSpec(f"{name}_bode", "Bode of the loop transfer L (discrete): gain "
                       "crossover (green, dashed) with the phase margin, phase crossover "
                       "(red, dotted) with the gain margin", bode),
            FigureSpec(f"{name}_nichols", "Nichols chart of L: the curve must pass to the "
                       "right of / below the critical point (-180 deg, 0 dB)", nichols),
            FigureSpec(f"{name}_nyquist", "Nyquist of L near -1, with the unit circle and the "
                       "circle of radius 1/Ms around -1 (the peak sensitivity)", nyquist)]
