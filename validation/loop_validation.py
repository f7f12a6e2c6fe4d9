"""Every designed position loop checked back on the nonlinear plant (report section).

For each loop (FCU metering valve, IGV EHSA, PTS EHSA): the gain schedule over its grid
(design stage), then at every grid point and at the midpoints between them the scheduled
controller is run on the nonlinear plant under the sampled ECU
(:func:`validation.closed_loop.simulate_sampled_loop`) and compared with the linear
closed-loop prediction; large-signal moves (full stroke, current saturation with
anti-windup) and disturbances (supply pressure 37 -> 15 bar, load-force step, pump-speed
change) are simulated and reported as named checks.
"""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np

import plants
from linearize import trim

from .closed_loop import compare_step, simulate_sampled_loop, step_metrics
from .results import (
    Check,
    Curve,
    FigureSpec,
    Section,
    Table,
    check_le,
    check_true,
)

__all__ = ["LOOP_GRIDS", "validate_loop", "loop_sections", "scheduled_points"]

#: scheduling grids of the shipped loops (SI; fractions of stroke / contour end)
LOOP_GRIDS = {
    "igv": {"supply_pressure": [15e5, 26e5, 37e5], "stroke_fraction": [0.1, 0.5, 0.9]},
    "pts": {"supply_pressure": [15e5, 26e5, 37e5], "stroke_fraction": [0.1, 0.5, 0.9]},
    "fcu": {"pump_speed": [0.6, 0.8, 1.0], "valve_fraction": [0.2, 0.5, 0.9]},
}
#: the supply-pressure disturbance of the EHSA checks (seed sec. 5.4: 37 and 15 bar)
SUPPLY_DROP = 15e5

QUICK_GRIDS = {
    "igv": {"supply_pressure": [15e5, 37e5], "stroke_fraction": [0.2, 0.8]},
    "pts": {"supply_pressure": [15e5, 37e5], "stroke_fraction": [0.2, 0.8]},
    "fcu": {"pump_speed": [0.7, 1.0], "valve_fraction": [0.3, 0.8]},
}


def _grid(name: str, quick: bool) -> dict:
    grid = {k: list(v) for k, v in (QUICK_GRIDS if quick else LOOP_GRIDS)[name].items()}
    if name == "fcu":  # pump speed as fractions of the nominal
        nominal = plants.load("fcu").nominal_inputs()[plants.load("fcu").input_index(
            "pump_speed")]
        grid["pump_speed"] = [f * nominal for f in grid["pump_speed"]]
    return grid


def scheduled_points(grid: dict) -> list[tuple[str, dict]]:
    """Grid points and the midpoints of the grid's cells, labelled."""
    names = list(grid)
    axes = [list(grid[n]) for n in names]
    out = [("grid", dict(zip(names, p))) for p in itertools.product(*axes)]
    mids = [[0.5 * (a[i] + a[i + 1]) for i in range(len(a) - 1)] for a in axes]
    out += [("midpoint", dict(zip(names, p))) for p in itertools.product(*mids)]
    return out


def _plant_and_op(name: str, point: dict):
    plant = plants.load(name)
    if name in ("igv", "pts"):
        fix = {"piston_position": point["stroke_fraction"] * plant.params.stroke,
               "supply_pressure": point["supply_pressure"], "load_force": 0.0}
    else:
        fix = {"metering_valve_position": point["valve_fraction"]
               * plant.params.metering_contour_end, "pump_speed": point["pump_speed"]}
    return plant, trim(plant, fix=fix, free=["current"])


def _point_text(name: str, point: dict) -> str:
    if name in ("igv", "pts"):
        return (f"{point['supply_pressure'] / 1e5:.0f} bar, stroke "
                f"{point['stroke_fraction'] * 100:.0f} %")
    return (f"pump {point['pump_speed'] * 60 / (2 * math.pi):.0f} rpm, valve "
            f"{point['valve_fraction'] * 100:.0f} %")


def _loop_at(name: str, point: dict, gs):
    from design import build_loop, controller_block

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ctrl = gs.controller_at(point, warn=False)
    loop = build_loop(name, point).with_controller(ctrl)

    class _Design:  # the pieces compare_step reads from a design
        pass

    d = _Design()
    d.loop, d.controller = loop, ctrl
    return d, controller_block(ctrl, loop=loop, include_filter=False)


def _small_step_size(name: str, plant, point) -> float:
    if name in ("igv", "pts"):
        return 0.01 * plant.params.stroke
    return 0.02 * point["valve_fraction"] * plant.params.metering_contour_end


