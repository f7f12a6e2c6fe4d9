"""Every designed position loop checked back on the nonlinear plant (report section).

For each registered loop with validation cases (:class:`design.registry.ValidationCases`;
shipped: FCU metering valve, IGV EHSA, PTS EHSA): the gain schedule over its grid
(design stage), then at every grid point and at the midpoints between them the scheduled
controller is run on the nonlinear plant under the sampled ECU
(:func:`validation.closed_loop.simulate_sampled_loop`) and compared with the linear
closed-loop prediction; large-signal moves (full stroke, current saturation with
anti-windup) and disturbances (supply pressure 37 -> 15 bar, load-force step, pump-speed
change: the definition's disturbance cases) are simulated and reported as named
checks. Nothing here knows a loop by name: grids, step sizes, moves and disturbances
come from the loop's definition.
"""

from __future__ import annotations

import itertools
import math
import warnings

import control
import matplotlib
import numpy as np

from design import build_loop
from design.artifacts import default_artifact
from design.defaults import compute
from design.ecu_law import ScheduledEcuLaw
from design.plant_loops import operating_point
from design.registry import loop_definition, loop_definitions
from design.scheduling import gain_curves
from linearize.executor import run_samples

from .closed_loop import compare_step, simulate_sampled_loop, step_metrics
from .loop_figures import (
    loop_frequency_figures,
    metric_table_rows,
    operating_point_rows,
    spec_checks,
)
from .results import (
    Check,
    Curve,
    FigureSpec,
    Section,
    Table,
    check_le,
    check_true,
    guarded,
)

#: line styles and markers that keep coinciding curves distinguishable in print
_STYLES = ("-", "--", ":", "-.")
_MARKERS = ("o", "s", "^", "v", "D")

__all__ = ["validate_loop", "loop_sections", "scheduled_points", "validated_loops"]


def validated_loops() -> tuple[str, ...]:
    """The registered loops that carry validation cases (the report's loop sections)."""
    return tuple(d.name for d in loop_definitions() if d.validation is not None)


def _definition(name: str):
    return loop_definition(name)


def scheduled_points(grid: dict) -> list[tuple[str, dict]]:
    """Grid points and the midpoints of the grid's cells, labelled."""
    names = list(grid)
    axes = [list(grid[n]) for n in names]
    out = [("grid", dict(zip(names, p))) for p in itertools.product(*axes)]
    mids = [[0.5 * (a[i] + a[i + 1]) for i in range(len(a) - 1)] for a in axes]
    out += [("midpoint", dict(zip(names, p))) for p in itertools.product(*mids)]
    return out


#: each loop's nominal plant, loaded once per process: a plant is not changed by
#: trimming or simulating it, so the grid points share one (and its compiled functions)
#: instead of loading the same parameter set twice per point
_PLANTS: dict = {}


def _plant(name: str):
    """The loop's nominal plant (``definition.load_plant()``), loaded once per process."""
    if name not in _PLANTS:
        _PLANTS[name] = _definition(name).load_plant()
    return _PLANTS[name]


def _plant_and_op(name: str, point: dict):
    return operating_point(name, point, plant=_plant(name))


def _build_loop(name: str, point: dict):
    """:func:`design.build_loop` on the shared nominal plant (:func:`_plant`)."""
    return build_loop(name, point, plant=_plant(name))


def _point_text(name: str, point: dict) -> str:
    return _definition(name).point_text(point)


