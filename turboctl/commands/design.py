"""turboctl design --loop LOOP --spec ...: tune a loop to a spec."""

from __future__ import annotations

import sys

from design.registry import loop_definitions
from design.structures import structure_names
from plants.limits import MAX_DELAY_SAMPLES, check_count

from ..common import (
    add_allow_fail_option,
    add_ambient_arguments,
    ambient_from_args,
    dump_json,
    output_file,
    parse_assignments,
    print_table,
    write_json,
)

# Heavy imports (linearize, design, validation's studies, python-control, scipy,
# matplotlib) stay inside the functions that use them: `turboctl --help` loads every
# command module, and they would add about a second to it.


def register(sub):
    loops = loop_definitions()
    points = "; ".join(f"{d.name} {d.point_help}" for d in loops if d.point_help)
    p = sub.add_parser(
        "design", help="tune an ECU loop (" + ", ".join(d.name for d in loops) + ") to a "
        "spec",
        description="Trim and linearize the loop's plant at an operating point, tune the "
        "controller to the spec (the loop's defaults, see docs/design.md) on the exactly "
        "sampled loop, and print the operating point, the achieved margins, the spec table "
        "and a verdict (exit 1 when a spec is missed, unless --allow-fail). --json prints "
        "the design artifact: the linear plant, the controller (continuous and discrete "
        "state-space matrices with names and sample time), the loop transfer, the metrics "
        "and the spec table; later commands read it back with --design FILE.")
    p.add_argument("--loop", required=True, choices=[d.name for d in loops],
                   help="which loop")
    p.add_argument("--spec", action="append", metavar="KEY=VALUE,...",
                   help="spec items over the loop's defaults, e.g. pm=60,bw=20Hz,gm=10dB,"
                   "os=5%%,ts=50ms,dm=0.5,sse=0.1%%,load_error=0.01mm; 'key=none' drops one")
    p.add_argument("--structure", default="auto", choices=["auto", *structure_names()],
                   help="controller structure (auto: the simplest meeting the spec; p is "
                   "the paper's LVDT feedback, eq 70; default %(default)s)")
    p.add_argument("--at", action="append", metavar="NAME=VALUE",
                   help=f"operating point (default: the loop's nominal point): {points}")
    p.add_argument("--initial", metavar="FILE",
                   help="start the engine trim from this operating point (trim --json of "
                   "plant engine); only the governor at --at fuel_fraction=... trims the "
                   "engine, any other loop refuses it")
    p.add_argument("--sample-rate", metavar="FREQ", help="ECU sampling rate (default: 1kHz)")
    p.add_argument("--delay-samples", type=int, help="computation delay in samples (default: 1)")
    p.add_argument("--discretization", choices=["tustin", "zoh"],
                   help="discrete controller method (default tustin: bilinear)")
    p.add_argument("--json", action="store_true", help="print the design as JSON")
    p.add_argument("--output", metavar="FILE", type=output_file,
                   help="also write the JSON to FILE")
    add_allow_fail_option(p, "a spec is missed")
    p.add_argument("--robust", action="store_true",
                   help="tune over the plant's uncertainty instead (multi-model: "
                   "--robust-models samples and the worst case of the shipped fixed design "
                   "over the uncertainty box), shown beside the nominal design; see "
                   "docs/robustness.md. Exit 1 when the robust design misses a spec on "
                   "fresh samples")
    p.add_argument("--robust-models", type=int, default=12, metavar="M",
                   help="with --robust: samples in the model set (default %(default)s)")
    add_ambient_arguments(p)
    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def run(args):
    from design.plant_loops import (
        describe_point,
        design_named_loop,
        ecu_from_options,
        parse_point,
    )

    if args.robust:
        return run_robust(args)
    if args.delay_samples is not None:
        check_count(args.delay_samples, MAX_DELAY_SAMPLES, "--delay-samples")
    point = parse_point(args.loop, parse_assignments(args.at, "--at"))
    ambient = ambient_from_args(args)
    if ambient is not None:
        return run_at_ambient(args, point, ambient)
    initial = None
    if args.initial is not None:
        if args.loop != "governor" or "fuel_fraction" not in point:
            from design.errors import DesignError

            raise DesignError(f"design --initial: loop {args.loop} does not trim the engine "
                              f"(only the governor at --at fuel_fraction=... does); it trims "
                              f"from its own scheduling point")
        import plants

        from ..common import initial_point

        initial = initial_point(plants.load("engine"), args.initial)
    ecu = ecu_from_options(args.sample_rate, args.discretization, args.delay_samples,
                           args.loop)
    d = design_named_loop(args.loop, args.spec, args.structure, point, ecu,
                          **({"initial": initial} if initial is not None else {}))
    data = d.to_dict()
    if args.output:
        write_json(args.output, data, "--output")
    code = 0 if (d.met or args.allow_fail) else 1
    if args.json:
        print(dump_json(data))
        print(verdict(d.table), file=sys.stderr)
        return code
    print(d.loop.describe())
    print("operating point: " + describe_point(d.loop))
    m = d.metrics
    rows = [{"metric": k, "value": _fmt(m[k])} for k in
            ("phase_margin_deg", "gain_margin_db", "disk_margin", "crossover_hz",
             "bandwidth_hz", "overshoot_pct", "settling_time_s", "steady_state_error",
             "load_error") if k in m]
    print_table(rows, ["metric", "value"])
    print()
    print_table([{"spec": r.name, "kind": r.kind, "required": _fmt(r.required),
                  "achieved": _fmt(r.achieved), "unit": r.unit,
                  "verdict": "met" if r.met else "MISSED"} for r in d.table],
                ["spec", "kind", "required", "achieved", "unit", "verdict"])
    print(verdict(d.table))
    return code