def validate_loop(name: str, quick: bool = False, progress=None) -> Section:
    """Design, schedule and validate one loop on its nonlinear plant."""
    from design import default_spec, schedule, tune
    from design.scheduling import gain_curves

    spec = default_spec(name)
    grid = _grid(name, quick)
    gs = schedule(name, grid, spec)
    section = Section(f"loop_{name}", f"Loop {name.upper()}: {_LOOP_TITLES[name]}",
                      _LOOP_TEXT[name])
    # the nominal design: spec table, margins, figures
    from design import build_loop

    nominal = tune(build_loop(name), spec, gs.structure)
    section.subsections.append(_design_section(name, nominal))
    section.subsections.append(_schedule_section(name, gs, gain_curves(gs)))

    # small steps at grid points and midpoints, both directions
    duration = 0.4 if name in ("igv", "pts") else 0.15
    rows, step_checks, overlays = [], [], {}
    for kind, point in scheduled_points(grid):
        plant, op = _plant_and_op(name, point)
        d, block = _loop_at(name, point, gs)
        size = _small_step_size(name, plant, point)
        up = compare_step(plant, op, d, block, size, duration)
        down = compare_step(plant, op, d, block, -size, duration)
        label = f"{kind} {_point_text(name, point)}"
        step_checks.extend(_direction_checks(label, up, down))
        rows.append({"point": label, "current_A": float(op.input("current")),
                     "rise_lin_ms": up.linear["rise_time_s"] * 1e3,
                     "rise_up_ms": up.nonlinear["rise_time_s"] * 1e3,
                     "rise_down_ms": down.nonlinear["rise_time_s"] * 1e3,
                     "settle_lin_ms": up.linear["settling_time_s"] * 1e3,
                     "settle_up_ms": up.nonlinear["settling_time_s"] * 1e3,
                     "settle_down_ms": down.nonlinear["settling_time_s"] * 1e3,
                     "overshoot_lin_pct": up.linear["overshoot_pct"],
                     "overshoot_up_pct": up.nonlinear["overshoot_pct"],
                     "overshoot_down_pct": down.nonlinear["overshoot_pct"]})
        if kind == "grid" and len(overlays) < 4:
            overlays[label] = (up.time, up.linear_response - up.linear_response[0],
                               up.nonlinear_response - up.nonlinear_response[0])
        if progress:
            progress(f"{name} {label}")
    steps = Section(f"loop_{name}_steps", "Small steps: nonlinear against linear",
                    "A step of 1 % stroke (EHSA) or 2 % of the valve opening (FCU) each way "
                    "from every grid point and every cell midpoint, scheduled gains, "
                    "sampled ECU with one-sample delay, LVDT filter, saturation and "
                    "anti-windup on the nonlinear plant. The linearization at the centred "
                    "spool averages the two metering lands, so the time metrics are checked "
                    "on the mean of the two directions (10 %); each direction is tabulated.",
                    checks=step_checks,
                    tables=[Table("Step metrics", list(rows[0]), rows)])
    steps.figures.append(FigureSpec(f"{name}_step_overlay", "Linear (dashed) and nonlinear "
                                    "(solid) closed-loop steps at grid points",
                                    _overlay_drawer(overlays, name)))
    steps.curves.append(_overlay_curve(f"{name}_step_overlay", overlays))
    section.subsections.append(steps)
    section.subsections.append(_large_signal_section(name, gs, quick))
    return section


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
        for k, (label, (t, lin, nl)) in enumerate(overlays.items()):
            color = f"C{k}"
            ax.plot(t * 1e3, nl * scale, color=color, label=label)
            ax.plot(t * 1e3, lin * scale, "--", color=color)
        ax.set_xlabel("time [ms]")
        ax.set_ylabel("position change [mm]")
        ax.set_title(f"{name.upper()}: small steps, linear (dashed) vs nonlinear")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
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
    import control

    m = design.metrics
    checks = [Check(f"spec {row.name}: {row.kind} {row.required:g} {row.unit}", row.met,
                    float(row.achieved), float(row.required), row.unit, row.kind)
              for row in design.table]
    op_rows = [{"variable": k, "value": float(v)} for k, v in design.loop.operating_point.items()]
    metric_rows = [{"metric": k, "value": float(v)} for k, v in m.items()
                   if isinstance(v, (int, float)) and not isinstance(v, bool)]
    sec = Section(f"loop_{name}_design", "Nominal design: specs, margins, operating point",
                  f"Controller: {design.controller.describe()}. Discrete loop at "
                  f"{1 / design.loop.ecu.sample_time:g} Hz with "
                  f"{design.loop.ecu.delay_samples}-sample delay, LVDT filter "
                  f"{design.loop.sensor.filter_cutoff / (2 * math.pi):.0f} Hz.",
                  checks=checks,
                  tables=[Table("Operating point", ["variable", "value"], op_rows),
                          Table("Achieved metrics (discrete loop)", ["metric", "value"],
                                metric_rows)])
    L = design.loop.loop_transfer(discrete=True)
    w = np.logspace(0, math.log10(math.pi / design.loop.ecu.sample_time) - 1e-3, 400)
    resp = L(np.exp(1j * w * design.loop.ecu.sample_time))
    resp = np.asarray(resp).ravel()
    mag_db, phase = 20 * np.log10(np.abs(resp)), np.unwrap(np.angle(resp)) * 180 / np.pi
    sec.curves.append(Curve(f"{name}_loop_bode", "frequency_hz", w / (2 * np.pi),
                            {"magnitude_db": mag_db, "phase_deg": phase}))
    pm, gm = m.get("phase_margin_deg", float("nan")), m.get("gain_margin_db", float("nan"))

    def bode(fig):
        a1 = fig.add_subplot(211)
        a1.semilogx(w / (2 * np.pi), mag_db)
        a1.axhline(0, color="k", lw=0.6)
        a1.set_ylabel("|L| [dB]")
        a1.set_title(f"{name.upper()} loop transfer (discrete): PM {pm:.1f} deg, "
                     f"GM {gm:.1f} dB")
        a1.grid(True, which="both", alpha=0.3)
        a2 = fig.add_subplot(212, sharex=a1)
        a2.semilogx(w / (2 * np.pi), phase)
        a2.axhline(-180, color="k", lw=0.6)
        a2.set_ylabel("phase [deg]")
        a2.set_xlabel("frequency [Hz]")
        a2.grid(True, which="both", alpha=0.3)

    def nyquist(fig):
        ax = fig.add_subplot(111)
        ax.plot(resp.real, resp.imag, label="L(e^jwT), w > 0")
        ax.plot(resp.real, -resp.imag, "--", alpha=0.5, label="w < 0")
        ax.plot([-1], [0], "r+", ms=12)
        th = np.linspace(0, 2 * np.pi, 200)
        ax.plot(np.cos(th), np.sin(th), "k:", lw=0.6)
        ax.set_xlim(-3, 3)
        ax.set_ylim(-3, 3)
        ax.set_aspect("equal")
        ax.set_title(f"{name.upper()} Nyquist (discrete loop)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)

    plant = design.loop.plant
    poles = np.linalg.eigvals(plant.A) if plant.nstates else np.array([])
    zeros = control.zeros(plant[0, 0]) if plant.nstates else np.array([])
    cl = design.loop.closed_loop(discrete=False)
    cl_poles = control.poles(cl)
    pz_rows = [{"kind": "plant pole", "real": float(p.real), "imag": float(p.imag)}
               for p in poles] + [{"kind": "plant zero", "real": float(z.real),
                                   "imag": float(z.imag)} for z in np.atleast_1d(zeros)]
    sec.tables.append(Table("Linear plant poles and zeros (rad/s)", ["kind", "real", "imag"],
                            pz_rows))

    def pzmap(fig):
        ax = fig.add_subplot(111)
        ax.plot(poles.real, poles.imag, "x", label="plant poles")
        z = np.atleast_1d(zeros)
        ax.plot(z.real, z.imag, "o", mfc="none", label="plant zeros")
        ax.plot(cl_poles.real, cl_poles.imag, "+", label="closed-loop poles (Pade ECU)")
        ax.set_xscale("symlog", linthresh=10)
        ax.set_xlabel("real [rad/s]")
        ax.set_ylabel("imag [rad/s]")
        ax.set_title(f"{name.upper()} poles and zeros")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)

    sec.figures += [FigureSpec(f"{name}_bode", "Bode of the loop transfer with margins", bode),
                    FigureSpec(f"{name}_nyquist", "Nyquist of the loop transfer", nyquist),
                    FigureSpec(f"{name}_pzmap", "Poles and zeros", pzmap)]
    return sec


