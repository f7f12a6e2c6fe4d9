"""Rig calibration walk-through: synthetic rig data of the IGV EHSA -> comparison ->
fitted parameters -> calibrated parameter file -> redesigned position loop.

The "rig" is the IGV model with a discharge coefficient 20 % above and a piston friction
20 % below the shipped (assumed) values, recorded like the seed's test rig (sec. 5.3-5.4):
open-loop current steps 0.3 -> 0.1 A and 0.3 -> 0.7 A (Figs 18-19) at 15 and 37 bar,
repeated, with LVDT and pressure-transducer noise. The walk-through then

1. writes the records as CSV files (the format of docs/measured-data.md) and reads them
   back, as one would read real rig files;
2. compares the shipped model with them (the seed's deviation, NRMSE, transient speed,
   settling time; repeatability of the repeats);
3. fits ``discharge_coefficient`` and ``piston_damping`` with exact sensitivities and
   writes ``igv_calibrated.toml``, which ``plants.load("igv", path)`` accepts;
4. redesigns the IGV position loop (``design``) on the calibrated plant at 15 bar and
   checks the nominal design on it.

Run: ``python examples/rig_calibration.py [--out DIR] [--short]``; it writes into
``rig_calibration_output/`` (or DIR), which git ignores. The README's smaller records:
``python3 -m validation.rig_records rig``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import plants
from linearize import trim
from validation.compare import compare
from validation.data import read_records, synthetic_record, write_record
from validation.estimation import fit, write_calibrated
from validation.rig_records import RIG_NOISE, RIG_TRUTH

TRUTH = RIG_TRUTH   # the rig's hardware: Cd 0.78, piston damping 640 N s/m
NOISE = RIG_NOISE   # LVDT 0.05 mm, pressures 0.2 bar
STEPS = [(0.1, 0.045), (0.7, 0.015)]   # (current after the step [A], rest position [m])
PRESSURES = [37e5, 15e5]


def make_rig_data(directory: Path, repeats: int, duration: float, dt: float) -> list[Path]:
    """Write the synthetic rig records as CSV; returns their paths."""
    rig = plants.load("igv", TRUTH)
    t = np.arange(0.0, duration + dt / 2, dt)
    paths = []
    for ps in PRESSURES:
        for i1, y0 in STEPS:
            op = trim(rig, fix={"piston_position": y0, "current": 0.3, "supply_pressure": ps},
                      derivatives={"piston_position": None})
            inputs = {"current": np.where(t < 0.02, 0.3, i1), "supply_pressure": ps}
            group = f"{ps / 1e5:.0f}bar_{i1:.1f}A"
            for k in range(repeats):
                name = f"{group}_run{k + 1:02d}"
                rec = synthetic_record(rig, t, inputs, x0=op, outputs=list(NOISE),
                                       noise=NOISE, seed=hash((ps, i1, k)) % 2**32,
                                       name=name, metadata={"group": group})
                paths.append(write_record(directory / f"{name}.csv", rec, rig))
    return paths


def print_comparison(c) -> None:
    print(f"  {'record':18s} {'output':16s} {'dev %':>6s} {'NRMSE %':>8s} "
          f"{'speed err %':>11s} {'settling diff s':>15s}")
    for r in c.fit_rows():
        if r["output"] != "piston_position":
            continue
        se = "-" if r["speed_error_percent"] is None else f"{r['speed_error_percent']:.1f}"
        sd = "-" if r["settling_difference"] is None else f"{r['settling_difference']:.3f}"
        print(f"  {r['record']:18s} {r['output']:16s} {r['deviation_percent']:6.1f} "
              f"{r['nrmse_percent']:8.2f} {se:>11s} {sd:>15s}")


def redesign(nominal, calibrated, supply_pressure: float) -> dict:
    """Tune the IGV loop on both plants; the nominal controller on the calibrated plant."""
    try:
        from design.analysis import loop_metrics
        from design.plant_loops import ehsa_loop
        from design.registry import default_spec
        from design.tuning import tune
    except ImportError as exc:  # pragma: no cover - the design stage is optional here
        print(f"  design stage not available ({exc}); linear models only")
        return {}
    spec = default_spec("igv")
    out = {}
    for label, plant in (("nominal", nominal), ("calibrated", calibrated)):
        loop = ehsa_loop("igv", supply_pressure, plant=plant)
        d = tune(loop, spec, "pi")
        out[label] = d
        print(f"  {label:10s}: {d.loop.describe()}")
        m = d.metrics
        print(f"              PM {m['phase_margin_deg']:.1f} deg, GM "
              f"{m['gain_margin_db']:.1f} dB, BW {m['bandwidth_hz']:.2f} Hz, overshoot "
              f"{m['overshoot_pct']:.2f} %, all specs met: {d.met}")
    cal_loop = ehsa_loop("igv", supply_pressure, plant=calibrated)
    m = loop_metrics(cal_loop.with_controller(out["nominal"].controller))
    out["nominal_on_calibrated"] = m
    print(f"  nominal controller on the calibrated plant: PM {m['phase_margin_deg']:.1f} deg, "
          f"GM {m['gain_margin_db']:.1f} dB, BW {m['bandwidth_hz']:.2f} Hz, overshoot "
          f"{m['overshoot_pct']:.2f} %")
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="rig_calibration_output", help="output directory")
    ap.add_argument("--short", action="store_true",
                    help="one repeat of short records, no figures (the test's mode)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    repeats, duration, dt = (1, 0.3, 0.003) if args.short else (3, 0.45, 0.002)

    print("1. synthetic rig data (IGV EHSA, Cd +20 %, piston friction -20 %)")
    paths = make_rig_data(out / "data", repeats, duration, dt)
    nominal = plants.load("igv")
    records = read_records(paths, nominal)
    print(f"   {len(records)} records in {out / 'data'}")

    print("2. shipped model against the rig")
    before = compare(nominal, records)
    print_comparison(before)
    for r in before.repeat_rows():
        if r["output"] == "piston_position":
            print(f"   repeats {r['group']}: std {r['std']:.3f} mm, repeatability "
                  f"{r['repeatability']:.3f} mm (95 %), ISO limit {r['repeatability_limit']:.3f}"
                  f" mm")

    print("3. fit discharge_coefficient and piston_damping")
    result = fit(nominal, records, ["discharge_coefficient", "piston_damping:400:1600"])
    for row in result.parameter_rows():
        truth = TRUTH[row["name"]]
        print(f"   {row['name']:22s} nominal {row['nominal']:8.4g}  estimate "
              f"{row['estimate']:8.4g}  95 % CI [{row['ci_low']:.4g}, {row['ci_high']:.4g}]"
              f"  truth {truth:.4g}  {row['unit']}")
    print(f"   correlation {result.correlation[0, 1]:.2f}; residual std "
          f"{result.residual_std:.2f} noise std; {result.message}")
    toml_path = write_calibrated(out / "igv_calibrated.toml", result)
    calibrated = plants.load("igv", toml_path)
    after = compare(calibrated, records, label="calibrated")
    print(f"   written {toml_path}; calibrated model against the rig:")
    print_comparison(after)
    if not args.short:
        from turboctl.common import save_figures

        save_figures(result.figures(), out / "figures")

    print("4. the IGV position loop at 15 bar, redesigned on the calibrated plant")
    designs = redesign(nominal, calibrated, 15e5)
    return {"records": records, "before": before, "after": after, "fit": result,
            "calibrated": calibrated, "designs": designs, "toml": toml_path}


if __name__ == "__main__":
    main(sys.argv[1:])
