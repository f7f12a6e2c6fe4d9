"""turboctl robust --loop LOOP --samples N --out DIR: Monte Carlo of a shipped loop over
its plant's uncertainty, sensitivity ranking and worst case (validation.robust)."""

from __future__ import annotations

import sys
from pathlib import Path

from ..common import (
    BadValue,
    add_allow_fail_option,
    count_option,
    output_folder,
    save_figure,
    write_csv,
    write_json,
)

# Heavy imports (validation.robust: design, python-control, scipy; joblib, dask) stay
# inside run(): `turboctl --help` loads every command module.

LOOPS = ("igv", "pts", "fcu", "governor")
MARKER = "turboctl's marker (.turboctl-robust, format turboctl-robust/1)"


def _is_robust_folder(path) -> bool:
    from validation.robust import is_robust_folder

    return is_robust_folder(path)


def _count(text: str) -> int:
    return count_option(text)


def _seed(text: str) -> int:
    text = text.strip()
    if not text.isdigit() or len(text) > 18:
        raise BadValue(f"seed {text[:40]!r} must be a whole number >= 0")
    return int(text)


def _fraction(text: str) -> float:
    t = text.strip()
    try:
        value = float(t[:-1]) / 100.0 if t.endswith("%") else float(t)
    except ValueError:
        raise BadValue(f"{text[:40]!r}: a fraction (0.95) or a "
                                         f"percentage (95%)") from None
    if not 0.0 <= value <= 1.0:
        raise BadValue(f"{text[:40]!r}: must lie in 0 .. 1 (0 .. 100 %)")
    return value


def register(sub):
    p = sub.add_parser(
        "robust", help="Monte Carlo of a shipped loop over parameter uncertainty: yield, "
        "sensitivity, worst case",
        description="Sample the loop's plant over its uncertainty file (manufacturing "
        "tolerances, oil or fuel temperature, entrained air, supply pressure, engine "
        "health; docs/robustness.md), trim and linearize every sample at its own "
        "operating point, evaluate the shipped design there (PM, GM, disk margin, "
        "bandwidth, Ms, overshoot, settling, steady error) and run a small nonlinear "
        "closed-loop step; report the yield per spec and overall with a 95 % "
        "Clopper-Pearson interval, the worst sample (reproducible from the seed and its "
        "index), a sensitivity ranking and the worst case over the uncertainty box. "
        "Samples run on every core (joblib) or on a Dask cluster (--scheduler, or "
        "$TURBOCTL_SCHEDULER); results are identical on any backend. DIR receives "
        "robust.json, samples.csv, sensitivity.csv, histograms.png, cdf.png and the sample "
        "cache: an interrupted run resumes when rerun with the same inputs. Exit 1 when "
        "the overall yield is below --yield-target, unless --allow-fail.")
    p.add_argument("--loop", required=True, choices=LOOPS, help="which loop")
    p.add_argument("--samples", type=_count, default=200, metavar="N",
                   help="Monte Carlo samples (default %(default)s)")
    p.add_argument("--uncertainty", metavar="FILE",
                   help="uncertainty file (default: the plant's shipped "
                   "plants/data/<plant>.uncertainty.toml)")
    p.add_argument("--design", metavar="FILE",
                   help="a schedule or design artifact ('schedule --json', 'design --json') "
                   "instead of the shipped schedule")
    p.add_argument("--seed", type=_seed, default=0, help="random seed (default 0)")
    p.add_argument("--jobs", type=_count, metavar="J",
                   help="local worker processes (default: every core; 1: in this process)")
    p.add_argument("--scheduler", metavar="ADDR",
                   help="run on this Dask scheduler (tcp://HOST:8786; default "
                   "$TURBOCTL_SCHEDULER, else the local cores)")
    p.add_argument("--yield-target", type=_fraction, default=0.95, metavar="Y",
                   help="overall yield required (default 0.95)")
    p.add_argument("--worst-case-budget", type=int, default=400, metavar="EVALS",
                   help="linear evaluations of the worst-case search (0: skip it; "
                   "default %(default)s)")
    p.add_argument("--tune", action="store_true",
                   help="also tune the loop's fixed-structure controller over the first "
                   "--tune-models samples and the worst case (multi-model tuning) and show "
                   "it next to the shipped fixed design, both checked on fresh samples")
    p.add_argument("--tune-models", type=_count, default=12, metavar="M",
                   help="samples in the robust tuning's model set (default %(default)s)")
    p.add_argument("--no-sensitivity", action="store_true",
                   help="skip the sensitivity ranking (2 linear evaluations per uncertain "
                   "quantity)")
    p.add_argument("--no-nonlinear", action="store_true",
                   help="skip the nonlinear step of each sample (linear metrics only)")
    p.add_argument("--out", required=True, metavar="DIR",
                   type=output_folder(_is_robust_folder, MARKER), help="output folder")
    add_allow_fail_option(p, "the yield is below the target")
    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def run(args):
    from linearize.executor import StderrProgress, resolve_scheduler
    from validation.robust import (
        MAX_SAMPLES,
        check_resume,
        inputs_hash,
        robust_context,
        robust_run,
    )

    if not 0 <= args.worst_case_budget <= 100_000:
        raise ValueError(f"--worst-case-budget {args.worst_case_budget}: give 0 .. 100000")
    if args.samples > MAX_SAMPLES:
        raise ValueError(f"--samples {args.samples}: at most {MAX_SAMPLES}")
    if args.tune_models > 1000:
        raise ValueError(f"--tune-models {args.tune_models}: at most 1000")
    scheduler = resolve_scheduler(args.scheduler)
    ctx = robust_context(args.loop, args.uncertainty, args.seed, args.design,
                         nonlinear=not args.no_nonlinear)
    out = Path(args.out)
    check_resume(out, inputs_hash(ctx, args.samples))
    result = robust_run(ctx, args.samples, out=out, jobs=args.jobs, scheduler=scheduler,
                        progress=StderrProgress(f"robust {args.loop}"),
                        yield_target=args.yield_target,
                        worst=args.worst_case_budget > 0, worst_budget=args.worst_case_budget,
                        sensitivities=not args.no_sensitivity, tune=args.tune,
                        tune_models=args.tune_models)
    data = result.to_dict()
    write_json(out / "robust.json", data, option="--out")
    write_csv(out / "samples.csv", result.samples_csv(), option="--out")
    write_csv(out / "sensitivity.csv", result.sensitivity_csv(), option="--out")
    for name, fig in result.figures().items():
        save_figure(fig, out / f"{name}.png", option="--out")
    _print_summary(result, data, out)
    return 0 if (result.passed or args.allow_fail) else 1