def _loop_at(name: str, point: dict, gs, kind: str = "grid"):
    """The loop at ``point`` with the schedule's controller there (the linear
    prediction's) and the ECU law to run: at a grid point that point's law (the
    scheduled law there exactly, its gains fixed); between grid points the scheduled
    ECU law itself (:class:`design.ecu_law.ScheduledEcuLaw`: its coefficients
    interpolated at every sample in the scheduling variables read from the plant,
    clamped and flagged outside the grid), with the point's operating current held."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ctrl = gs.controller_at(point, warn=False)
    loop = _build_loop(name, point).with_controller(ctrl)

    class _Design:  # the pieces compare_step reads from a design
        pass

    d = _Design()
    d.loop, d.controller = loop, ctrl
    if kind != "midpoint":
        return d, None  # None: the loop's own ECU law
    # the gains scheduled, the operating-point current held at the point's (incremental
    # form: a bias scheduled on the controlled position would be a feedback path the
    # frozen-point design does not see; see ScheduledEcuLaw's fixed_bias)
    return d, ScheduledEcuLaw(gs, loop, fixed_bias=loop.bias)


def loop_artifacts(name: str, quick: bool, schedule=None, design=None):
    """The schedule and nominal design a loop section validates: the given artifacts,
    else the shipped defaults for the report's grid (``design/data``), else computed
    (:func:`design.defaults.compute`). The schedule must be over the report's grid."""
    kind = "quick" if quick else "full"
    gs = schedule if schedule is not None else default_artifact(name, "schedule", kind)
    nominal = design if design is not None else default_artifact(name, "design", kind)
    if gs is None or nominal is None:
        computed_gs, computed_nominal = compute(name, kind)
        gs = gs if gs is not None else computed_gs
        nominal = nominal if nominal is not None else computed_nominal
    return gs, nominal


def validate_loop(name: str, quick: bool = False, progress=None, *, schedule=None,
                  design=None) -> Section:
    """Validate one loop's schedule and nominal design on its nonlinear plant.

    ``schedule`` (a :class:`design.scheduling.GainSchedule`) and ``design`` (a
    :class:`design.tuning.Design`), e.g. read with :func:`design.artifacts.load_artifact`
    from ``schedule --json`` / ``design --json`` files; default: the shipped artifacts
    (see :func:`loop_artifacts`)."""
    definition = _definition(name)
    cases = definition.validation
    gs, nominal = loop_artifacts(name, quick, schedule, design)
    grid = {v: [float(x) for x in a] for v, a in zip(gs.variables, gs.axes)}
    section = Section(f"loop_{name}", f"Loop {name.upper()}: {definition.title}",
                      definition.description)
    section.subsections.append(_design_section(name, nominal))
    section.subsections.append(_schedule_section(name, gs, gain_curves(gs), nominal))

    # small steps at grid points and midpoints, both directions: one executor task a
    # point (linearize.executor.run_samples; in this process: the report already runs
    # its loops on both cores, one job a loop), so a point that fails is a failed check
    # with its reason and the others still run
    points = scheduled_points(grid)
    task = _StepTask(name, gs, points, cases.step_duration)
    rows, step_checks, overlays = [], [], {}
    for (kind, point), outcome in zip(points, run_samples(task, len(points), jobs=1)):
        label = f"{kind} {_point_text(name, point)}"
        if not outcome.ok:
            step_checks.append(check_true(f"{label}: small steps run", False,
                                          outcome.reason))
            if progress:
                progress(f"{name} {label} (failed)")
            continue
        up, down, current = (outcome.result[k] for k in ("up", "down", "current"))
        step_checks.extend(_direction_checks(label, up, down))
        rows.append({"point": label, "current_A": current,
                     "rise_lin_ms": up.linear["rise_time_s"] * 1e3,
                     "rise_up_ms": up.nonlinear["rise_time_s"] * 1e3,
                     "rise_down_ms": down.nonlinear["rise_time_s"] * 1e3,
                     "settle_lin_ms": up.linear["settling_time_s"] * 1e3,
                     "settle_up_ms": up.nonlinear["settling_time_s"] * 1e3,
                     "settle_down_ms": down.nonlinear["settling_time_s"] * 1e3,
                     "overshoot_lin_pct": up.linear["overshoot_pct"],
                     "overshoot_up_pct": up.nonlinear["overshoot_pct"],
                     "overshoot_down_pct": down.nonlinear["overshoot_pct"]})
        overlays[label] = (up.time, up.linear_response - up.linear_response[0],
                           up.nonlinear_response - up.nonlinear_response[0])
        if progress:
            progress(f"{name} {label}")
    if not rows:
        raise RuntimeError(f"loop {name}: no grid point's small steps ran "
                           f"({step_checks[0].detail if step_checks else 'no points'})")
    steps = Section(f"loop_{name}_steps", "Small steps: nonlinear against linear",
                    f"A step of {cases.small_step_text or 'a small size'} each way "
                    "from every grid point and every cell midpoint, scheduled gains, "
                    "sampled ECU with one-sample delay, LVDT filter, saturation and "
                    "anti-windup on the nonlinear plant. The linearization at the centred "
                    "spool averages the two metering lands, so the time metrics are checked "
                    "on the mean of the two directions (10 %); each direction is tabulated.",
                    checks=step_checks,
                    tables=[Table("Step metrics", list(rows[0]), rows)])
    steps.figures.append(FigureSpec(f"{name}_step_overlay", "Linear (dashed) and nonlinear "
                                    f"(solid) closed-loop steps at all {len(overlays)} points "
                                    "(grid points and cell midpoints), upward step; where "
                                    "the two coincide the dashed line lies on the solid one",
                                    _overlay_drawer(overlays, name)))
    steps.curves.append(_overlay_curve(f"{name}_step_overlay", overlays))
    section.subsections.append(steps)
    section.subsections.append(_large_signal_section(name, gs, quick))
    return section


