"""turboctl linearize --plant P [--at name=value ...] [--json]: exact linear model."""

from __future__ import annotations

from ..common import (
    add_point_arguments,
    ambient_json,
    dump_json,
    load_plant,
    marks,
    model_json,
    operating_point,
    print_table,
)

# Heavy imports (numpy, linearize, design, validation's studies, python-control, scipy,
# matplotlib) stay inside the functions that use them: `turboctl --help` loads every
# command module, and must load none of them (tests/test_startup.py).


def register(sub):
    p = sub.add_parser(
        "linearize", help="exact linear model at an operating point",
        description="Linearize a plant exactly (symbolic Jacobians) at an operating point. "
        "Without --at: the plant's nominal operating point (for an EHSA: the null current "
        "at mid-stroke). With --at: those signals are fixed and, unless --free says "
        "otherwise, as many inputs are solved for as states or outputs are fixed (those "
        "that leave the best-conditioned problem, e.g. an EHSA's current). --json prints "
        "A, B, C, D, the signal names and the operating point (SI), from which any script "
        "can rebuild the model.")
    add_point_arguments(p)
    p.add_argument("--input", action="append", metavar="NAME",
                   help="input channel to keep (repeatable; default all)")
    p.add_argument("--output", action="append", metavar="NAME",
                   help="output channel to keep (repeatable; default all)")
    p.add_argument("--json", action="store_true", help="print the model as JSON")
    from ..common import with_defaults

    with_defaults(p)
    p.set_defaults(func=run)


def run(args):
    import numpy as np

    from linearize import linearize

    plant = load_plant(args.plant, args.set, args.params)
    op = operating_point(plant, args)
    sys = linearize(plant, op, inputs=args.input, outputs=args.output)
    if args.json:
        print(dump_json(dict(model_json(plant, sys, op), **ambient_json(plant, op, args),
                             **marks(args))))
        return 0
    print(f"{plant.name}: {sys.nstates} states, {sys.ninputs} inputs, {sys.noutputs} outputs "
          f"at the operating point (residual {op.residual_norm:.2g})")
    rows = []
    for lam in sorted(np.linalg.eigvals(np.asarray(sys.A)), key=lambda v: (abs(v), v.imag)):
        if lam.imag < 0:
            continue
        wn = abs(lam)
        rows.append({"pole [1/s]": f"{lam.real:.5g}" + (f" +/- {lam.imag:.5g}j"
                                                        if lam.imag > 0 else ""),
                     "frequency [Hz]": f"{wn / (2 * np.pi):.4g}",
                     "damping": f"{-lam.real / wn:.3g}" if wn > 0 else "-"})
    print_table(rows, ["pole [1/s]", "frequency [Hz]", "damping"])
    return 0