def result_has_nonlinear(wc: dict) -> bool:
    return any(k.startswith("nonlinear") for k in (wc.get("checks") or {}))


def _print_summary(result, data, out) -> None:
    y = data["yields"]
    print(f"robust {result.loop}: {result.samples} samples, seed {result.seed}, "
          f"{y['overall']['failed_samples']} failed samples")
    for name, row in y.items():
        lo, hi = row["interval"]
        print(f"  yield {name:32s} {100 * row['yield']:6.2f} %  "
              f"(95 % CI {100 * lo:.2f} .. {100 * hi:.2f} %)")
    for key, w in data["worst_samples"].items():
        print(f"  worst sample by {key}: index {w['index']} ({key} {w['value']:.4g})")
    wc = data["worst_case"]
    if wc and wc.get("found"):
        mc = wc["monte_carlo_minimum"]
        print(f"  worst case {wc['objective']}: {wc['value']:.4g} (Monte Carlo minimum "
              f"{mc:.4g}); the checks at that point"
              f"{' with the nonlinear step' if result_has_nonlinear(wc) else ''}: "
              f"{'passed' if wc['passed'] else 'FAILED'}")
    top = [r for r in data["sensitivity"] if r["metric"] == "disk_margin"][:3]
    if top:
        print("  disk margin most sensitive to: " + ", ".join(
            f"{r['parameter']} ({r['finite_difference']:+.3g})" for r in top))
    rt = data.get("robust_tuning")
    if rt:
        print(f"  robust tuning ({rt['structure']}, {rt['models']} models, checked on "
              f"{rt['validation_samples']} fresh samples):")
        for name in ("nominal", "robust"):
            d = rt[name]
            gains = ", ".join(f"{k} {v:.4g}" for k, v in d["gains"].items())
            vy = d["validation_yield"]
            print(f"    {name:8s} {gains}: worst spec slack {d['worst_slack_tuning_set']:+.3f} "
                  f"(model set), {d['worst_slack_validation']:+.3f} (fresh samples), linear "
                  f"yield {'-' if vy is None else f'{100 * vy:.1f} %'}")
    verdict = "met" if result.passed else "NOT met"
    print(f"verdict: overall yield {100 * result.overall_yield:.2f} % vs target "
          f"{100 * result.yield_target:.0f} %: {verdict}; {out}/robust.json")
    if not result.passed:
        print(f"robust {result.loop}: yield below target", file=sys.stderr)