class _StepTask:
    """``task(i)``: the small steps up and down at point ``i`` of ``points`` (a kind and
    a scheduling point), the nonlinear loop against the linear prediction."""

    def __init__(self, name: str, gs, points: list, duration: float):
        self.name, self.gs, self.points, self.duration = name, gs, points, duration

    def __call__(self, index: int) -> dict:
        kind, point = self.points[index]
        plant, op = _plant_and_op(self.name, point)
        d, law = _loop_at(self.name, point, self.gs, kind)
        size = _definition(self.name).validation.small_step(plant, point)
        return {"up": compare_step(plant, op, d, law, size, self.duration),
                "down": compare_step(plant, op, d, law, -size, self.duration),
                "current": float(op.input("current"))}


def _direction_checks(label: str, up, down) -> list[Check]:
    checks = []
    for key in ("rise_time_s", "settling_time_s"):
        lin = up.linear[key]
        mean = 0.5 * (up.nonlinear[key] + down.nonlinear[key])
        dev = abs(mean / lin - 1) * 100 if lin > 0 and math.isfinite(lin) else float("inf")
        checks.append(check_le(f"{label}: {key[:-2].replace('_', ' ')} (mean of both "
                               f"directions) vs linear", dev, 10.0, "%",
                               f"linear {lin * 1e3:.1f} ms, up {up.nonlinear[key] * 1e3:.1f} ms, "
                               f"down {down.nonlinear[key] * 1e3:.1f} ms"))
    worst = max(abs(up.nonlinear["overshoot_pct"] - up.linear["overshoot_pct"]),
                abs(down.nonlinear["overshoot_pct"] - down.linear["overshoot_pct"]))
    tol = max(2.0, 0.1 * up.linear["overshoot_pct"])
    checks.append(check_le(f"{label}: overshoot, nonlinear - linear (worse direction)", worst,
                           tol, "% pts"))
    err = max(up.nonlinear["steady_state_error_pct"], down.nonlinear["steady_state_error_pct"])
    checks.append(check_le(f"{label}: steady-state error (nonlinear, worse direction)", err,
                           1.0, "% of step"))
    return checks


def _overlay_drawer(overlays, name):
    def draw(fig):
        ax = fig.add_subplot(111)
        scale = 1e3
        n = len(overlays)
        cmap = matplotlib.colormaps["tab20" if n > 10 else "tab10"]
        for k, (label, (t, lin, nl)) in enumerate(overlays.items()):
            color = cmap(k % cmap.N)
            ax.plot(t * 1e3, nl * scale, color=color, lw=1.8, label=label)
            ax.plot(t * 1e3, lin * scale, "--", color=color, lw=1.2, dashes=(4, 3))
        ax.set_xlabel("time after the step [ms]")
        ax.set_ylabel("position change [mm]")
        ax.set_title(f"{name.upper()}: small steps, nonlinear (solid) vs linear (dashed)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", ncol=2 if n > 6 else 1, loc="lower right")
        if n > 6:
            fig.set_size_inches(9.0, 6.0)
    return draw