def run_at_ambient(args, point, ambient) -> int:
    """The governor at a corrected HP speed on an ambient day (the only loop that trims
    the engine at an ambient): ``--at corrected_hp_speed=...`` (default the nominal
    point's), tuned to the spec there."""
    from design.errors import DesignError
    from design.governor import corrected_governor_loop
    from design.plant_loops import describe_point, ecu_from_options
    from design.registry import default_spec, loop_definition
    from design.specs import parse_spec
    from design.tuning import tune

    if args.loop != "governor" or set(point) - {"corrected_hp_speed"}:
        raise DesignError("design with an ambient option: only the governor at --at "
                          "corrected_hp_speed=... (or its default) trims the engine at an "
                          "ambient day")
    if args.initial is not None:
        raise DesignError("design --initial with an ambient option: the corrected-speed "
                          "trim starts from the nominal point by itself")
    spec = parse_spec(args.spec, default_spec("governor"))
    ecu = ecu_from_options(args.sample_rate, args.discretization, args.delay_samples,
                           args.loop)
    spec.check_sampling(ecu.sample_time if ecu is not None
                        else loop_definition("governor").ecu.sample_time)
    d = tune(corrected_governor_loop(point, ambient=ambient, ecu=ecu), spec, args.structure)
    data = dict(d.to_dict(), ambient={"day": ambient.name, "altitude_m": ambient.altitude,
                                      "isa_offset_K": ambient.offset,
                                      "pressure_Pa": ambient.pressure,
                                      "temperature_K": ambient.temperature})
    if args.output:
        write_json(args.output, data, "--output")
    code = 0 if (d.met or args.allow_fail) else 1
    if args.json:
        print(dump_json(data))
        print(verdict(d.table), file=sys.stderr)
        return code
    print(d.loop.describe())
    print(f"ambient: {ambient.label()}, {ambient.pressure / 1e3:.2f} kPa")
    print("operating point: " + describe_point(d.loop))
    print_table([{"spec": r.name, "kind": r.kind, "required": _fmt(r.required),
                  "achieved": _fmt(r.achieved), "unit": r.unit,
                  "verdict": "met" if r.met else "MISSED"} for r in d.table],
                ["spec", "kind", "required", "achieved", "unit", "verdict"])
    print(verdict(d.table))
    return code


def run_robust(args) -> int:
    """design --robust: validation.robust.robust_design, nominal and robust side by side."""
    from design.errors import DesignError

    others = [o for o, v in (("--spec", args.spec), ("--at", args.at),
                             ("--initial", args.initial), ("--sample-rate", args.sample_rate),
                             ("--delay-samples", args.delay_samples),
                             ("--discretization", args.discretization),
                             ("--structure", args.structure != "auto")) if v]
    if others:
        raise DesignError(f"design --robust tunes the shipped design's structure to its spec "
                          f"over the uncertainty file; {others[0]} does not apply")
    check_count(args.robust_models, 1000, "--robust-models")
    from validation.robust import robust_design

    r = robust_design(args.loop, args.robust_models)
    if args.output:
        write_json(args.output, r, "--output")
        print(f"wrote {args.output}", file=sys.stderr)
    ok = (r["robust"]["worst_slack_validation"] or -1.0) >= 0
    code = 0 if (ok or args.allow_fail) else 1
    if args.json:
        print(dump_json(r))
        return code
    print(f"design --robust {args.loop}: {r['structure']} over {r['models']} models "
          f"(samples + worst case), checked on {r['validation_samples']} fresh samples")
    rows = []
    for name in ("nominal", "robust"):
        d = r[name]
        rows.append({"design": name,
                     "gains": ", ".join(f"{k} {_fmt(v)}" for k, v in d["gains"].items()),
                     "worst slack (models)": f"{d['worst_slack_tuning_set']:+.3f}",
                     "worst slack (fresh)": f"{d['worst_slack_validation']:+.3f}",
                     "linear yield": f"{100 * d['validation_yield']:.1f} %"})
    print_table(rows, list(rows[0]))
    print("verdict: robust design meets the spec on every fresh sample" if ok else
          "verdict: robust design MISSES the spec on some fresh samples")
    return code


def verdict(table) -> str:
    """``all specs met`` or the missed ones with their achieved values."""
    missed = [r for r in table if not r.met]
    if not missed:
        return "verdict: all specs met"
    return "verdict: MISSED " + "; ".join(
        f"{r.name} ({r.kind} {_fmt(r.required)} {r.unit}, achieved {_fmt(r.achieved)})"
        for r in missed)


def _fmt(v) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)