def _schedule_section(name: str, gs, curves: dict) -> Section:
    smooth = gs.smoothness()
    checks = [check_true(f"schedule {name}: specs met at every grid point", gs.all_met,
                         f"{int(np.sum(gs.met))}/{gs.met.size} points")]
    checks += [check_le(f"schedule {name}: smoothness of {k} (largest neighbour change)", v,
                        gs.smoothness_limit, "-") for k, v in smooth.items()]
    sec = Section(f"loop_{name}_schedule", "Gain schedule",
                  f"{gs.structure.upper()} gains over {', '.join(gs.variables)}; linear "
                  f"interpolation, clamped outside the grid.", checks=checks)
    for gain, c in curves.items():
        columns = {label: y for label, _x, y in c["lines"]}
        x = c["lines"][0][1]
        sec.curves.append(Curve(f"{name}_gain_{gain}", c["xlabel"].replace(" ", "_"), x,
                                columns))

    def draw(fig, curves=curves):
        n = len(curves)
        for k, (gain, c) in enumerate(curves.items()):
            ax = fig.add_subplot(1, n, k + 1)
            for label, x, y in c["lines"]:
                ax.plot(x, y, "o-", label=label)
            ax.set_xlabel(c["xlabel"])
            ax.set_ylabel(f"{gain} [{c['unit']}]")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=6)
        fig.suptitle(f"{name.upper()} gain schedule")

    sec.figures.append(FigureSpec(f"{name}_schedule", "Scheduled gains", draw))
    return sec