def _overlay_curve(name, overlays) -> Curve:
    columns = {}
    t = None
    for k, (tt, lin, nl) in enumerate(overlays.values()):
        t = tt
        columns[f"linear_{k}_m"] = lin
        columns[f"nonlinear_{k}_m"] = nl
    return Curve(name, "time_s", t if t is not None else np.zeros(0), columns)


def _design_section(name: str, design) -> Section:
    """Nominal design: spec table, operating point, Bode/Nyquist/poles-zeros."""
    m = dict(design.metrics)
    definition = _definition(name)
    point = {k: v for k, v in design.loop.operating_point.items()
             if k in definition.variable_names}
    label = f"nominal {_point_text(name, point)}" if point else "nominal"
    checks = spec_checks(label, design.table)
    plant = _plant(name)
    op_rows = operating_point_rows(definition, plant, design.loop.operating_point)
    L = design.loop.loop_transfer(discrete=True)
    w = np.logspace(0, math.log10(math.pi / design.loop.ecu.sample_time) - 1e-3, 400)
    resp = L(np.exp(1j * w * design.loop.ecu.sample_time))
    resp = np.asarray(resp).ravel()
    # peak sensitivities on the dense grid: Ms = max |1/(1+L)|, Mt = max |L/(1+L)|
    m["peak_sensitivity"] = float(np.max(np.abs(1.0 / (1.0 + resp))))
    m["peak_complementary_sensitivity"] = float(np.max(np.abs(resp / (1.0 + resp))))
    metric_rows = metric_table_rows(m, getattr(design, "metric_null_reasons", {}))
    sec = Section(f"loop_{name}_design", "Nominal design: specs, margins, operating point",
                  f"Controller: {design.controller.describe()}. Discrete loop at "
                  f"{1 / design.loop.ecu.sample_time:g} Hz with "
                  f"{design.loop.ecu.delay_samples}-sample delay, LVDT filter "
                  f"{design.loop.sensor.filter_cutoff / (2 * math.pi):.0f} Hz.",
                  checks=checks,
                  tables=[Table("Operating point", ["variable", "value", "unit"], op_rows),
                          Table("Achieved metrics (discrete loop)",
                                ["metric", "value", "unit", "note"], metric_rows)])
    mag_db, phase = 20 * np.log10(np.abs(resp)), np.unwrap(np.angle(resp)) * 180 / np.pi
    sec.curves.append(Curve(f"{name}_loop_bode", "frequency_hz", w / (2 * np.pi),
                            {"magnitude_db": mag_db, "phase_deg": phase}))
    sec.curves.append(Curve(f"{name}_loop_nyquist", "frequency_hz", w / (2 * np.pi),
                            {"real": resp.real, "imag": resp.imag}))
    sec.figures += loop_frequency_figures(name, w / (2 * np.pi), resp, m)

    plant = design.loop.plant
    poles = np.linalg.eigvals(plant.A) if plant.nstates else np.array([])
    zeros = control.zeros(plant[0, 0]) if plant.nstates else np.array([])
    cl = design.loop.closed_loop(discrete=False)
    cl_poles = control.poles(cl)
    pz_rows = [{"kind": "plant pole", "real": float(p.real), "imag": float(p.imag)}
               for p in poles] + [{"kind": "plant zero", "real": float(z.real),
                                   "imag": float(z.imag)} for z in np.atleast_1d(zeros)]
    sec.tables.append(Table("Linear plant poles and zeros", ["kind", "real [rad/s]",
                                                             "imag [rad/s]"],
                            [{"kind": r["kind"], "real [rad/s]": r["real"],
                              "imag [rad/s]": r["imag"]} for r in pz_rows]))
    cl_rows = [{"kind": "closed-loop pole (Pade ECU)", "real": float(p.real),
                "imag": float(p.imag)} for p in np.atleast_1d(cl_poles)]
    sec.curves.append(Curve(f"{name}_poles_zeros", "index",
                            np.arange(len(pz_rows) + len(cl_rows), dtype=float),
                            {"kind_0_pole_1_zero_2_closed_loop_pole": np.array(
                                [0.0 if r["kind"] == "plant pole" else 1.0 if
                                 r["kind"] == "plant zero" else 2.0
                                 for r in pz_rows + cl_rows]),
                             "real_rad_s": np.array([r["real"] for r in pz_rows + cl_rows]),
                             "imag_rad_s": np.array([r["imag"] for r in pz_rows + cl_rows])}))

    def pzmap(fig):
        ax = fig.add_subplot(111)
        ax.plot(poles.real, poles.imag, "x", label="plant poles")
        z = np.atleast_1d(zeros)
        ax.plot(z.real, z.imag, "o", mfc="none", label="plant zeros")
        ax.plot(cl_poles.real, cl_poles.imag, "+", label="closed-loop poles (Pade ECU)")
        ax.set_xscale("symlog", linthresh=10)
        ax.set_yscale("symlog", linthresh=10)
        ax.set_xlabel("real part [rad/s] (symmetric log scale)")
        ax.set_ylabel("imaginary part [rad/s]")
        ax.set_title(f"{name.upper()} loop: plant poles and zeros, closed-loop poles")
        ax.grid(True, alpha=0.3)
        ax.legend()

    sec.figures.append(FigureSpec(f"{name}_pzmap", "Poles and zeros of the linear plant "
                                  "(x, o) and of the closed loop with the Pade model of the "
                                  "ECU (+), in rad/s", pzmap))
    return sec


