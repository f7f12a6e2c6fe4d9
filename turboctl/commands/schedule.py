"""turboctl schedule --loop L --grid ...: gains against scheduling variables."""

from __future__ import annotations

import sys

from design.registry import loop_definitions
from design.structures import structure_names

from ..common import (
    add_allow_fail_option,
    dump_json,
    output_file,
    plot_file,
    print_table,
    save_figure,
    write_json,
)

# Heavy imports (linearize, design, validation's studies, python-control, scipy,
# matplotlib) stay inside the functions that use them: `turboctl --help` loads every
# command module, and they would add about a second to it.


def register(sub):
    loops = loop_definitions()
    axes = "; ".join(f"{d.name}: {', '.join(d.variable_names)}" for d in loops)
    p = sub.add_parser(
        "schedule", help="design a loop over a grid and schedule its gains",
        description="Tune one controller structure at every grid point (trim + exact "
        "linearization there), then print the gains against the scheduling variables, "
        "each point's verdict, the smoothness check and the worst point. Exit 1 when a "
        "spec is missed at a grid point, unless --allow-fail. --json prints the schedule "
        "artifact.")
    p.add_argument("--loop", required=True, choices=[d.name for d in loops])
    p.add_argument("--grid", action="append", metavar="NAME=START:STOP:COUNT",
                   help=f"a scheduling axis: name=start:stop:count or name=v1;v2;... "
                   f"({axes}). Default for igv/pts: 15/26/37 bar x 0.1/0.5/0.9")
    p.add_argument("--spec", action="append", metavar="KEY=VALUE,...",
                   help="spec items over the loop's defaults (as for 'design')")
    p.add_argument("--structure", choices=list(structure_names()),
                   help="one structure for the grid (default: auto at the middle point)")
    p.add_argument("--json", action="store_true", help="print the schedule as JSON")
    p.add_argument("--output", metavar="FILE", type=output_file,
                   help="also write the JSON to FILE")
    p.add_argument("--plot", metavar="FILE", type=plot_file,
                   help="write a figure of the gains over the grid (.png, .pdf or .svg)")
    add_allow_fail_option(p, "a spec is missed at a grid point")
    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def run(args):
    from design.plant_loops import parse_grid
    from design.scheduling import schedule_named_loop

    grid = parse_grid(args.loop, args.grid)
    gs = schedule_named_loop(args.loop, grid, args.spec, args.structure)
    data = gs.to_dict()
    if args.output:
        write_json(args.output, data, "--output")
    if args.plot:
        _plot(gs, args.plot)
    code = 0 if (gs.all_met or args.allow_fail) else 1
    missed = [p for p in data["points"] if not p["met"]]
    verdict = ("verdict: all specs met at every grid point" if not missed else
               f"verdict: MISSED at {len(missed)}/{len(data['points'])} grid points: " +
               "; ".join(f"{p['point']}: {', '.join(p['missed'])}" for p in missed))
    if args.json:
        print(dump_json(data))
        print(verdict, file=sys.stderr)
        return code
    print(f"schedule {gs.loop}: {gs.structure.upper()} over {', '.join(gs.variables)}; "
          f"all specs met: {gs.all_met}; smooth: {gs.smooth} "
          f"(max neighbour change {max(gs.smoothness().values()):.3g}, "
          f"limit {gs.smoothness_limit})")
    # the scheduling variables in their display units (bar, rpm), named in the headers
    from design.registry import loop_definition
    from plants.units import from_si

    definition = loop_definition(gs.loop)
    shown = {}
    for v in gs.variables:
        var = definition.variable(v)
        unit = var.display_unit if var.unit and var.display_unit != var.unit else var.unit
        shown[v] = (f"{v} [{unit}]" if unit else v, var.unit, unit)
    cols = [shown[v][0] for v in gs.variables] + list(gs.gains) + ["pm_deg", "gm_db",
                                                                    "bw_hz", "missed"]
    rows = []
    for pt in data["points"]:
        row = {}
        for v in gs.variables:
            head, si, unit = shown[v]
            value = from_si(pt["point"][v], si, unit) if si else pt["point"][v]
            row[head] = f"{value:.4g}"
        row.update({k: f"{pt['gains'][k]:.4g}" for k in gs.gains})
        m = pt["metrics"]
        row.update(pm_deg=_fmt(m.get("phase_margin_deg")), gm_db=_fmt(m.get("gain_margin_db")),
                   bw_hz=_fmt(m.get("bandwidth_hz")), missed=",".join(pt["missed"]) or "-")
        rows.append(row)
    print_table(rows, cols)
    print(verdict)
    if gs.variables == ["corrected_hp_speed"]:
        code = max(code, _days(gs, args))
    return code


def _days(gs, args) -> int:
    """A schedule on corrected HP speed: the same table checked at every envelope day
    (linear loop at each day's trim, gains on the corrected speed error)."""
    import math

    from design.governor import VALIDATION_SPEEDS, validate_corrected_schedule
    from plants.atmosphere import ENVELOPE_DAYS

    rows = validate_corrected_schedule(gs, {d: VALIDATION_SPEEDS for d in ENVELOPE_DAYS})
    rpm = 30.0 / math.pi
    print("\nthe same table at every envelope day (governor spec, gains times "
          "1/sqrt(theta)):")
    print_table([{"day": r["day"], "corrected N_HP [rpm]": f"{r['corrected_hp_speed'] * rpm:.0f}",
                  "N_HP [rpm]": _fmt(r.get("hp_speed", 0.0) * rpm),
                  "power [kW]": _fmt(r.get("power", 0.0) / 1e3),
                  "pm_deg": _fmt(r.get("phase_margin_deg")),
                  "gm_db": _fmt(r.get("gain_margin_db")),
                  "bw_rad_s": _fmt(r.get("bandwidth")), "ts_s": _fmt(r.get("settling_time_s")),
                  "met": "yes" if r["met"] else "NO " + (r.get("error") or
                                                         ",".join(r.get("missed", [])))}
                 for r in rows], ["day", "corrected N_HP [rpm]", "N_HP [rpm]", "power [kW]",
                                  "pm_deg", "gm_db", "bw_rad_s", "ts_s", "met"])
    ok = all(r["met"] for r in rows)
    print("verdict: the schedule meets the spec at every day" if ok else
          "verdict: MISSED at some day (see the table)")
    return 0 if ok or args.allow_fail else 1


def _fmt(v) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _plot(gs, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from design.scheduling import gain_curves

    curves = gain_curves(gs)
    fig, axes = plt.subplots(len(curves), 1, figsize=(7, 2.6 * len(curves) + 0.5),
                             squeeze=False)
    for ax, (gain, series) in zip(axes[:, 0], curves.items()):
        for label, x, y in series["lines"]:
            ax.plot(x, y, marker="o", label=label)
        ax.set_xlabel(series["xlabel"])
        ax.set_ylabel(f"{gain} [{series['unit']}]")
        ax.grid(True, alpha=0.3)
        if len(series["lines"]) > 1:
            ax.legend(fontsize=8)
    fig.suptitle(f"{gs.loop}: {gs.structure.upper()} gains over the schedule")
    fig.tight_layout()
    save_figure(fig, path)