def _large_signal_section(name: str, gs, quick: bool) -> Section:
    """Full-travel move (saturating the current) and disturbances at the nominal point."""
    from design import build_loop, controller_block

    sec = Section(f"loop_{name}_large", "Large signals and disturbances", "")
    if name in ("igv", "pts"):
        p_nom = plants.default_parameters(name).supply_pressure  # 37 bar
        point = {"supply_pressure": p_nom, "stroke_fraction": 0.1}
    else:
        nominal = plants.load("fcu").nominal_inputs()[plants.load("fcu").input_index(
            "pump_speed")]
        point = {"pump_speed": nominal, "valve_fraction": 0.1}
    plant, op = _plant_and_op(name, point)
    ctrl = gs.controller_at(point, warn=False)
    loop = build_loop(name, point).with_controller(ctrl)
    lo, hi = loop.ecu.current_low, loop.ecu.current_high
    if name in ("igv", "pts"):
        full = plant.params.stroke
        target = 0.9 * full
        duration = 1.5
    else:
        full = plant.params.metering_contour_end
        target = 0.9 * full
        duration = 0.3
    y0 = float(op.state(loop.output))
    runs = {}
    for mode in ("back_calculation", "none"):
        block = controller_block(ctrl, loop=loop, include_filter=False, anti_windup=mode)
        runs[mode] = simulate_sampled_loop(plant, block, loop, duration, target, x0=op)
    r = runs["back_calculation"]
    y = r.outputs[loop.output]
    i = r.outputs["current"]
    saturated = bool(np.any(i <= lo + 1e-9) or np.any(i >= hi - 1e-9))
    m = step_metrics(r.time, y, y0, target, settling_band=0.02)
    m_none = step_metrics(runs["none"].time, runs["none"].outputs[loop.output], y0, target)
    sec.checks += [
        check_le(f"{name} full move 10 -> 90 %: final error", m["steady_state_error_pct"], 1.0,
                 "% of move"),
        check_le(f"{name} full move: overshoot with anti-windup", m["overshoot_pct"], 5.0, "%",
                 f"without anti-windup {m_none['overshoot_pct']:.2f} %"),
        Check(f"{name} full move: current saturated (reported)", True,
              float(np.max(np.abs(i - op.input("current")))), None, "A", "",
              f"saturation {'reached' if saturated else 'not reached'}; limits [{lo:g}, "
              f"{hi:g}] A; 10-90 % time {m['rise_time_s'] * 1e3:.0f} ms"),
    ]
    sec.curves.append(Curve(f"{name}_full_move", "time_s", r.time,
                            {f"{loop.output}_m": y, "current_A": i,
                             f"{loop.output}_no_antiwindup_m":
                                 runs["none"].outputs[loop.output]}))
    sec.figures.append(FigureSpec(f"{name}_full_move", "Full move with current saturation",
                                  _two_axes(r.time, {"anti-windup": y, "none": runs["none"]
                                                     .outputs[loop.output]}, i, name)))
    # disturbances at mid travel
    if name in ("igv", "pts"):
        mid = {"supply_pressure": p_nom, "stroke_fraction": 0.5}
        plant, op = _plant_and_op(name, mid)
        ctrl = gs.controller_at(mid, warn=False)
        loop = build_loop(name, mid).with_controller(ctrl)
        block = controller_block(ctrl, loop=loop, include_filter=False)
        ref = float(op.state("piston_position"))
        stroke = plant.params.stroke
        drop = simulate_sampled_loop(plant, block, loop, 1.0, ref, x0=op, inputs={
            "supply_pressure": lambda t: p_nom if t < 0.1 else SUPPLY_DROP})
        dev = np.max(np.abs(drop.outputs["piston_position"] - ref)) / stroke * 100
        sec.checks.append(check_le(f"{name} supply {p_nom / 1e5:.0f} -> {SUPPLY_DROP / 1e5:.0f} "
                                   f"bar at hold: peak deviation", dev,
                                   1.0, "% stroke"))
        # a load of a quarter of the actuator's stall force at nominal supply
        stall = p_nom * math.pi / 4 * plant.params.piston_diameter**2
        force = round(0.25 * stall, -1)
        load = simulate_sampled_loop(plant, block, loop, 1.0, ref, x0=op, inputs={
            "load_force": lambda t: 0.0 if t < 0.1 else force})
        y_load = load.outputs["piston_position"]
        sec.checks.append(check_le(f"{name} load step {force:.0f} N (25 % of stall): peak "
                                   f"deviation", np.max(np.abs(y_load - ref)) / stroke * 100,
                                   2.0, "% stroke"))
        sec.checks.append(check_le(f"{name} load step {force:.0f} N: residual error after "
                                   f"0.9 s", abs(y_load[-1] - ref) / stroke * 100, 0.5,
                                   "% stroke"))
        sec.curves.append(Curve(f"{name}_disturbances", "time_s", drop.time,
                                {"supply_drop_position_m": drop.outputs["piston_position"],
                                 "load_step_position_m": y_load}))
    else:
        mid = {"pump_speed": point["pump_speed"], "valve_fraction": 0.5}
        plant, op = _plant_and_op(name, mid)
        ctrl = gs.controller_at(mid, warn=False)
        loop = build_loop(name, mid).with_controller(ctrl)
        block = controller_block(ctrl, loop=loop, include_filter=False)
        ref = float(op.state("metering_valve_position"))
        n0 = mid["pump_speed"]
        # the HP spool cannot slow faster than this: 100 -> 60 % in 0.2 s
        run = simulate_sampled_loop(plant, block, loop, 0.4, ref, x0=op, inputs={
            "pump_speed": lambda t: n0 * (1.0 - 0.4 * min(max((t - 0.05) / 0.2, 0.0), 1.0))})
        x = run.outputs["metering_valve_position"]
        q = run.outputs["metered_flow"]
        q0 = q[0]
        sec.checks += [
            check_le("fcu pump speed 100 -> 60 %: peak valve deviation",
                     np.max(np.abs(x - ref)) / plant.params.metering_contour_end * 100, 2.0,
                     "% stroke"),
            check_le("fcu pump speed 100 -> 60 %: metered flow change at the end",
                     abs(q[-1] / q0 - 1) * 100, 2.0, "%"),
        ]
        sec.curves.append(Curve("fcu_pump_speed_change", "time_s", run.time,
                                {"metering_valve_position_m": x, "metered_flow_m3_s": q}))
    return sec