def _grid_points(gs):
    """``(index, point)`` of every schedule grid point."""
    for idx in itertools.product(*[range(len(a)) for a in gs.axes]):
        yield idx, {v: float(gs.axes[i][idx[i]]) for i, v in enumerate(gs.variables)}


def _controller_rows(name: str, gs, nominal) -> list[dict]:
    """The controllers the ECU runs: gains, operating current and the discrete
    coefficients (``C(z) = num(z) / den(z)``, highest power first) at every grid point
    (the schedule artifact's content)."""
    from design.ecu_law import discretize

    ecu = nominal.loop.ecu
    dt, method = ecu.sample_time, ecu.discretization
    rows = []
    for idx, point in _grid_points(gs):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ctrl = gs.controller_at(point, warn=False)
        num, den = ctrl.tf_coefficients()
        numd, dend = discretize([ctrl.sign * c for c in num], den, dt, method)
        row = {"grid point": _point_text(name, point)}
        for k, g in gs.gains.items():
            unit = ctrl.to_dict().get("gain_units", {}).get(k) or ""
            row[f"{k} [{unit}]" if unit else k] = float(g[idx])
        row["operating current [A]"] = float(gs.bias[idx])
        row["C(z) numerator"] = " ".join(f"{c:.6g}" for c in numd)
        row["C(z) denominator"] = " ".join(f"{c:.6g}" for c in dend)
        row["sample time [ms]"] = dt * 1e3
        row["discretization"] = method
        rows.append(row)
    return rows


def _line_label(name: str, label: str) -> str:
    """``"stroke_fraction = 0.2"`` -> ``"stroke 20 %"`` (the loop's own point text)."""
    var, sep, value = label.partition(" = ")
    try:
        return _point_text(name, {var.strip(): float(value)}) if sep else label
    except (ValueError, KeyError, LookupError):
        return label


