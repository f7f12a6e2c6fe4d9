"""Engine protection data: acceleration and deceleration schedules (Wf/P3 against corrected
HP speed), designed from the model, shipped as data, and the FCU authority check.

- :func:`design_schedules` designs both schedules on the engine plant (method below);
- :class:`~design.engine_schedules.EngineSchedules` holds them and
  :func:`~design.engine_schedules.load_schedules` reads and validates the data file
  (:mod:`design.engine_schedules`, re-exported here; the limiter selection reads it from
  there, so that this module may use the governor's vane schedules);
- :func:`fcu_authority` compares the FCU's full-opening delivery with the fuel the
  acceleration schedule asks for at ISA and on the cold day;
- ``python3 -m design.protection --write`` regenerates the shipped file after the engine
  is recalibrated, ``--check`` recomputes and compares (exit 1 when they differ).

Method (docs/design.md, Limiters and protection). The operating line is trimmed at
corrected HP speeds ``N_c = N_HP / sqrt(T_1 / 288.15 K)`` from 68 % to 115 % of the
design value (idle is 70-73 % with the vanes scheduled), ISA sea level, vanes on
:func:`design.governor.default_vane_schedules`, the PT speed held on a line from its
idle value (at idle HP speed) to rated (at 100 %), fuel and load torque solved. At each
point an acceleration is taken as quasi-steady with the rotors frozen (the classic first
instant of a fuel step: the three spool speeds held, their equations dropped, the gas
path steady): the fuel is raised until the first of HPC surge margin =
``hpc_surge_margin_min``, LPC surge margin = ``lpc_surge_margin_min`` or TIT =
``tit_limit`` is reached; its ``Wf/P3`` is the schedule's maximum. Where the steady
operating line itself has less than a minimum margin (the LPC below about 85 % with the
assumed vane schedules) the schedule cannot keep it; there it sits
``accel_floor_excess`` above the steady ``Wf/P3`` (the engine must still accelerate) and
the breakpoint says so (``governed_by = "floor"``). The deceleration schedule is the
frozen-rotor fuel at which the combustor fuel-air ratio is ``(1 + flameout_margin)``
times the flameout limit.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

import casadi as ca
import numpy as np

import plants
from linearize.errors import TrimError
from plants.errors import ParameterError
from plants.units import from_si

from .engine_schedules import (
    DEFAULT_PATH,
    HPC_SURGE_MARGIN_MIN,
    LPC_SURGE_MARGIN_MIN,
    RATIO_SI,
    RATIO_UNIT,
    SPEED_SI,
    SPEED_UNIT,
    STANDARD_TEMPERATURE,
    EngineSchedules,
    corrected_speed,
    load_schedules,
)

#: the deceleration schedule keeps the fuel-air ratio this fraction above flameout
FLAMEOUT_MARGIN = 0.20
#: where no margin can be kept, the acceleration schedule's excess over the steady line
ACCEL_FLOOR_EXCESS = 0.05
#: where the steady line lacks a surge-margin minimum, how far below the steady line's own
#: margin the acceleration schedule may take it [-] (validation.engine_transients checks
#: the same requirement: TransientLimits.surge_allowance)
SURGE_ALLOWANCE = 0.02
#: the TIT the acceleration schedule may reach at frozen rotors [K]: the transient
#: material limit the studies check (validation.engine_transients.TransientLimits.tit),
#: below the TIT limiter's 2200 K (the seed's, sec. 3.8)
ACCEL_TIT_LIMIT = 1700.0
#: where the design operating line has the PT at its idle speed (below it the line holds
#: the PT there): about the corrected HP speed of ground idle with the vanes scheduled
IDLE_LINE_FRACTION = 0.70
#: corrected HP speed breakpoints, fractions of the design corrected HP speed (below the
#: first no steady state with a non-negative load: the opened PTS; the schedules clamp)
SPEED_FRACTIONS = (0.68, 0.70, 0.725, 0.75, 0.80, 0.85, 0.90, 0.95, 1.00, 1.05, 1.10, 1.15)

__all__ = ["EngineSchedules", "design_schedules", "load_schedules", "schedules_toml",
           "write_schedules", "check_schedules", "fcu_authority", "fcu_max_delivery",
           "DEFAULT_PATH", "HPC_SURGE_MARGIN_MIN", "LPC_SURGE_MARGIN_MIN", "FLAMEOUT_MARGIN",
           "ACCEL_FLOOR_EXCESS", "SPEED_FRACTIONS"]

# ------------------------------------------------------------------ design
def _vane_angles(engine, corrected):
    from .governor import default_vane_schedules
    y = engine.output(engine.nominal_state())
    design = corrected_speed(y[engine.output_index("hp_speed")], y[engine.output_index("T1")])
    vs = default_vane_schedules(design)
    return {k: vs[k](corrected, warn=False)[0] for k in vs}, design


def operating_line(engine=None, fractions: Sequence[float] = SPEED_FRACTIONS):
    """Steady operating points at ``fractions`` of the design corrected HP speed (ISA sea
    level; vanes on their schedules; PT speed from idle to rated; fuel and load torque
    solved), by continuation from the design point. Returns ``[(fraction, op), ...]``
    in increasing speed."""
    from linearize import nominal_operating_point, trim
    engine = engine or plants.load("engine")
    nominal = nominal_operating_point(engine)
    _, design = _vane_angles(engine, 1.0)
    pt_rated = float(nominal.state("pt_speed"))
    pt_idle = float(engine.params.pt_speed_idle)
    # the PT at its idle speed up to the vane-scheduled idle's corrected HP speed (the
    # opened PTS runs the gas generator faster at the ground-idle load: 72 % at ISA)
    idle_frac = max(float(engine.params.hp_speed_idle) / design, IDLE_LINE_FRACTION)
    points, op = {}, nominal
    # continuation: down from the design point, then up from it
    for branch in (sorted([f for f in fractions if f <= 1.0], reverse=True),
                   sorted(f for f in fractions if f > 1.0)):
        op = nominal
        for frac in branch:
            n = frac * design
            ang, _ = _vane_angles(engine, n)
            pt = float(np.interp(frac, [idle_frac, 1.0], [pt_idle, pt_rated]))
            op = trim(engine, fix={"hp_speed": n, "pt_speed": pt, "igv_angle": ang["igv"],
                                   "pts_angle": ang["pts"]},
                      free=["fuel_flow", "load_torque"], initial=op)
            points[frac] = op
    return [(f, points[f]) for f in sorted(points)]


def _frozen_rotor(engine, op, constraint: str, value: float, vanes):
    """Frozen-rotor point: the spool speeds of ``op`` held (equations dropped), inputs
    of ``op``, the fuel solved so that output ``constraint`` equals ``value``."""
    from linearize import trim
    fix = {s: float(op.state(s)) for s in ("lp_speed", "hp_speed", "pt_speed")}
    fix.update({"igv_angle": vanes["igv"], "pts_angle": vanes["pts"],
                "load_torque": float(op.input("load_torque")), constraint: value})
    return trim(engine, fix=fix, free=["fuel_flow"], initial=op,
                derivatives={s: None for s in ("lp_speed", "hp_speed", "pt_speed")})


def design_schedules(engine=None, *, hpc_margin: float = HPC_SURGE_MARGIN_MIN,
                     lpc_margin: float = LPC_SURGE_MARGIN_MIN,
                     flameout_margin: float = FLAMEOUT_MARGIN,
                     floor_excess: float = ACCEL_FLOOR_EXCESS,
                     surge_allowance: float = SURGE_ALLOWANCE,
                     fractions: Sequence[float] = SPEED_FRACTIONS) -> EngineSchedules:
    """Design the acceleration and deceleration schedules on ``engine`` (module notes).

    Returns
    -------
    EngineSchedules
        ``design`` holds the targets and, per breakpoint, the steady and scheduled
        ``Wf/P3``, the frozen-rotor margins and TIT at the schedule, and the fuel-air
        ratio at the deceleration schedule.
    """
    engine = engine or plants.load("engine")
    # the transient (material) TIT limit, not the TIT limiter's 2200 K: an acceleration
    # on the schedule must not take TIT past what the transient studies allow
    tit_limit = min(float(engine.params.tit_limit), ACCEL_TIT_LIMIT)
    far_min = (1.0 + flameout_margin) * float(engine.params.flameout_fuel_air_ratio)
    targets = {"hpc": ("hpc_surge_margin", hpc_margin), "lpc": ("lpc_surge_margin", lpc_margin),
               "tit": ("tit", tit_limit)}
    speeds, acc, dec, gov, rows = [], [], [], [], []
    for frac, op in operating_line(engine, fractions):
        n_c = corrected_speed(float(op.output("hp_speed")), float(op.output("T1")))
        vanes, _ = _vane_angles(engine, n_c)
        p3 = float(op.output("p3"))
        steady = float(op.input("fuel_flow")) / p3
        best, which, at = math.inf, "floor", None
        past_tit_limit = False
        # a surge margin the steady line already lacks cannot be kept by any excess fuel:
        # there the target is the steady line's own margin less the allowance (the
        # transient may go that much below it; the transient studies check the same)
        for key, (out, value) in targets.items():
            now = float(op.output(out))
            if key != "tit" and now < value + surge_allowance:
                value = now - surge_allowance
            room = now - value if key != "tit" else value - now
            if room <= 0:
                # the steady line past the TIT limit: no excess fuel beyond the floor
                past_tit_limit = past_tit_limit or key == "tit"
                continue
            try:
                pt = _frozen_rotor(engine, op, out, value, vanes)
            except TrimError:
                # no fuel flow reaches this limit at frozen rotors (e.g. an LPC whose
                # margin grows with the gas generator's back pressure): it does not bind
                continue
            ratio = float(pt.input("fuel_flow")) / float(pt.output("p3"))
            if ratio < best:
                best, which, at = ratio, key, pt
        floor = (1.0 + floor_excess) * steady
        if past_tit_limit or best < floor:
            best, which = floor, "floor"
        if which == "floor":
            at = _ratio_point(engine, op, best, vanes)
        low = _frozen_rotor(engine, op, "fuel_air_ratio", far_min, vanes)
        speeds.append(n_c)
        acc.append(best)
        gov.append(which)
        dec.append(float(low.input("fuel_flow")) / float(low.output("p3")))
        rows.append({"fraction": frac, "steady_ratio": steady,
                     "steady_hpc_margin": float(op.output("hpc_surge_margin")),
                     "steady_lpc_margin": float(op.output("lpc_surge_margin")),
                     "hpc_margin": float(at.output("hpc_surge_margin")),
                     "lpc_margin": float(at.output("lpc_surge_margin")),
                     "tit": float(at.output("tit")),
                     "decel_fuel_air_ratio": float(low.output("fuel_air_ratio"))})
    design = {"hpc_surge_margin_min": hpc_margin, "lpc_surge_margin_min": lpc_margin,
              "tit_limit": tit_limit, "flameout_fuel_air_ratio":
              float(engine.params.flameout_fuel_air_ratio), "flameout_margin": flameout_margin,
              "accel_floor_excess": floor_excess, "surge_allowance": surge_allowance,
              "points": rows}
    return EngineSchedules(tuple(speeds), tuple(acc), tuple(speeds), tuple(dec), tuple(gov),
                           design)


def _ratio_point(engine, op, ratio: float, vanes):
    """Frozen-rotor point at a given ``Wf/P3``: a secant on the fuel flow (the ratio is
    monotonic in fuel at frozen rotors)."""
    from linearize import trim
    fix = {s: float(op.state(s)) for s in ("lp_speed", "hp_speed", "pt_speed")}
    fix.update({"igv_angle": vanes["igv"], "pts_angle": vanes["pts"],
                "load_torque": float(op.input("load_torque"))})
    drop = {s: None for s in ("lp_speed", "hp_speed", "pt_speed")}
    wf = ratio * float(op.output("p3"))
    pt = op
    for _ in range(8):
        pt = trim(engine, fix={**fix, "fuel_flow": wf}, initial=pt, derivatives=drop)
        got = float(pt.input("fuel_flow")) / float(pt.output("p3"))
        if abs(got / ratio - 1) < 1e-6:
            break
        wf *= ratio / got
    return pt


# ------------------------------------------------------------------ the data file
def _fmt(v) -> str:
    return repr(float(v)) if isinstance(v, float) else repr(v).replace("'", '"')


def _array(values, digits=8) -> str:
    return "[" + ", ".join(f"{float(v):.{digits}g}" if not isinstance(v, str) else f'"{v}"'
                           for v in values) + "]"


def schedules_toml(s: EngineSchedules) -> str:
    """The schedules as the text of the data file (display units, the design record)."""
    rows = s.design.get("points", [])
    d = s.design
    lines = [
        "# Engine acceleration / deceleration schedules (Wf/P3 against corrected HP speed",
        "# N_HP / sqrt(T1 / 288.15 K)). DESIGNED from the engine model: regenerate with",
        "#     python3 -m design.protection --write",
        "# after recalibrating the engine; check with --check. Method: design/protection.py",
        "# and docs/design.md (Limiters and protection).",
        "[meta]",
        'kind = "engine_schedules"',
        'plant = "engine"',
        'provenance = "designed: design.protection.design_schedules on the shipped engine"',
        'method = "frozen-rotor quasi-steady fuel steps on the ISA operating line (vanes '
        'scheduled); accel: first of HPC/LPC surge margin or TIT at its limit; decel: '
        'fuel-air ratio (1 + flameout_margin) x flameout"',
        "",
        "[design]",
        f"hpc_surge_margin_min = {d['hpc_surge_margin_min']}",
        f"lpc_surge_margin_min = {d['lpc_surge_margin_min']}",
        f'tit_limit = "{d["tit_limit"]:.6g} K"',
        f"flameout_fuel_air_ratio = {d['flameout_fuel_air_ratio']}",
        f"flameout_margin = {d['flameout_margin']}",
        f"accel_floor_excess = {d['accel_floor_excess']}",
    ]
    if rows:
        # achieved where the steady line had the margin (elsewhere none can be kept)
        hpc = [r["hpc_margin"] for r in rows
               if r["steady_hpc_margin"] > d["hpc_surge_margin_min"]]
        lpc = [r["lpc_margin"] for r in rows
               if r["steady_lpc_margin"] > d["lpc_surge_margin_min"]]
        short = [r for r in rows if r["steady_lpc_margin"] <= d["lpc_surge_margin_min"]]
        lines += [
            f"achieved_hpc_surge_margin_min = {min(hpc):.4f}" if hpc else "",
            f"achieved_lpc_surge_margin_min = {min(lpc):.4f}" if lpc else "",
            f"lpc_short_on_steady_line = {len(short)}",
            f'achieved_tit_max = "{max(r["tit"] for r in rows):.1f} K"',
            f"decel_fuel_air_ratio_min = "
            f"{min(r['decel_fuel_air_ratio'] for r in rows):.6f}",
            f"floor_breakpoints = {sum(g == 'floor' for g in s.governed_by)}"]

    def speeds(v):
        return _array([from_si(x, SPEED_SI, SPEED_UNIT) for x in v], 7)

    def ratios(v):
        return _array([from_si(x, RATIO_SI, RATIO_UNIT) for x in v], 6)

    lines += ["", "[acceleration]", f'corrected_hp_speed_unit = "{SPEED_UNIT}"',
              f'fuel_ratio_unit = "{RATIO_UNIT}"',
              f"corrected_hp_speed = {speeds(s.accel_speed)}",
              f"fuel_ratio = {ratios(s.accel_ratio)}"]
    if s.governed_by:
        lines.append(f"governed_by = {_array(s.governed_by)}")
    if rows:
        lines += [f"hpc_surge_margin = {_array([r['hpc_margin'] for r in rows], 4)}",
                  f"lpc_surge_margin = {_array([r['lpc_margin'] for r in rows], 4)}",
                  f"steady_hpc_surge_margin = "
                  f"{_array([r['steady_hpc_margin'] for r in rows], 4)}",
                  f"steady_lpc_surge_margin = "
                  f"{_array([r['steady_lpc_margin'] for r in rows], 4)}",
                  f"steady_fuel_ratio = "
                  f"{ratios([r['steady_ratio'] for r in rows])}"]
    lines += ["", "[deceleration]", f'corrected_hp_speed_unit = "{SPEED_UNIT}"',
              f'fuel_ratio_unit = "{RATIO_UNIT}"',
              f"corrected_hp_speed = {speeds(s.decel_speed)}",
              f"fuel_ratio = {ratios(s.decel_ratio)}", ""]
    return "\n".join(lines)


def write_schedules(path: str | Path | None = None, engine=None, *,
                    replace: bool = False) -> Path:
    """Design the schedules and write them (atomically: a temporary file renamed). The
    shipped file is regenerated in place; another existing ``path`` is refused unless
    ``replace``."""
    target = Path(path) if path is not None else DEFAULT_PATH
    if path is not None and target.exists() and not replace and \
            target.resolve() != DEFAULT_PATH.resolve():
        raise ParameterError(f"{target}: exists; not replaced")
    if not target.parent.is_dir():
        raise ParameterError(f"{target}: no such folder {str(target.parent)!r}")
    text = schedules_toml(design_schedules(engine))
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=".schedules-", suffix=".toml")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        load_schedules(tmp)  # what is written must read back
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return target


def check_schedules(path: str | Path | None = None, engine=None,
                    rtol: float = 1e-3) -> list[str]:
    """Redesign on ``engine`` and compare with the file: the differences (empty when
    every breakpoint agrees within ``rtol``)."""
    old = load_schedules(path)
    new = design_schedules(engine)
    diffs = []
    for which in ("accel", "decel"):
        for attr in ("speed", "ratio"):
            a = np.asarray(getattr(old, f"{which}_{attr}"))
            b = np.asarray(getattr(new, f"{which}_{attr}"))
            if a.shape != b.shape:
                diffs.append(f"{which} {attr}: {a.size} breakpoints in the file, {b.size} "
                             f"designed")
                continue
            bad = np.flatnonzero(np.abs(a - b) > rtol * np.abs(b))
            diffs += [f"{which} {attr}[{k}]: file {a[k]:.6g}, designed {b[k]:.6g}"
                      for k in bad]
    return diffs


# ------------------------------------------------------------------ FCU authority
def fcu_max_delivery(fcu_params=None) -> float:
    """The FCU's metered fuel flow at full opening [kg/s]: the metering valve's full
    contour area (seed eq 59) under the DPRV's set head (``fuel_orifice_flow``)."""
    from plants.elements import contoured_metering_area
    from plants.fcu import fuel_orifice_flow
    p = fcu_params or plants.default_parameters("fcu")
    area = contoured_metering_area(p.metering_contour_end, p.metering_bore_radius,
                                   p.metering_contour_quadratic, p.metering_contour_linear,
                                   p.metering_contour_end, p.opening_smoothing,
                                   p.metering_minimum_area)
    q = fuel_orifice_flow(p, area, p.dprv_set_pressure)
    return float(ca.DM(q)) * float(p.density)


