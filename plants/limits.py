"""Fixed size limits, checked before anything is allocated.

Every size a user can ask for (time samples of a simulation, points of a sweep or a grid,
rows of a measured record, delay states, the length of a typed value) is checked against
a limit here, so that an absurd request ends in one line naming what was asked and what
fits, instead of a MemoryError, a swap storm or a hang. The limits are fixed and
documented, derived from a memory budget of :data:`MEMORY_BUDGET` bytes (1 GiB: what a
laptop or a CI runner spares one command) and from measured costs:

- **Simulation samples.** A simulation keeps every state, input and output at every
  output time, several times over (CasADi's integrator grid, the input trajectory, the
  python-control response, the CSV text). Measured peak resident memory: about 5 kB a
  sample for the IGV EHSA (29 signals) and 11 kB for the engine (71 signals), i.e.
  :data:`BYTES_PER_SIGNAL_SAMPLE` = 170 bytes per signal per sample. The limit of a plant
  is ``MEMORY_BUDGET / (170 * (states + inputs + outputs))``: about 218,000 samples for an
  EHSA, 89,000 for the engine, 37,000 for the coupled turboshaft (171 signals); never
  more than :data:`MAX_SAMPLES`.
- **Record rows.** A measured record is replayed on its own time grid, so its rows obey
  the same limit as a simulation's samples (:data:`MAX_RECORD_ROWS` before the plant is
  known); the file itself is read only when smaller than :data:`MAX_RECORD_BYTES`
  (100 MB: 200,000 rows of 20 columns of 20 characters, with room to spare).
- **Static sweeps.** Each point is a trim (a Newton solve, about a millisecond) and a row
  of outputs; :data:`MAX_SWEEP_POINTS` = 100,000 points is minutes of work and a few MB.
- **Model sets and schedules.** Each grid point holds a trimmed operating point and a
  linear model (dense A, B, C, D: for the 57-state turboshaft about 110 kB with
  python-control's overhead), and takes tens of milliseconds:
  :data:`MAX_GRID_POINTS` = 10,000 points is under 1 GB and under an hour.
- **Delay states.** An ECU computation delay of N samples adds N states to the sampled
  loop, whose analysis forms dense matrices (8 N^2 bytes) and their eigenvalues (N^3):
  :data:`MAX_DELAY_SAMPLES` = 1,000 (8 MB, a second).
- **Typed values.** A value with its unit is at most :data:`MAX_VALUE_TEXT` characters
  (``"37 bar"``; 200 leaves room for any real unit), a value list at most
  :data:`MAX_LIST_TEXT`; unit exponents are at most :data:`MAX_UNIT_EXPONENT` in
  magnitude and never nested, so no text makes the unit parser compute a huge power.
- **Parameter files.** A TOML parameter file is read only when smaller than
  :data:`MAX_TOML_BYTES` (1 MB; the shipped ones are about 10 kB).
"""

from __future__ import annotations

from .errors import SignalError

__all__ = [
    "MEMORY_BUDGET",
    "BYTES_PER_SIGNAL_SAMPLE",
    "MAX_SAMPLES",
    "MAX_RECORD_ROWS",
    "MAX_RECORD_BYTES",
    "MAX_SWEEP_POINTS",
    "MAX_GRID_POINTS",
    "MAX_DELAY_SAMPLES",
    "MAX_VALUE_TEXT",
    "MAX_LIST_TEXT",
    "MAX_UNIT_EXPONENT",
    "MAX_TOML_BYTES",
    "max_samples",
    "check_samples",
    "check_count",
]

#: Memory one command may use for its arrays [bytes].
MEMORY_BUDGET = 1 << 30
#: Measured peak memory of a simulation per signal (state, input or output) and sample.
BYTES_PER_SIGNAL_SAMPLE = 170
#: Most time samples of one simulation, whatever the plant.
MAX_SAMPLES = 1_000_000
#: Most rows of one measured record (before its plant's own limit applies).
MAX_RECORD_ROWS = MAX_SAMPLES
#: Largest measured-record file read [bytes].
MAX_RECORD_BYTES = 100_000_000
#: Most points of one static sweep.
MAX_SWEEP_POINTS = 100_000
#: Most points of a model-set or gain-schedule grid (the product of its axes).
MAX_GRID_POINTS = 10_000
#: Most samples of ECU computation delay.
MAX_DELAY_SAMPLES = 1_000
#: Longest typed value (number and unit) [characters].
MAX_VALUE_TEXT = 200
#: Longest typed value list (``start:stop:count`` or ``v1;v2;...``) [characters].
MAX_LIST_TEXT = 10_000
#: Largest magnitude of an exponent inside a unit (``m**3``, ``K**0.5``).
MAX_UNIT_EXPONENT = 10
#: Largest TOML parameter file read [bytes].
MAX_TOML_BYTES = 1_000_000


def max_samples(n_signals: int) -> int:
    """Most samples of a simulation of a plant with ``n_signals`` states, inputs and
    outputs in all (see the module docstring)."""
    per_sample = BYTES_PER_SIGNAL_SAMPLE * max(int(n_signals), 1)
    return min(MAX_SAMPLES, MEMORY_BUDGET // per_sample)


def check_samples(n: int, n_signals: int, what: str = "simulation") -> None:
    """Refuse ``n`` time samples of a plant with ``n_signals`` signals when they do not
    fit the memory budget; raises :class:`~plants.errors.SignalError` saying what was
    asked and what fits."""
    limit = max_samples(n_signals)
    if n > limit:
        need = n * BYTES_PER_SIGNAL_SAMPLE * max(int(n_signals), 1)
        raise SignalError(
            f"{what}: {n} samples of {n_signals} signals need about {_bytes(need)}; at most "
            f"{limit} fit the {_bytes(MEMORY_BUDGET)} budget (plants/limits.py)")


def check_count(n: int, limit: int, what: str) -> None:
    """Refuse a count ``n`` above ``limit`` with one line naming ``what`` and both."""
    if n > limit:
        raise SignalError(f"{what}: {n} is more than the limit of {limit} "
                          f"(plants/limits.py)")


def _bytes(n: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} B"