def _schedule_section(name: str, gs, curves: dict, nominal=None) -> Section:
    smooth = gs.smoothness()
    checks = [check_true(f"schedule {name}: specs met at every grid point", gs.all_met,
                         f"{int(np.sum(gs.met))}/{gs.met.size} points")]
    for idx, point in _grid_points(gs):   # each grid point's specs, for the envelope
        checks += spec_checks(f"grid {_point_text(name, point)}", gs.tables[idx])
    checks += [check_le(f"schedule {name}: smoothness of {k} (largest neighbour change)", v,
                        gs.smoothness_limit, "-") for k, v in smooth.items()]
    sec = Section(f"loop_{name}_schedule", "Gain schedule",
                  f"{gs.structure.upper()} gains over {', '.join(gs.variables)}; linear "
                  f"interpolation, clamped outside the grid.", checks=checks)
    if nominal is not None:
        rows = _controller_rows(name, gs, nominal)
        sec.tables.append(Table("The controllers the ECU runs at the grid points (the "
                                "schedule artifact: 'turboctl schedule --json')",
                                list(rows[0]), rows))
    for gain, c in curves.items():
        columns = {label: y for label, _x, y in c["lines"]}
        x = c["lines"][0][1]
        sec.curves.append(Curve(f"{name}_gain_{gain}", c["xlabel"].replace(" ", "_"), x,
                                columns))

    def draw(fig, curves=curves):
        n = len(curves)
        for k, (gain, c) in enumerate(curves.items()):
            ax = fig.add_subplot(1, n, k + 1)
            for j, (label, x, y) in enumerate(c["lines"]):
                ax.plot(x, y, ls=_STYLES[j % len(_STYLES)], marker=_MARKERS[j % len(_MARKERS)],
                        label=_line_label(name, label))
            ax.set_xlabel(c["xlabel"])
            ax.set_ylabel(f"{gain} [{c['unit']}]")
            ax.grid(True, alpha=0.3)
            ax.legend()
        fig.suptitle(f"{name.upper()} gain schedule")
        if n > 1:
            fig.set_size_inches(5.0 * n, 4.6)

    sec.figures.append(FigureSpec(f"{name}_schedule", "Scheduled gains against the "
                                  "scheduling variables (one line per value of the other)",
                                  draw))
    return sec


def _large_signal_section(name: str, gs, quick: bool) -> Section:
    """Full-travel move (saturating the current) and the definition's disturbance cases."""
    definition = _definition(name)
    cases = definition.validation
    sec = Section(f"loop_{name}_large", "Large signals and disturbances", "")
    plant0 = _plant(name)
    point = cases.full_move_from(plant0)
    plant, op = _plant_and_op(name, point)
    ctrl = gs.controller_at(point, warn=False)
    loop = _build_loop(name, point).with_controller(ctrl)
    lo, hi = loop.ecu.current_low, loop.ecu.current_high
    full = definition.travel(plant)
    target = cases.full_move_to * full
    duration = cases.full_move_duration
    y0 = float(op.state(loop.output))
    runs = {}
    for mode in ("back_calculation", "none"):
        runs[mode] = simulate_sampled_loop(plant, None, loop, duration, target, x0=op,
                                           anti_windup=mode)
    r = runs["back_calculation"]
    y = r.outputs[loop.output]
    i = r.outputs[loop.actuator]
    saturated = bool(np.any(i <= lo + 1e-9) or np.any(i >= hi - 1e-9))
    m = step_metrics(r.time, y, y0, target, settling_band=0.02)
    m_none = step_metrics(runs["none"].time, runs["none"].outputs[loop.output], y0, target)
    lo_pct, hi_pct = (f"{x * 100:.0f}" for x in (_fraction(definition, point),
                                                  cases.full_move_to))
    sec.checks += [
        check_le(f"{name} full move {lo_pct} -> {hi_pct} %: final error",
                 m["steady_state_error_pct"], 1.0, "% of move"),
        check_le(f"{name} full move: overshoot with anti-windup", m["overshoot_pct"], 5.0, "%",
                 f"without anti-windup {m_none['overshoot_pct']:.2f} %"),
        Check(f"{name} full move: current saturated (reported)", True,
              float(np.max(np.abs(i - op.input(loop.actuator)))), None,
              definition.actuator_unit, "",
              f"saturation {'reached' if saturated else 'not reached'}; limits [{lo:g}, "
              f"{hi:g}] {definition.actuator_unit}; 10-90 % time "
              f"{m['rise_time_s'] * 1e3:.0f} ms"),
    ]
    sec.curves.append(Curve(f"{name}_full_move", "time_s", r.time,
                            {f"{loop.output}_m": y, "current_A": i,
                             f"{loop.output}_no_antiwindup_m":
                                 runs["none"].outputs[loop.output]}))
    y_none = runs["none"].outputs[loop.output]
    same = bool(np.max(np.abs(y - y_none)) <= 1e-3 * max(abs(target - y0), 1e-12))
    sec.figures.append(FigureSpec(
        f"{name}_full_move", "Full move with current saturation, with back-calculation "
        "anti-windup (solid) and without (dashed)" + (
            ": the two curves coincide (within 0.1 % of the move) because the controller "
            "has no integrator to wind up while the current is saturated"
            if same else ""),
        _two_axes(r.time, {"with anti-windup (back calculation)": y,
                           "without anti-windup": y_none}, i, name)))
    curves: dict[str, tuple] = {}
    for case in cases.disturbances:
        sec.checks += _disturbance_checks(name, definition, gs, case, curves)
    for curve, (t, columns) in curves.items():
        sec.curves.append(Curve(f"{name}_{curve}", "time_s", t, columns))
    return sec


