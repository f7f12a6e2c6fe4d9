"""Synthetic rig records of the IGV EHSA, for the README's measured-data examples.

``python3 -m validation.rig_records [DIR]`` (default ``rig``) writes four small records,
``run01.csv`` .. ``run04.csv``, in the CSV format of ``docs/measured-data.md``: the IGV
model with a discharge coefficient 20 % above and a piston friction 20 % below the
shipped (assumed) values (:data:`RIG_TRUTH`), driven like the seed's test rig (sec.
5.3-5.4, Figs 18-19): open-loop current steps 0.3 -> 0.1 A and 0.3 -> 0.7 A at 37 and 15
bar from a creeping piston, 0.3 s at 3 ms, with LVDT and pressure-transducer noise
(:data:`RIG_NOISE`) from a fixed seed. The same records every run (same numbers on the same
platform); a folder that already holds other files than these is refused, an existing
record is replaced whole (atomically).

Then, in that folder's parent, every README snippet with ``rig/*.csv`` runs:
``turboctl compare --plant igv --data rig/*.csv``, ``turboctl fit ...``, and the Python
``read_records(["rig/run01.csv", "rig/run02.csv"], igv)``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from .data import synthetic_record, write_record
from .errors import OutputError

__all__ = ["RIG_TRUTH", "RIG_NOISE", "RIG_CASES", "rig_plant", "write_rig_records"]

#: the rig's hardware: the parameters that differ from the shipped IGV set
RIG_TRUTH = {"discharge_coefficient": 0.78, "piston_damping": 640.0}
RIG_LABEL = "synthetic IGV with Cd 0.78 and piston damping 640 N s/m"
#: measurement noise (standard deviations, SI): LVDT 0.05 mm, pressures 0.2 bar
RIG_NOISE = {"piston_position": 5e-5, "pressure_a": 2e4, "pressure_b": 2e4}
#: (record, supply pressure [Pa], current after the step [A], rest position [m])
RIG_CASES = (("run01", 37e5, 0.1, 0.045), ("run02", 15e5, 0.7, 0.015),
             ("run03", 37e5, 0.7, 0.015), ("run04", 15e5, 0.1, 0.045))


def rig_plant():
    """The IGV EHSA with the rig's hardware (:data:`RIG_TRUTH`)."""
    import plants

    return plants.load("igv", RIG_TRUTH)


def write_rig_records(directory="rig", *, duration: float = 0.3, dt: float = 0.003,
                      seed: int = 17) -> list[Path]:
    """Write the rig records (:data:`RIG_CASES`) into ``directory``; returns their paths.

    Raises
    ------
    validation.errors.OutputError
        ``directory`` is a file, or a folder holding other files than these records.
    """
    from linearize import trim

    folder = Path(directory)
    names = {f"{case[0]}.csv" for case in RIG_CASES}
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{folder}: is a file; give a folder for the rig records")
    if folder.is_dir():
        other = sorted(p.name for p in folder.iterdir() if p.name not in names)
        if other:
            raise OutputError(f"{folder}: holds other files ({other[0]}...); give a new or "
                              f"an empty folder for the rig records")
    folder.mkdir(parents=True, exist_ok=True)
    rig = rig_plant()
    t = np.arange(0.0, duration + dt / 2, dt)
    paths = []
    for k, (name, ps, i1, y0) in enumerate(RIG_CASES):
        # the piston creeping at the null current, as on the bench before the step
        op = trim(rig, fix={"piston_position": y0, "current": 0.3, "supply_pressure": ps},
                  derivatives={"piston_position": None})
        inputs = {"current": np.where(t < 0.02, 0.3, i1), "supply_pressure": ps}
        group = f"{ps / 1e5:.0f}bar_{i1:.1f}A"
        rec = synthetic_record(rig, t, inputs, x0=op, outputs=list(RIG_NOISE),
                               noise=RIG_NOISE, seed=seed + k, name=name,
                               metadata={"group": group, "rig": RIG_LABEL})
        paths.append(write_record(folder / f"{name}.csv", rec, rig))
    return paths


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0
    if len(argv) > 1:
        print("usage: python3 -m validation.rig_records [DIR]", file=sys.stderr)
        return 2
    try:
        paths = write_rig_records(argv[0] if argv else "rig")
    except OutputError as exc:
        print(f"validation.rig_records: error: {exc}", file=sys.stderr)
        return 2
    for p in paths:
        print(f"wrote {p}", file=sys.stderr)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
