"""Benchmark: our trim + exact linearization against python-control's generic path.

Per operating point of each hydraulic plant: the time of ``linearize.trim`` +
``linearize.linearize`` (warm: the compiled CasADi functions are cached per plant and
specification structure, as in a sweep; the one-off build cost is printed separately)
against ``control.find_operating_point`` + ``control.linearize`` on ``plant.nlsys()``
(the same CasADi graph behind python-control's callbacks), the ratio, and the largest
error of python-control's Jacobians against ours:

- ``J err (scaled)``: ``max |J_pc - J| / max |row of J|`` with each entry scaled to the
  signal scales (``J_ij * scale_j / scale_i``);
- ``J err (entry)``: the largest relative error of an entry that is at least 1e-3 of its
  scaled row's largest (python-control's forward difference has a fixed absolute step of
  1e-6, whatever the variable's magnitude).

Run: ``python bench/bench_linearize.py [--repeat N]``. Prints a table; target: trim +
linearize <= 5 ms per point.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import control  # noqa: E402
from _common import best_of  # noqa: E402

import plants  # noqa: E402
from linearize import jacobians, linearize, trim  # noqa: E402


def cases():
    """(plant, label, trim keywords, python-control index arguments)."""
    out = []
    for name in ("igv", "pts"):
        if name not in plants.available():
            continue
        plant = plants.load(name)
        stroke = plant.params.stroke
        for frac, supply in ((0.5, 37e5), (0.5, 15e5), (0.1, 37e5), (0.9, 26e5)):
            fix = {"piston_position": frac * stroke, "supply_pressure": supply,
                   "load_force": 0.0}
            out.append((plant, f"hold {frac:.0%} stroke, {supply / 1e5:.0f} bar",
                        dict(fix=fix, free=["current"]), fix, ["current"]))
    if "fcu" in plants.available():
        fcu = plants.load("fcu")
        for current in (0.2, 0.4, 0.6):
            fix = {"current": current}
            out.append((fcu, f"current {current} A", dict(fix=fix), fix, []))
    if "engine" in plants.available():  # for information: the target is for hydraulics
        eng = plants.load("engine")
        fuel = eng.nominal_inputs()[eng.input_index("fuel_flow")]
        for frac in (0.8, 1.0):
            fix = {"fuel_flow": frac * fuel}
            out.append((eng, f"fuel {frac:.0%} nominal", dict(fix=fix), fix, []))
    return out


def python_control_point(plant, fix, free):
    """find_operating_point with the same knowns, from the same initial guess."""
    sysnl = plant.nlsys()
    x0 = plant.nominal_state()
    u0 = plant.nominal_inputs()
    ix = [plant.state_index(n) for n in fix if n in plant.state_names]
    for n, v in fix.items():
        if n in plant.state_names:
            x0[plant.state_index(n)] = v
        else:
            u0[plant.input_index(n)] = v
    iu = [i for i, n in enumerate(plant.input_names) if n not in free]
    return sysnl, x0, u0, ix, iu


def entry_error(plant, ours, theirs) -> float:
    from linearize.verification import scaled_blocks

    worst = 0.0
    for rs, os_ in zip(scaled_blocks(plant, ours), scaled_blocks(plant, theirs)):
        rowmax = np.max(np.abs(rs), axis=1, keepdims=True)
        mask = (np.abs(rs) >= 1e-3 * rowmax) & (rowmax > 0)
        if mask.any():
            worst = max(worst, float(np.max(np.abs(os_ - rs)[mask] / np.abs(rs)[mask])))
    return worst


def scaled_error(plant, ours, theirs) -> float:
    from linearize.verification import jacobian_error

    return jacobian_error(plant, ours, theirs)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20, help="timing repetitions (best of)")
    args = ap.parse_args(argv)
    rows = []
    for plant, label, trim_kw, fix, free in cases():
        # one-off build (first call for this plant and structure)
        t = time.perf_counter()
        trim(plant, **trim_kw)
        build = time.perf_counter() - t

        def ours(plant=plant, trim_kw=trim_kw):
            op = trim(plant, **trim_kw)
            return op, linearize(plant, op)

        t_ours, (op, sys_ours) = best_of(ours, args.repeat)
        sysnl, x0, u0, ix, iu = python_control_point(plant, fix, free)

        def theirs(sysnl=sysnl, x0=x0, u0=u0, ix=ix, iu=iu):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                opc = control.find_operating_point(sysnl, x0, u0, state_indices=ix or None,
                                                   input_indices=iu or None,
                                                   return_result=True)
            if opc.states is None:
                raise RuntimeError("python-control found no operating point")
            return opc, opc.result, control.linearize(sysnl, opc.states, opc.inputs)

        t_pc, (opc, result, sys_pc) = best_of(theirs, max(args.repeat // 4, 2))
        ref = jacobians(plant, op)
        # python-control's linearization at OUR point (Jacobian accuracy alone) ...
        sys_pc_at_ours = control.linearize(sysnl, op.states, op.inputs)
        pc_mats = tuple(np.asarray(getattr(sys_pc_at_ours, m)) for m in "ABCD")
        # ... and how far its own trim lands
        res_pc = np.max(np.abs(plant.rhs(opc.states, opc.inputs) / plant.state_scales()))
        k_in = plant.input_index(plant.input_names[0])
        cur = f"{opc.inputs[k_in]:.5g}/{op.inputs[k_in]:.5g}"
        rows.append({
            "plant": plant.name, "point": label, "ours [ms]": f"{t_ours * 1e3:.3f}",
            "build [ms]": f"{build * 1e3:.0f}", "python-control [ms]": f"{t_pc * 1e3:.1f}",
            "ratio": f"{t_pc / t_ours:.0f}",
            "J err (scaled)": f"{scaled_error(plant, ref, pc_mats):.2g}",
            "J err (entry)": f"{entry_error(plant, ref, pc_mats):.2g}",
            "pc residual": f"{res_pc:.2g}" + ("" if result.success else " (fail)"),
            "first input pc/ours": cur,
        })
    cols = list(rows[0])
    widths = [max(len(c), *(len(r[c]) for r in rows)) for c in cols]
    print("  ".join(c.ljust(w) for c, w in zip(cols, widths)))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print("  ".join(r[c].ljust(w) for c, w in zip(cols, widths)))
    ours_ms = [float(r["ours [ms]"]) for r in rows if r["plant"] in ("igv", "pts", "fcu")]
    print(f"\nours: median {np.median(ours_ms):.3f} ms, max {max(ours_ms):.3f} ms per point "
          f"for the hydraulic plants (target <= 5 ms); speed-up median "
          f"{np.median([float(r['ratio']) for r in rows]):.0f}x")


if __name__ == "__main__":
    main()