def _fraction(definition, point) -> float:
    """The point's position as a fraction of the travel (its state variable)."""
    for v in definition.scheduling:
        if v.kind == "state" and v.name in point:
            return float(point[v.name])
    return float("nan")


def _disturbance_checks(name, definition, gs, case, curves) -> list[Check]:
    """Run one disturbance case held at its point: its checks, its curve columns."""
    plant0 = _plant(name)
    point = case.point(plant0)
    plant, op = _plant_and_op(name, point)
    ctrl = gs.controller_at(point, warn=False)
    loop = _build_loop(name, point).with_controller(ctrl)
    ref = float(op.state(loop.output))
    values = case.values(plant, point) if case.values else {}
    run = simulate_sampled_loop(plant, None, loop, case.duration, ref, x0=op,
                                inputs=case.inputs(plant, point, values))
    travel = definition.travel(plant)
    y = run.outputs[loop.output]
    labels = {"loop": name, **values}
    checks = []
    for c in case.checks:
        if c.measure == "peak_deviation":
            value = np.max(np.abs(y - ref)) / travel * 100
        elif c.measure == "final_deviation":
            value = abs(y[-1] - ref) / travel * 100
        elif c.measure == "final_change":
            sig = run.outputs[c.signal]
            value = abs(sig[-1] / sig[0] - 1) * 100
        else:
            raise ValueError(f"disturbance check {c.name!r}: unknown measure {c.measure!r}")
        checks.append(check_le(c.name.format(**labels), value, c.limit, c.unit))
    t, columns = curves.setdefault(case.curve, (run.time, {}))
    for column, signal in case.columns.items():
        columns[column] = run.outputs[signal]
    return checks


def _two_axes(t, ys: dict, current, name):
    def draw(fig):
        a1 = fig.add_subplot(211)
        for k, (label, y) in enumerate(ys.items()):
            a1.plot(t * 1e3, y * 1e3, ls=_STYLES[k % len(_STYLES)], lw=2.2 - 0.6 * k,
                    color=f"C{k}", label=label)
        a1.set_ylabel("position [mm]")
        a1.set_title(f"{name.upper()}: full move, current saturating")
        a1.grid(True, alpha=0.3)
        a1.legend()
        a2 = fig.add_subplot(212, sharex=a1)
        a2.plot(t * 1e3, current, "C0-", label="current command (with anti-windup)")
        a2.set_ylabel("solenoid current [A]")
        a2.set_xlabel("time [ms]")
        a2.grid(True, alpha=0.3)
    return draw


def loop_sections(quick: bool = False, progress=None, artifacts=None) -> list[Section]:
    """One section per validated loop; ``artifacts`` = ``{loop: {"design": ...,
    "schedule": ...}}`` replaces the shipped defaults (``report --design FILE``)."""
    artifacts = artifacts or {}
    out = []
    for name in validated_loops():
        given = artifacts.get(name, {})
        out.extend(guarded(f"loop_{name}", f"loop {name}",
                           lambda n=name, g=given: validate_loop(
                               n, quick, progress, schedule=g.get("schedule"),
                               design=g.get("design"))))
    return out


