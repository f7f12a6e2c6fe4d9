"""Compare a plant with measured records: replay, fit metrics, repeatability, figures.

Each record's measured inputs are replayed through the nonlinear plant
(:meth:`plants.model.Plant.simulate`, CVODES) from an operating point trimmed at the
record's first sample (:func:`linearize.trim`), and each measured output is compared
with its simulation.

Metrics (per record and output; ``e = y_sim - y_meas`` over all samples, the *travel*
``span = max(y_meas) - min(y_meas)``):

- ``nrmse`` = ``rms(e) / span``, the normalized root-mean-square error;
- ``deviation`` = ``max|e| / span``: the percentage deviation between simulation and
  experiment in the sense of the seed (sec. 5.3.4: "from 8 % to 16 %"), the largest gap
  between the curves as a fraction of the measured travel (measurement noise adds about
  three of its standard deviations to it);
- ``speed``: the transient speed, the mean rate of change between 10 % and 90 % of the
  step's change ``0.8 |y_end - y_rest| / (t_90 - t_10)``, measured and simulated, and its
  relative error;
- ``settling``: the time from the input step to the last exit from a band of +-2 % of the
  change (at least three noise standard deviations) about the final value, measured and
  simulated, and their difference.

Crossings and the settling band are judged on a running median of five samples, which
leaves a monotonic trace unchanged and removes isolated noise spikes.

Repeats (records of one test, :func:`validation.data.group_repeats`), aligned at their
input step and interpolated on the first one's samples: the mean trace, the pointwise
standard deviation and its pool ``s_r = sqrt(mean_k s_k^2)``; the *repeatability*
``t_{0.975, n-1} s_r``, the half-width of the 95 % interval of one measurement (with
``n = 10`` repeats it is ``2.26 s_r``: the seed's "standard deviation 1.08 and
repeatability 2.44 at 95 % confidence" are in this ratio), and the ISO 5725-6
*repeatability limit* ``r = 1.96 sqrt(2) s_r = 2.77 s_r``, within which the difference of
two repeats falls with 95 % probability.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from linearize import trim
from linearize.arguments import name_list
from linearize.errors import TrimError
from plants.errors import ArgumentTypeError, SimulationError
from plants.quiet import quiet_native_output
from plants.units import from_si

from .data import Record, group_repeats, measured_outputs, noise_std, read_records
from .errors import DataError

__all__ = [
    "SETTLING_BAND",
    "InitialCondition",
    "initial_condition",
    "initial_operating_point",
    "replay",
    "simulated_output",
    "REPLAY_CHUNK",
    "FIGURE_POINTS",
    "OutputFit",
    "output_fit",
    "RecordComparison",
    "RepeatStatistics",
    "Comparison",
    "compare",
    "compare_data",
    "repeat_statistics",
    "comparison_figures",
]

#: Settling band, fraction of the step's change.
SETTLING_BAND = 0.02

#: Records longer than this many samples are replayed (and fitted) in chunks of it, each
#: from the last state of the one before, keeping only the measured outputs, so that the
#: memory of a replay does not grow with the plant's signals times the record's length:
#: a 1e6-row record stays under 500 MB (docs/measured-data.md; the work arrays of a
#: chunk cost about 10 kB a sample in the fit). Shorter records are replayed in one run,
#: as ``plant.simulate`` does.
REPLAY_CHUNK = 5_000

#: Most points of one trace in a figure: longer traces are drawn from the smallest and
#: largest sample of each of ``FIGURE_POINTS / 2`` time buckets, which keeps every peak
#: (figures only: every metric uses every sample).
FIGURE_POINTS = 10_000


# --------------------------------------------------------------- initial condition
@dataclass(frozen=True)
class InitialCondition:
    """The trim question at a record's first sample (arguments of :func:`linearize.trim`).

    Attributes
    ----------
    fix : dict
        Inputs at their first measured values, held states at their measured rest value.
    free : list of str
        Inputs solved for (mode ``"free"``).
    derivatives : dict
        ``state -> None`` for the held states whose own equation is dropped (mode
        ``"fixed"``).
    mode : str
    """

    fix: dict
    free: list
    derivatives: dict
    mode: str

    def trim_arguments(self) -> dict:
        return {"fix": dict(self.fix), "free": list(self.free),
                "derivatives": dict(self.derivatives)}


def initial_condition(plant, record: Record, mode: str = "fixed") -> InitialCondition:
    """The operating point a record starts from, as a trim specification.

    Every input is fixed at its first measured sample (inputs the record lacks at the
    plant's nominal value). A plant with held states (an integrating actuator: the EHSA
    piston) has them fixed at their measured rest value (:meth:`Record.rest_value`, when
    the record measures them as an output of the same name; else the plant's held value),
    and then either

    - ``mode="fixed"``: the inputs stay as measured and the held states' own equations
      are dropped, so the rest of the plant is steady while the piston may creep at the
      speed the measured current gives (the rig at rest before the step); or
    - ``mode="free"``: every equation kept (the piston at rest) and as many inputs freed as
      states held, the first in plant order (the EHSA's current): the current that holds
      the piston still there, which absorbs a null offset between plant and rig.

    Without held states every state is steady at the measured inputs.
    """
    if mode not in ("fixed", "free"):
        raise TrimError(f"initial-condition mode {mode!r} is not 'fixed' or 'free'")
    k0 = 0
    fix: dict[str, float] = {}
    for name in plant.input_names:
        if name in record.inputs:
            fix[name] = float(record.inputs[name][k0])
    held = plant.held_states
    free: list[str] = []
    derivatives: dict[str, None] = {}
    for name, value in held.items():
        fix[name] = record.rest_value(name) if name in record.outputs else float(value)
    if held and mode == "fixed":
        derivatives = {name: None for name in held}
    elif held:
        free = [n for n in plant.input_names][:len(held)]
        for n in free:
            fix.pop(n, None)
    return InitialCondition(fix, free, derivatives, mode)


def initial_operating_point(plant, record: Record, mode: str = "fixed", **trim_kw):
    """Trim ``plant`` at ``record``'s first sample (see :func:`initial_condition`).

    Raises
    ------
    TrimError
        With the record named.
    """
    ic = initial_condition(plant, record, mode)
    try:
        return trim(plant, **ic.trim_arguments(), **trim_kw)
    except TrimError as exc:
        raise TrimError(f"record {record.name!r} ({record.source}): no operating point at "
                        f"its first sample: {exc}") from None


def replay(plant, record: Record, mode: str = "fixed", operating_point=None, *,
           outputs: Sequence[str] | None = None, chunk: int | None = REPLAY_CHUNK):
    """Simulate ``plant`` with ``record``'s measured inputs from the trimmed first sample.

    A record of more than ``chunk`` samples (default :data:`REPLAY_CHUNK`) is replayed in
    chunks of ``chunk`` output intervals, each continuing from the last state of the one
    before (the integrator restarts there: the results agree with one run to the
    integration tolerance), and only ``outputs`` are kept (default: those the record
    measures). ``chunk=None`` or ``0`` replays in one run whatever the length.

    Returns
    -------
    control.TimeResponseData
        On the record's time samples: every signal of the plant, or (chunked) the kept
        outputs only, labelled (read them by label, :func:`simulated_output`).
    """
    op = operating_point or initial_operating_point(plant, record, mode)
    try:
        with quiet_native_output():  # CVODES warnings of a failing run stay off stderr
            if not chunk or record.n_samples <= chunk:
                return plant.simulate(record.time, inputs=dict(record.inputs), x0=op)
            return _replay_in_chunks(plant, record, op, outputs, int(chunk))
    except SimulationError as exc:
        raise SimulationError(f"record {record.name!r}: {exc}") from None


def _replay_in_chunks(plant, record: Record, op, outputs, chunk: int):
    import control

    names = list(record.outputs) if outputs is None else list(outputs)
    rows = [plant.output_index(k) for k in names]
    n = record.n_samples
    y = np.empty((len(rows), n))
    # after the first chunk the start is a state vector, whose inputs default to the
    # nominal ones: the inputs the record lacks keep the operating point's values
    lacking = {k: float(v) for k, v in zip(plant.input_names, op.inputs)
               if k not in record.inputs}
    x0, a = op, 0
    while a < n - 1:
        b = min(a + chunk, n - 1)
        part = slice(a, b + 1)
        inputs = {k: v[part] for k, v in record.inputs.items()}
        if a > 0:
            inputs.update(lacking)
        r = plant.simulate(record.time[part], inputs=inputs, x0=x0)
        y[:, part] = np.asarray(r.y)[rows]  # .y, .x: never squeezed
        x0, a = np.asarray(r.x)[:, -1].copy(), b
    return control.TimeResponseData(record.time, y, output_labels=names, issiso=False,
                                    sysname=plant.name, title=f"{plant.name} replay of "
                                    f"{record.name} (chunks of {chunk} samples)")


def simulated_output(response, name: str) -> np.ndarray:
    """The simulated output ``name`` of a :func:`replay` (whole or chunked)."""
    labels = list(response.output_labels)
    return np.asarray(response.y)[labels.index(name)]


# ------------------------------------------------------------------------ metrics
@dataclass(frozen=True)
class OutputFit:
    """Fit metrics of one output of one record (SI; fractions, not percent).

    ``speed_*`` [unit/s] and ``settling_*`` [s] are None where the output does not step
    (its change from rest to end is below half its travel, e.g. a pressure that peaks and
    returns) or does not settle within the record.
    """

    output: str
    travel: float
    nrmse: float
    deviation: float
    max_error: float
    speed_measured: float | None
    speed_simulated: float | None
    speed_error: float | None
    settling_measured: float | None
    settling_simulated: float | None
    settling_difference: float | None

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def _levels(time, y, k_step, y_rest, y_end):
    """Times of 10 % and 90 % of the change, and of the last exit from the band."""
    change = y_end - y_rest
    progress = (y - y_rest) / change
    after = np.arange(k_step, y.size)
    t10 = t90 = None
    hit10 = after[progress[after] >= 0.1]
    hit90 = after[progress[after] >= 0.9]
    if hit10.size:
        t10 = _cross(time, progress, int(hit10[0]), 0.1)
    if hit90.size:
        t90 = _cross(time, progress, int(hit90[0]), 0.9)
    return t10, t90


def _cross(time, progress, k, level) -> float:
    if k == 0 or progress[k] == progress[k - 1]:
        return float(time[k])
    a = (level - progress[k - 1]) / (progress[k] - progress[k - 1])
    return float(time[k - 1] + np.clip(a, 0.0, 1.0) * (time[k] - time[k - 1]))


def _running_median(y, width: int = 5) -> np.ndarray:
    """Centred running median (edges padded): removes isolated noise spikes and leaves a
    monotonic trace unchanged."""
    if y.size < width:
        return y
    half = width // 2
    padded = np.concatenate([np.full(half, y[0]), y, np.full(half, y[-1])])
    return np.median(np.lib.stride_tricks.sliding_window_view(padded, width), axis=1)


def _transient(time, y, k_step, y_rest, band_floor):
    """(speed, settling time) of one trace, or (None, None). Crossings and the band are
    judged on the running median of 5 samples, so that one noisy sample neither starts
    the rise early nor ends the settling late."""
    y = _running_median(np.asarray(y, dtype=float))
    tail = max(3, y.size // 20)
    y_end = float(np.mean(y[-tail:]))
    change = y_end - y_rest
    span = float(np.max(y) - np.min(y))
    if span == 0 or abs(change) < 0.5 * span:
        return None, None  # not a step-like response (a pressure peak, no change)
    t10, t90 = _levels(time, y, k_step, y_rest, y_end)
    speed = None
    if t10 is not None and t90 is not None and t90 > t10:
        speed = 0.8 * abs(change) / (t90 - t10)
    band = max(SETTLING_BAND * abs(change), band_floor)
    outside = np.flatnonzero(np.abs(y[k_step:] - y_end) > band)
    if outside.size == 0:
        settling = 0.0
    else:
        last = k_step + int(outside[-1])
        settling = None if last >= y.size - tail else float(time[last + 1] - time[k_step])
    return speed, settling


def output_fit(name: str, time, measured, simulated, k_step: int = 0,
               rest: float | None = None) -> OutputFit:
    """Metrics of one output (see the module notes for the definitions).

    Parameters
    ----------
    name : str
    time, measured, simulated : array_like
        Samples [s] and the output's values (SI).
    k_step : int
        Index of the input step (transients are timed from it).
    rest : float, optional
        Measured value before the step (default: mean of the samples before ``k_step``).
    """
    time = np.asarray(time, dtype=float)
    ym = np.asarray(measured, dtype=float)
    ys = np.asarray(simulated, dtype=float)
    e = ys - ym
    span = float(np.max(ym) - np.min(ym))
    if not span > 0:
        raise DataError(f"output {name!r}: the measured values do not change, so no "
                        f"normalized metric exists; compare another output")
    y_rest = (float(np.mean(ym[:k_step])) if k_step > 0 else float(ym[0])) \
        if rest is None else float(rest)
    floor = 3.0 * noise_std(ym)
    sm, tm = _transient(time, ym, k_step, y_rest, floor)
    ss, ts = _transient(time, ys, k_step, float(ys[0]) if k_step == 0 else
                        float(np.mean(ys[:k_step])), floor)
    speed_error = (ss - sm) / sm if sm and ss is not None else None
    settling_diff = ts - tm if ts is not None and tm is not None else None
    return OutputFit(name, span, float(np.sqrt(np.mean(e**2)) / span),
                     float(np.max(np.abs(e)) / span), float(np.max(np.abs(e))),
                     sm, ss, speed_error, tm, ts, settling_diff)


# ------------------------------------------------------------------------ results
@dataclass
class RecordComparison:
    """One record against its replay."""

    record: Record
    response: object  # control.TimeResponseData
    operating_point: object
    fits: dict[str, OutputFit]

    def simulated(self, output: str, plant) -> np.ndarray:
        return simulated_output(self.response, output)


@dataclass
class RepeatStatistics:
    """Statistics of the repeats of one test, per output (SI).

    Attributes
    ----------
    group : str
    records : list of str
    time : ndarray
        Time from the input step [s], common to the aligned repeats.
    mean, std : dict of str to ndarray
        Pointwise mean and standard deviation (ddof 1) of each output.
    pooled_std : dict of str to float
        ``s_r``.
    repeatability : dict of str to float
        ``t_{(1+c)/2, n-1} s_r`` (``c`` the confidence).
    repeatability_limit : dict of str to float
        ISO 5725 ``r = z_{(1+c)/2} sqrt(2) s_r`` (2.77 s_r at 95 %).
    travel : dict of str to float
        Travel of the mean trace (to express the figures in percent).
    confidence : float
    """

    group: str
    records: list
    time: np.ndarray
    mean: dict
    std: dict
    pooled_std: dict
    repeatability: dict
    repeatability_limit: dict
    travel: dict
    confidence: float

    @property
    def n(self) -> int:
        return len(self.records)


@dataclass
class Comparison:
    """Result of :func:`compare`: per-record fits, repeat statistics, figures."""

    plant: object
    records: list[RecordComparison]
    repeats: list[RepeatStatistics]
    outputs: list[str]
    mode: str
    label: str = "model"
    extra: dict = field(default_factory=dict)

    def fit_rows(self) -> list[dict]:
        """One row per record and output, in the plant's display units and percent."""
        rows = []
        for rc in self.records:
            for name, f in rc.fits.items():
                sig = self.plant.outputs[self.plant.output_index(name)]
                unit = sig.display_unit

                def disp(v, sig=sig):
                    return None if v is None else _scale(v, sig)

                rows.append({
                    "record": rc.record.name, "output": name, "unit": unit,
                    "travel": disp(f.travel),
                    "nrmse_percent": 100 * f.nrmse, "deviation_percent": 100 * f.deviation,
                    "speed_measured": disp(f.speed_measured),
                    "speed_simulated": disp(f.speed_simulated),
                    "speed_error_percent": None if f.speed_error is None
                    else 100 * f.speed_error,
                    "settling_measured": f.settling_measured,
                    "settling_simulated": f.settling_simulated,
                    "settling_difference": f.settling_difference,
                })
        return rows

    def repeat_rows(self) -> list[dict]:
        """One row per group of two or more repeats and output (display units)."""
        rows = []
        for g in self.repeats:
            if g.n < 2:
                continue
            for name in g.pooled_std:
                sig = self.plant.outputs[self.plant.output_index(name)]
                u = sig.display_unit
                rows.append({
                    "group": g.group, "output": name, "repeats": g.n, "unit": u,
                    "std": _scale(g.pooled_std[name], sig),
                    "repeatability": _scale(g.repeatability[name], sig),
                    "repeatability_limit": _scale(g.repeatability_limit[name], sig),
                    "std_percent_travel": 100 * g.pooled_std[name] / g.travel[name]
                    if g.travel[name] > 0 else None,
                    "confidence": g.confidence,
                })
        return rows

    def summary(self) -> dict:
        """Worst and mean metrics per output over the records (fractions)."""
        out = {}
        for name in self.outputs:
            fits = [rc.fits[name] for rc in self.records if name in rc.fits]
            if not fits:
                continue
            out[name] = {
                "records": len(fits),
                "nrmse_mean": float(np.mean([f.nrmse for f in fits])),
                "deviation_min": float(min(f.deviation for f in fits)),
                "deviation_max": float(max(f.deviation for f in fits)),
                "deviation_mean": float(np.mean([f.deviation for f in fits])),
            }
        return out

    def figures(self, other: Comparison | None = None) -> list:
        """Overlay figures, see :func:`comparison_figures`."""
        return comparison_figures(self, other)

    def as_dict(self) -> dict:
        """JSON-ready result (no arrays)."""
        return {"plant": self.plant.name, "mode": self.mode, "label": self.label,
                "fits": self.fit_rows(), "repeats": self.repeat_rows(),
                "summary": self.summary()}


# ------------------------------------------------------------------------ drivers
def compare(plant, records: Sequence[Record], outputs: Sequence[str] | None = None, *,
            mode: str = "fixed", confidence: float = 0.95, label: str = "model",
            chunk: int | None = REPLAY_CHUNK) -> Comparison:
    """Replay every record through ``plant`` and measure the fit.

    Parameters
    ----------
    plant : plants.model.Plant
    records : sequence of Record
    outputs : sequence of str, optional
        Outputs to compare (default: every output a record measures).
    mode : {"fixed", "free"}
        Initial condition, see :func:`initial_condition`.
    confidence : float
        Confidence level of the repeatability.
    label : str
        Name of the model in figures (``"nominal"``, ``"calibrated"``).
    chunk : int or None
        Records of more samples are replayed in chunks of this many (see :func:`replay`);
        None or 0: each in one run.

    Returns
    -------
    Comparison

    Raises
    ------
    DataError
        No records, or an output asked for that no record measures.
    TrimError, SimulationError
        Naming the record.
    """
    if isinstance(records, Record):
        records = [records]
    if isinstance(records, (str, bytes, Mapping)) or not isinstance(records, Sequence) or \
            not all(isinstance(r, Record) for r in records):
        raise ArgumentTypeError("compare: records must be a list of validation.data.Record "
                                "(compare_data takes file names)")
    if not records:
        raise DataError("compare: no records given")
    if outputs is not None:
        outputs = name_list("compare: outputs", outputs)
    measured = measured_outputs(records, outputs)
    results = []
    for rec in records:
        op = initial_operating_point(plant, rec, mode)
        resp = replay(plant, rec, mode, op, outputs=[k for k in measured if k in rec.outputs],
                      chunk=chunk)
        k = rec.step_index()
        fits = {}
        for name in measured:
            if name not in rec.outputs:
                continue
            try:
                fits[name] = output_fit(name, rec.time, rec.outputs[name],
                                        simulated_output(resp, name), k,
                                        rec.rest_value(name))
            except DataError as exc:
                raise DataError(f"record {rec.name!r} ({rec.source}): {exc}") from None
        results.append(RecordComparison(rec, resp, op, fits))
    repeats = repeat_statistics(records, measured, confidence)
    return Comparison(plant, results, repeats, measured, mode, label)


def repeat_statistics(records: Sequence[Record], outputs: Sequence[str] | None = None,
                      confidence: float = 0.95) -> list[RepeatStatistics]:
    """Mean, standard deviation and repeatability of each group of repeats.

    Records are grouped by :func:`validation.data.group_repeats`, aligned at their input
    step and interpolated on the samples of the group's first record, over the time span
    they all cover. Groups of one record are returned with zero spread.
    """
    if not 0 < confidence < 1:
        raise DataError(f"confidence {confidence} must lie in (0, 1)")
    from scipy import stats

    outputs = measured_outputs(records, outputs)
    result = []
    for gname, group in group_repeats(records).items():
        shifted = [r.time - r.step_time() for r in group]
        lo = max(s[0] for s in shifted)
        hi = min(s[-1] for s in shifted)
        tau = shifted[0][(shifted[0] >= lo - 1e-12) & (shifted[0] <= hi + 1e-12)]
        n = len(group)
        mean, std, pooled, rep, limit, travel = {}, {}, {}, {}, {}, {}
        for name in outputs:
            if not all(name in r.outputs for r in group):
                continue
            stack = np.array([np.interp(tau, s, r.outputs[name])
                              for s, r in zip(shifted, group)])
            mean[name] = stack.mean(axis=0)
            std[name] = stack.std(axis=0, ddof=1) if n > 1 else np.zeros(tau.size)
            pooled[name] = float(np.sqrt(np.mean(std[name] ** 2)))
            tq = float(stats.t.ppf(0.5 + confidence / 2, n - 1)) if n > 1 else float("nan")
            z = float(stats.norm.ppf(0.5 + confidence / 2))
            rep[name] = tq * pooled[name] if n > 1 else 0.0
            limit[name] = z * np.sqrt(2.0) * pooled[name]
            travel[name] = float(np.max(mean[name]) - np.min(mean[name]))
        result.append(RepeatStatistics(gname, [r.name for r in group], tau, mean, std,
                                       pooled, rep, limit, travel, confidence))
    return result


# ------------------------------------------------------------------------ figures
def comparison_figures(comparison: Comparison, other: Comparison | None = None) -> list:
    """Overlay figures: one per record (measured against simulated, each compared output
    in its display unit, with the record's deviation and NRMSE), and one per group of
    repeats (mean and +-2 standard deviations).

    Parameters
    ----------
    comparison : Comparison
    other : Comparison, optional
        A second model on the same records (e.g. the calibrated one), overlaid.

    Returns
    -------
    list of (str, matplotlib.figure.Figure)
        File-name stem and figure; the caller saves and closes them.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plant = comparison.plant
    figures = []
    others = {rc.record.name: rc for rc in (other.records if other else [])}
    for rc in comparison.records:
        names = list(rc.fits)
        fig, axes = plt.subplots(len(names), 1, sharex=True, squeeze=False,
                                 figsize=(7.5, 2.4 * len(names) + 0.8))
        t = rc.record.time
        for ax, name in zip(axes[:, 0], names):
            sig = plant.outputs[plant.output_index(name)]

            def disp(v, sig=sig):
                return _display(v, sig)

            ax.plot(*_figure_trace(t, disp(rc.record.outputs[name])), ".", ms=2.5,
                    color="0.45", label="measured")
            f = rc.fits[name]
            ax.plot(*_figure_trace(t, disp(rc.simulated(name, plant))), "-", lw=1.5,
                    color="C0",
                    label=f"{comparison.label} (dev {100 * f.deviation:.1f} %, "
                          f"NRMSE {100 * f.nrmse:.1f} %)")
            if rc.record.name in others and name in others[rc.record.name].fits:
                orc = others[rc.record.name]
                of = orc.fits[name]
                ax.plot(*_figure_trace(t, disp(orc.simulated(name, other.plant))), "--",
                        lw=1.5,
                        color="C3", label=f"{other.label} (dev {100 * of.deviation:.1f} %, "
                                          f"NRMSE {100 * of.nrmse:.1f} %)")
            ax.set_ylabel(f"{name} [{sig.display_unit}]")
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize="small")
        axes[-1, 0].set_xlabel("time [s]")
        fig.suptitle(f"{plant.name}: record {rc.record.name}")
        fig.tight_layout()
        figures.append((f"compare_{_safe(rc.record.name)}", fig))
    for g in comparison.repeats:
        if g.n < 2:
            continue
        names = list(g.mean)
        fig, axes = plt.subplots(len(names), 1, sharex=True, squeeze=False,
                                 figsize=(7.5, 2.4 * len(names) + 0.8))
        for ax, name in zip(axes[:, 0], names):
            sig = plant.outputs[plant.output_index(name)]
            m, s = g.mean[name], g.std[name]
            keep = _figure_samples(g.time, m)
            ax.fill_between(g.time[keep], _display(m[keep] - 2 * s[keep], sig),
                            _display(m[keep] + 2 * s[keep], sig),
                            color="C1", alpha=0.3, label="mean +- 2 s")
            ax.plot(g.time[keep], _display(m[keep], sig), color="C1", lw=1.2,
                    label=f"mean of {g.n}")
            ax.set_ylabel(f"{name} [{sig.display_unit}]")
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize="small")
        axes[-1, 0].set_xlabel("time from the step [s]")
        fig.suptitle(f"{plant.name}: repeats of {g.group}")
        fig.tight_layout()
        figures.append((f"repeats_{_safe(g.group)}", fig))
    return figures


def _figure_samples(t, y, limit: int = FIGURE_POINTS) -> np.ndarray:
    """Indices of the samples a figure draws of trace ``y`` over ``t``: all of them up to
    ``limit``, else the smallest and the largest of each of ``limit / 2`` equal runs of
    samples, in time order (every peak stays; the figure is all that is thinned)."""
    n = np.asarray(t).size
    if n <= limit:
        return np.arange(n)
    y = np.asarray(y, dtype=float)
    buckets = max(limit // 2, 1)
    edges = np.linspace(0, n, buckets + 1).astype(int)
    lows = np.minimum.reduceat(y, edges[:-1])
    highs = np.maximum.reduceat(y, edges[:-1])
    keep = [0, n - 1]
    for a, b, lo, hi in zip(edges[:-1], edges[1:], lows, highs):
        seg = y[a:b]
        keep.append(a + int(np.argmax(seg == lo)))
        keep.append(a + int(np.argmax(seg == hi)))
    return np.unique(np.asarray(keep))


def _figure_trace(t, y):
    """``(t, y)`` as a figure draws them (:func:`_figure_samples`)."""
    keep = _figure_samples(t, y)
    return np.asarray(t)[keep], np.asarray(y)[keep]


def _display(values, sig) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    if sig.display_unit == sig.unit:
        return values
    factor = from_si(1.0, sig.unit, sig.display_unit)
    offset = from_si(0.0, sig.unit, sig.display_unit)
    return offset + (factor - offset) * values


def _scale(value: float, sig) -> float:
    """A difference or a rate (no offset) in the signal's display unit."""
    return float(value) * (from_si(1.0, sig.unit, sig.display_unit)
                           - from_si(0.0, sig.unit, sig.display_unit))


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)



def compare_data(plant, sources: Sequence, outputs: Sequence[str] | None = None, *,
                 mode: str = "fixed", ignore: Sequence[str] = (), confidence: float = 0.95
                 ) -> Comparison:
    """Read measured records (files or DataFrames) and :func:`compare` ``plant`` with
    them: the entry point of ``turboctl compare`` and of the report. The result's
    :meth:`Comparison.figures` gives the overlays."""
    if isinstance(sources, (str, bytes)) or not isinstance(sources, Sequence):
        sources = [sources]  # one file, not its letters
    records = read_records(list(sources), plant, ignore=ignore)
    return compare(plant, records, outputs, mode=mode, confidence=confidence)