def fcu_authority(schedules: EngineSchedules | None = None, engine=None, *,
                  cold_temperature: float = 243.15, required_headroom: float = 0.10) -> dict:
    """The FCU's full-opening delivery against the fuel the engine may ask for.

    Cases that count (each: fuel asked [kg/s] and headroom = delivery / asked - 1):

    - ``rated``: the design-point fuel flow;
    - ``isa_accel``: the acceleration schedule times P3 on the ISA operating line at
      100 % physical HP speed (rated), the most it allows there;
    - ``cold_rated``: the rated power on the cold day (``cold_temperature``, sea level,
      vanes nominal): the cold day's maximum, since the engine is flat-rated (the
      vehicle drivetrain absorbs the rated power at the rated output speed, which the
      governor and the PT-speed limiter hold);
    - ``cold_accel``: the acceleration schedule's maximum at that point.

    Beyond the flat rating (``beyond_rating``, reported, not counted): the cold day with
    the HP spool at its speed limit and the PT at rated speed, steady (``cold_hp_limit``;
    it needs a load larger than the drivetrain) and the acceleration schedule there
    (``cold_hp_limit_accel``).

    ``ok`` is True when every counted case has at least ``required_headroom``;
    ``resize_factor`` is the metering-area factor that gives it (1 when ``ok``).
    """
    from linearize import nominal_operating_point, trim
    engine = engine or plants.load("engine")
    schedules = schedules or load_schedules()
    delivery = fcu_max_delivery()
    nominal = nominal_operating_point(engine)
    pt_speed = float(nominal.state("pt_speed"))

    def accel_fuel(op) -> float:
        n_c = corrected_speed(float(op.output("hp_speed")), float(op.output("T1")))
        return float(schedules.fuel_limit("accel", n_c, float(op.output("p3")),
                                          float(op.output("T1"))))

    cases = {"rated": float(nominal.input("fuel_flow")), "isa_accel": accel_fuel(nominal)}
    op = nominal
    n_max = float(engine.params.hp_speed_limit)
    steps = 6
    for k in range(1, steps + 1):  # continuation in ambient temperature and HP speed
        t_amb = 288.15 + (cold_temperature - 288.15) * k / steps
        n = float(nominal.state("hp_speed")) + (n_max - float(nominal.state("hp_speed"))) \
            * k / steps
        n_c = n / math.sqrt(float(op.output("T1")) / STANDARD_TEMPERATURE)
        vanes, _ = _vane_angles(engine, n_c)
        op = trim(engine, fix={"ambient_temperature": t_amb, "hp_speed": n,
                               "pt_speed": pt_speed,
                               "igv_angle": vanes["igv"], "pts_angle": vanes["pts"]},
                  free=["fuel_flow", "load_torque"], initial=op)
    beyond = {"cold_hp_limit": float(op.input("fuel_flow")),
              "cold_hp_limit_accel": accel_fuel(op)}
    cold_power = float(op.output("shaft_power"))
    cold_n_c = float(corrected_speed(float(op.output("hp_speed")), float(op.output("T1"))))
    rated = trim(engine, fix={"ambient_temperature": cold_temperature, "pt_speed": pt_speed,
                              "shaft_power": float(nominal.output("shaft_power"))},
                 free=["fuel_flow", "load_torque"], initial=op)
    cases["cold_rated"] = float(rated.input("fuel_flow"))
    cases["cold_accel"] = accel_fuel(rated)

    def headroom(fuel: float) -> dict:
        return {"fuel_flow": fuel, "headroom": delivery / fuel - 1.0}

    result = {"delivery": delivery, "required_headroom": required_headroom,
              "cold_corrected_hp_speed": cold_n_c, "cold_power": cold_power,
              "cases": {k: headroom(v) for k, v in cases.items()},
              "beyond_rating": {k: headroom(v) for k, v in beyond.items()}}
    worst = max(cases.values())
    result["ok"] = all(c["headroom"] >= required_headroom for c in result["cases"].values())
    result["resize_factor"] = max(1.0, (1.0 + required_headroom) * worst / delivery)
    return result