def _two_axes(t, ys: dict, current, name):
    def draw(fig):
        a1 = fig.add_subplot(211)
        for label, y in ys.items():
            a1.plot(t, y * 1e3, label=label)
        a1.set_ylabel("position [mm]")
        a1.set_title(f"{name.upper()}: full move")
        a1.grid(True, alpha=0.3)
        a1.legend(fontsize=7)
        a2 = fig.add_subplot(212, sharex=a1)
        a2.plot(t, current)
        a2.set_ylabel("current [A]")
        a2.set_xlabel("time [s]")
        a2.grid(True, alpha=0.3)
    return draw


_LOOP_TITLES = {"fcu": "FCU metering valve", "igv": "IGV EHSA", "pts": "PTS EHSA"}
_LOOP_TEXT = {
    "fcu": "Solenoid current -> metering valve position (LVDT, eq 70). Defaults: BW >= 20 Hz, "
           "PM >= 60 deg, GM >= 10 dB, overshoot <= 5 %, zero steady error.",
    "igv": "Solenoid current -> piston position (LVDT). Defaults: BW >= 5 Hz, PM >= 60 deg, "
           "GM >= 10 dB, overshoot <= 5 %, load-force rejection.",
    "pts": "As the IGV loop, on the PTS actuator.",
}


def loop_sections(quick: bool = False, progress=None) -> list[Section]:
    from .results import guarded

    out = []
    for name in ("fcu", "igv", "pts"):
        out.extend(guarded(f"loop_{name}", f"loop {name}",
                           lambda n=name: validate_loop(n, quick, progress)))
    return out


