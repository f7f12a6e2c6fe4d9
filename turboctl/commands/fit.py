"""turboctl fit --plant P --data FILE... --free name[:lo:hi] ... --out FILE: estimate
parameters from measured records and write a calibrated parameter file."""

from __future__ import annotations

from plants.errors import SignalError
from plants.units import format_value, to_si

from ..common import (
    add_data_arguments,
    atomic_write_text,
    cell,
    load_plant,
    marked,
    out_of_range,
    output_file,
    parse_assignments,
    print_fits,
    print_table,
    save_figures,
    signal_value,
    stamp_comment,
    write_json,
)

# Heavy imports (linearize, design, validation's studies, python-control, scipy,
# matplotlib) stay inside the functions that use them: `turboctl --help` loads every
# command module, and they would add about a second to it.


def register(sub):
    p = sub.add_parser("fit", help="estimate plant parameters from measured records",
                       description="Fit the free parameters (bounded least squares with "
                       "exact sensitivities of the symbolic model) to measured records; "
                       "print estimates, confidence intervals, correlations and the fit "
                       "before and after; write a calibrated TOML parameter file "
                       "(plants.load and --params accept it).")
    add_data_arguments(p)
    p.add_argument("--free", required=True, action="append", metavar="NAME[:LO:HI]",
                   help="parameter to estimate, with bounds in units "
                   "(e.g. 'discharge_coefficient:0.4:0.9', 'piston_damping:400 N*s/m:1600 "
                   "N*s/m'); repeatable")
    p.add_argument("--noise", action="append", metavar="OUTPUT=STD",
                   help="measurement standard deviation of an output, e.g. "
                   "'piston_position=0.05 mm' (default: estimated from the data)")
    p.add_argument("--confidence", type=float, default=0.95, help="confidence level")
    p.add_argument("--max-evaluations", type=int, default=40,
                   help="most residual evaluations of the optimizer")
    p.add_argument("--out", required=True, metavar="FILE", type=output_file,
                   help="calibrated TOML file")
    p.add_argument("--json", metavar="FILE", type=output_file,
                   help="write the result as JSON")
    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def _difference(sig, value_si: float) -> float:
    """A noise level typed as a quantity is a difference: undo an offset unit's zero."""
    if sig.display_unit == sig.unit:
        return value_si
    return value_si - to_si(0.0, sig.display_unit, sig.unit)


def run(args):
    from validation.estimation import calibrated_toml, fit_data

    plant = load_plant(args.plant, args.set, args.params)
    noise = {}
    for k, v in parse_assignments(args.noise, "--noise").items():
        if k not in plant.output_names:
            raise SignalError(f"--noise {k}: plant {plant.name!r} has no output {k!r}")
        sig = plant.outputs[plant.output_index(k)]
        noise[k] = _difference(sig, signal_value(plant, k, v, check=False))
    result = fit_data(plant, args.data, args.free, ignore=args.ignore, outputs=args.output,
                      noise=noise or None, mode=args.initial, confidence=args.confidence,
                      max_nfev=args.max_evaluations)
    marks = "".join(f"# out_of_range: {m}\n" for m in out_of_range(args))
    atomic_write_text(args.out, stamp_comment() + marks + calibrated_toml(result),
                      option="--out")
    print(f"{plant.name}: {len(result.parameters)} parameter(s) fitted to "
          f"{len(result.records)} record(s), {result.n_residuals} residuals; "
          f"{result.message}")
    pct = round(100 * result.confidence)
    print_table([{
        "name": r["name"], "unit": r["unit"], "nominal": cell(r["nominal"], 6),
        "estimate": cell(r["estimate"], 6), f"{pct}% CI": f"[{cell(r['ci_low'], 5)}, "
        f"{cell(r['ci_high'], 5)}]", "change %": cell(r["change_percent"], 3),
        "note": "at bound" if r["at_bound"] else ""} for r in result.parameter_rows()],
        ["name", "unit", "nominal", "estimate", f"{pct}% CI", "change %", "note"])
    names = [fp.name for fp in result.parameters]
    if len(names) > 1:
        print("\ncorrelation")
        print_table([{"": row["name"], **{n: format_value(row[n], 3) for n in names}}
                     for row in result.correlation_rows()], [""] + names)
    print(f"\nresidual std {result.residual_std:.3g} (in noise standard deviations); cost "
          f"{result.cost_before:.4g} -> {result.cost_after:.4g}")
    print("\nbefore:")
    print_fits(result.before)
    print("\nafter:")
    print_fits(result.after)
    from ..common import confirm_written

    confirm_written(args.out, "calibrated parameters")
    if args.json:
        write_json(args.json, marked(result.as_dict(), args))
    if args.plot:
        save_figures(result.figures(), args.plot)
    return 0