# ------------------------------------------------------------------ CLI
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python3 -m design.protection",
                                     description=__doc__.split("\n\n")[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--write", action="store_true",
                       help="design the schedules on the engine and write the data file")
    group.add_argument("--check", action="store_true",
                       help="redesign and compare with the data file (exit 1 if they differ)")
    group.add_argument("--fcu", action="store_true",
                       help="the FCU authority check (exit 1 if it lacks headroom)")
    parser.add_argument("--file", help=f"schedules file (default {DEFAULT_PATH})")
    parser.add_argument("--rtol", type=float, default=1e-3)
    args = parser.parse_args(argv)
    try:
        if args.write:
            print(f"wrote {write_schedules(args.file)}", file=sys.stderr)
            return 0
        if args.check:
            diffs = check_schedules(args.file, rtol=args.rtol)
            print("schedules: " + ("ok" if not diffs else f"{len(diffs)} differences"))
            for line in diffs[:20]:
                print(f"  {line}")
            return 1 if diffs else 0
        r = fcu_authority(load_schedules(args.file))
        print(f"FCU full-opening delivery {r['delivery'] * 3600:.1f} kg/h "
              f"(required headroom {100 * r['required_headroom']:.0f} %)")
        for k, c in r["cases"].items():
            print(f"  {k}: {c['fuel_flow'] * 3600:.1f} kg/h, headroom "
                  f"{100 * c['headroom']:+.1f} %")
        print(f"beyond the flat rating (not counted): the cold day at the HP-speed limit, "
              f"{r['cold_power'] / 1e3:.0f} kW")
        for k, c in r["beyond_rating"].items():
            print(f"  {k}: {c['fuel_flow'] * 3600:.1f} kg/h, headroom "
                  f"{100 * c['headroom']:+.1f} %")
        print("ok" if r["ok"] else f"lacks headroom: resize the metering area by "
              f"x{r['resize_factor']:.3f}")
        return 0 if r["ok"] else 1
    except (ParameterError, ValueError, RuntimeError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
