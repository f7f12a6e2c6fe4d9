"""turboctl bode --plant P --input I --output Y [--nonlinear] [--out FILE]: Bode plot."""

from __future__ import annotations

from plants.errors import SignalError
from plants.limits import MAX_SWEEP_POINTS, check_count
from plants.units import from_si

from ..common import (
    add_point_arguments,
    load_plant,
    operating_point,
    plot_file,
    print_table,
    save_figure,
    values,
)

# Heavy imports (numpy, linearize, design, validation's studies, python-control, scipy,
# matplotlib) stay inside the functions that use them: `turboctl --help` loads every
# command module, and must load none of them (tests/test_startup.py).

#: Most frequencies of the linear curve and of the sinestream (nonlinear runs).
MAX_NONLINEAR_POINTS = 1000  # each one nonlinear simulation


def register(sub):
    p = sub.add_parser(
        "bode", help="Bode plot of a linearized plant (optionally with the nonlinear "
        "sinestream estimate)",
        description="Frequency response of one channel of the exact linearization at an "
        "operating point (as for 'turboctl linearize'), in display units. --nonlinear "
        "overlays the sinestream estimate of the nonlinear plant (one small sinusoid at a "
        "time) and prints the largest differences. Without --out: a table.")
    add_point_arguments(p)
    p.add_argument("--input", required=True, metavar="NAME", help="input channel")
    p.add_argument("--output", required=True, metavar="NAME", help="output channel")
    p.add_argument("--fmin", type=float, default=0.1, help="lowest frequency [Hz]")
    p.add_argument("--fmax", type=float, default=1000.0, help="highest frequency [Hz]")
    p.add_argument("--points", type=int, default=200, help="frequencies of the linear curve")
    p.add_argument("--nonlinear", action="store_true",
                   help="overlay the sinestream estimate on the nonlinear plant")
    p.add_argument("--nonlinear-points", type=int, default=8,
                   help="sinestream frequencies (log-spaced from fmin to --nonlinear-fmax)")
    p.add_argument("--nonlinear-fmax", type=float, default=None,
                   help="highest sinestream frequency [Hz] (default: fmax, at most 100 Hz)")
    p.add_argument("--amplitude", metavar="VALUE", default=None,
                   help="sinestream amplitude (default 1 %% of the input's scale)")
    p.add_argument("--out", metavar="FILE", type=plot_file,
                   help="write a figure (.png, .pdf or .svg)")
    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def _gain_factor(plant, input_name, output_name):
    si, so = plant.signal(input_name), plant.signal(output_name)
    return (from_si(1.0, so.unit, so.display_unit) / from_si(1.0, si.unit, si.display_unit),
            f"{so.display_unit}/{si.display_unit}")


def run(args):
    import numpy as np

    from linearize import linearize
    from validation.frequency_response import linear_response, sinestream

    if not 0 < args.fmin < args.fmax < 1e9 or args.points < 2:
        raise SignalError("--fmin must be > 0 and below --fmax (finite); --points >= 2")
    check_count(args.points, MAX_SWEEP_POINTS, "--points")
    if args.nonlinear and not 1 <= args.nonlinear_points <= MAX_NONLINEAR_POINTS:
        raise SignalError(f"--nonlinear-points {args.nonlinear_points}: between 1 and "
                          f"{MAX_NONLINEAR_POINTS} (each is one nonlinear simulation)")
    if args.nonlinear_fmax is not None and not (args.nonlinear_fmax > 0
                                                and np.isfinite(args.nonlinear_fmax)):
        raise SignalError(f"--nonlinear-fmax {args.nonlinear_fmax}: a finite frequency "
                          f"above 0 Hz")
    plant = load(args)
    plant.input_index(args.input)  # a named input, before any --amplitude is read
    amp = None
    if args.amplitude is not None:
        amp = values(plant, [f"{args.input}={args.amplitude}"], "--amplitude",
                     check=False)[args.input]
        if not amp > 0:
            raise SignalError(f"--amplitude {args.amplitude}: must be above 0")
    op = operating_point(plant, args)
    sys = linearize(plant, op, inputs=[args.input], outputs=[args.output])
    f = np.geomspace(args.fmin, args.fmax, args.points)
    g = linear_response(sys, args.input, args.output, 2 * np.pi * f)
    factor, unit = _gain_factor(plant, args.input, args.output)
    est = None
    if args.nonlinear:
        fmax_nl = args.nonlinear_fmax or min(args.fmax, 100.0)
        if not args.fmin < fmax_nl:
            raise SignalError("--nonlinear-fmax must exceed --fmin")
        fn = np.geomspace(args.fmin, fmax_nl, max(args.nonlinear_points, 1))
        est = sinestream(plant, op, args.input, args.output, fn, amplitude=amp)
        cmp = est.compare(sys)
        print(cmp)
        print_table([{"frequency [Hz]": f"{fk:.4g}", "magnitude difference [dB]": f"{dm:.3g}",
                      "phase difference [deg]": f"{dp:.3g}"}
                     for fk, dm, dp in zip(cmp.frequencies, cmp.magnitude_error_db,
                                           cmp.phase_error_deg)],
                    ["frequency [Hz]", "magnitude difference [dB]", "phase difference [deg]"])
    if args.out:
        _plot(plant, args, f, g, factor, unit, est)
    else:
        rows = [{"frequency [Hz]": f"{fk:.4g}",
                 f"magnitude [dB {unit}]": f"{20 * np.log10(abs(gk) * abs(factor)):.4g}",
                 "phase [deg]": f"{ph:.4g}"}
                for fk, gk, ph in zip(f[::max(len(f) // 25, 1)], g[::max(len(f) // 25, 1)],
                                      np.degrees(np.unwrap(np.angle(g)))[::max(len(f) // 25,
                                                                               1)])]
        print_table(rows, list(rows[0]))
    return 0


def load(args):
    return load_plant(args.plant, args.set, args.params)


def _plot(plant, args, f, g, factor, unit, est):
    import matplotlib
    import numpy as np

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    phase = np.degrees(np.unwrap(np.angle(g)))
    ax1.semilogx(f, 20 * np.log10(np.abs(g) * abs(factor)), label="linear (exact)")
    ax2.semilogx(f, phase)
    if est is not None:
        ph = np.degrees(np.angle(est.response))
        # put the estimate on the linear curve's branch
        ref = np.interp(np.log(est.frequencies), np.log(f), phase)
        ph = ph + 360.0 * np.round((ref - ph) / 360.0)
        ax1.semilogx(est.frequencies, 20 * np.log10(est.magnitude * abs(factor)), "o",
                     label="nonlinear (sinestream)")
        ax2.semilogx(est.frequencies, ph, "o")
        ax1.legend()
    ax1.set_ylabel(f"magnitude [dB {unit}]")
    ax2.set_ylabel("phase [deg]")
    ax2.set_xlabel("frequency [Hz]")
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(f"{plant.name}: {args.input} -> {args.output}")
    fig.tight_layout()
    save_figure(fig, args.out, "--out")
