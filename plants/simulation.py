"""Integration of a plant's graph with CVODES.

The integrator works on scaled states ``z = x / scale`` so that one absolute tolerance
fits pressures and micrometre displacements alike; the Jacobian CVODES uses is the exact
one of the CasADi graph.

Inputs (one rule for every entry). A constant acts from ``t[0]`` exactly; an array over
``t`` is linear between its samples; a callable is called at the samples and at the
interval midpoints. Over each output interval every input is held at its value at the
interval's midpoint (an array: the mean of its two samples), second order in the interval
for smooth inputs, no half-sample delay. Times listed in ``breakpoints`` are edges the
integrator restarts at; one strictly inside an output interval splits that interval
there, the inputs held at their values on either side.

Integration. The fast path is one CVODES call over the grid (between breakpoints), which
steps across the inputs' edges. Where it fails, the careful path takes over: chunks of the
grid, each continuing from the last good state, the integrator restarted afresh (a new BDF
start, so that no step straddles an edge) at every grid point where a held input jumps by
more than :data:`EDGE_FRACTION` of its declared scale (a step, a pulse edge, a record's
jump); a chunk that fails is redone interval by interval from its first state, which names
the interval that fails. Nothing is re-integrated from ``t[0]`` per interval.

Physical domain. Each plant declares bounds on states and outputs (``plant.domain``:
absolute pressures and temperatures, spools that do not turn backwards). They are checked
at every output sample (bounded outputs on a grid much denser than the integrator's
steps: every sample where they come near a bound, see ``_Run._check``); when a trajectory
leaves the domain, the crossing is located by bisection inside the interval and the
integration stops there with a :class:`~plants.errors.SimulationError` naming the time,
the signal and the bound (its attributes ``time``, ``signal``, ``bound`` carry them).
Nothing non-physical or non-finite is ever returned (the outputs, evaluated when first
read, are checked then: :class:`SimulationResponse`).

Work. ``max_steps`` is the CVODES step budget of the run, checked after every call; one
output interval may take ``max_steps / 20`` steps (the fast path: at most
``max(500, 4 max_steps / intervals)``), so a run that turns stiff or chatters (a valve on
its seat) ends with an error saying so instead of running for minutes.
"""

from __future__ import annotations

import math
import numbers
import sys
from collections.abc import Mapping

import casadi as ca
import control
import numpy as np

from .compiled import compiled_graph, compiled_with_jacobian, compiler_available, evaluate
from .errors import SignalError, SimulationError
from .integration import function_integrator, scaled_integrator, scaled_ode
from .suggest import did_you_mean

__all__ = ["simulate", "SimulationResponse", "input_trajectory", "check_domain",
           "interval_integrator_of", "outputs_at",
           "EDGE_FRACTION"]

#: a held input jumping by more than this fraction of its declared scale between two output
#: intervals is an edge: the integrator restarts there
EDGE_FRACTION = 0.01
#: chunk lengths (output intervals per CVODES call): few sizes, so that few integrators
#: are built; the first chunk is short, later ones as long as the step budget allows
_CHUNKS = (256, 16, 1)
_FIRST_CHUNK = 16
#: CVODES steps allowed in one output interval: this fraction of ``max_steps``
_INTERVAL_FRACTION = 20
#: bisection halvings that locate a domain crossing inside an interval (to 1e-9 of it)
_LOCATE_HALVINGS = 30
_CACHE_SIZE = 16
#: the domain check of a dense grid (see ``_Run._check``): bounded outputs first at about
#: this many samples of one integrator call
DOMAIN_COARSE_CHECKS = 500
#: graphs of fewer operations than this run interpreted: compiling them (a fraction of a
#: second of gcc) would cost more than it saves (the test plants, small blocks)
COMPILE_MIN_OPERATIONS = 200
_NOTE = {"shown": False}


# --------------------------------------------------------------------------- inputs
class _Inputs:
    """The inputs of one simulation by the rule above: ``values(times)`` evaluates them
    anywhere, :meth:`on_grid` at the samples and as held over the intervals."""

    def __init__(self, plant, t: np.ndarray, inputs: Mapping | None, base: np.ndarray):
        check_input_mapping(inputs)
        self.t, self.base = t, base
        self.constants, self.arrays, self.callables = {}, {}, {}
        for name, value in (inputs or {}).items():
            if name not in plant.input_names:
                hint = did_you_mean(str(name), plant.input_names)
                raise SignalError(
                    f"plant {plant.name!r} has no input {name!r}{hint}; inputs: "
                    f"{', '.join(plant.input_names)}"
                )
            i = plant.input_index(name)
            if callable(value):
                self.callables[i] = (name, value)
                continue
            try:
                arr = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                raise SignalError(f"input {name!r}: {value!r} is not a number, an array or "
                                  f"a callable") from None
            if not np.all(np.isfinite(arr)):
                raise SignalError(f"input {name!r} is not finite")
            if arr.ndim == 0:
                self.constants[i] = float(arr)
            elif arr.shape == (t.size,):
                self.arrays[i] = arr
            else:
                raise SignalError(f"input {name!r}: {arr.size} values given for {t.size} "
                                  f"time points")

    def values(self, times) -> np.ndarray:
        """Inputs (ninputs x len(times)): constants, arrays linear between samples, the
        callables called once per time."""
        times = np.asarray(times, dtype=float)
        out = np.repeat(self.base[:, None], times.size, axis=1)
        for i, v in self.constants.items():
            out[i] = v
        for i, arr in self.arrays.items():
            out[i] = np.interp(times, self.t, arr)
        for i, (name, fn) in self.callables.items():
            col = np.array([_scalar(name, fn(tk)) for tk in times], dtype=float)
            if not np.all(np.isfinite(col)):
                raise SignalError(f"input {name!r} is not finite")
            out[i] = col
        return out

    def on_grid(self) -> tuple[np.ndarray, np.ndarray]:
        """Values at the samples and held over each interval (at its midpoint; an array:
        exactly the mean of its two samples)."""
        t = self.t
        at_samples = self.values(t)
        at_mid = self.values(0.5 * (t[1:] + t[:-1]))
        for i, arr in self.arrays.items():
            at_samples[i] = arr
            at_mid[i] = 0.5 * (arr[1:] + arr[:-1])
        return at_samples, at_mid


def input_trajectory(plant, t: np.ndarray, inputs: Mapping | None, base: np.ndarray):
    """Input values at the samples ``t`` and at the interval midpoints (the held values).

    Returns
    -------
    at_samples : ndarray (ninputs, len(t))
    at_midpoints : ndarray (ninputs, len(t) - 1)
    """
    return _Inputs(plant, np.asarray(t, dtype=float), inputs, base).on_grid()


def _scalar(name: str, value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise SignalError(f"input {name!r}: the callable returned {value!r}, not a number") \
            from None


# ------------------------------------------------------------------ argument checks
def check_input_mapping(inputs) -> None:
    """``inputs`` of a simulation is None or a mapping ``name -> value``."""
    if inputs is not None and not isinstance(inputs, Mapping):
        raise SignalError(f"simulate: inputs must be a mapping name -> value, not "
                          f"{type(inputs).__name__}")


def time_grid(t) -> np.ndarray:
    """``t`` as a checked output grid: numbers, at least two, finite, increasing."""
    try:
        t = np.asarray(t, dtype=float).ravel()
    except (TypeError, ValueError):
        raise SignalError("simulate: the time grid t must be an array of numbers") from None
    if t.size < 2:
        raise SignalError(f"simulate: the time grid t needs at least two points, got {t.size}")
    if not np.all(np.isfinite(t)):
        k = int(np.flatnonzero(~np.isfinite(t))[0])
        raise SignalError(f"simulate: the time grid t is not finite (t[{k}] = {t[k]})")
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        raise SignalError(f"simulate: the time grid t must be strictly increasing "
                          f"(t[{k}] = {t[k]:.9g}, t[{k + 1}] = {t[k + 1]:.9g})")
    return t


def _tolerances(rtol, atol, max_steps) -> tuple[float, float, int]:
    checked = []
    for name, v in (("rtol", rtol), ("atol", atol)):
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            raise SignalError(f"simulate: {name} must be a number, not {v!r}")
        v = float(v)
        if not (math.isfinite(v) and v > 0):
            raise SignalError(f"simulate: {name} = {v!r} must be a finite number > 0")
        checked.append(v)
    if checked[0] >= 1.0:
        raise SignalError(f"simulate: rtol = {checked[0]!r} must be < 1 (a relative error)")
    if isinstance(max_steps, bool) or not isinstance(max_steps, numbers.Integral) \
            or max_steps < 1:
        raise SignalError(f"simulate: max_steps = {max_steps!r} must be an integer >= 1")
    return checked[0], checked[1], int(max_steps)


def _breakpoints(t: np.ndarray, breakpoints) -> tuple[set[int], dict[int, list[float]]]:
    """Grid points where the integrator restarts, and interior split times per interval."""
    restarts: set[int] = set()
    splits: dict[int, list[float]] = {}
    if breakpoints is None:
        return restarts, splits
    try:
        b = np.asarray(breakpoints, dtype=float).ravel()
    except (TypeError, ValueError):
        raise SignalError("simulate: breakpoints must be a list of times [s]") from None
    if not np.all(np.isfinite(b)):
        raise SignalError("simulate: breakpoints must be finite")
    tol = 1e-9 * (t[-1] - t[0])
    for tb in np.unique(b):
        if tb <= t[0] + tol or tb >= t[-1] - tol:
            continue  # outside or at the ends: nothing to restart
        k = int(np.searchsorted(t, tb))
        if abs(t[k] - tb) <= tol:
            restarts.add(k)
        elif k > 0 and abs(t[k - 1] - tb) <= tol:
            restarts.add(k - 1)
        else:
            splits.setdefault(k - 1, []).append(float(tb))
    return restarts, splits


def _edges(plant, u_mid: np.ndarray) -> set[int]:
    """Grid points between two intervals whose held inputs differ by an edge."""
    if u_mid.shape[1] < 2:
        return set()
    jump = np.abs(np.diff(u_mid, axis=1)) > EDGE_FRACTION * plant.input_scales()[:, None]
    return {int(k) + 1 for k in np.flatnonzero(np.any(jump, axis=0))}


# -------------------------------------------------------------------- integrators
def _odes(plant):
    """``dz/dt = f(z scale, u, p) / scale`` and its time-scaled twin ``dz/dtau = dt dz/dt``
    (time in units of the parameter ``dt``), built once per plant."""
    cache = plant.__dict__.setdefault("_simulation", {})
    if "ode" not in cache:
        z, ode = scaled_ode(plant.x, plant.f, plant.state_scales())
        dt = ca.SX.sym("dt")
        cache["ode"] = (z, dt, ode, dt * ode)
    return cache["ode"]


def _fast(plant, stable: bool = False) -> dict | None:
    """The compiled fast path of :func:`simulate` (built once per plant; the libraries are
    cached on disk by :mod:`plants.compiled`): ``rhs(z, u, p, dt) = dt dz/dt`` with its
    Jacobian in the states only (CVODES asks no other; the full one, with ``d/dp`` of
    every parameter, cost 6-40x more and made the 57-state turboshaft slower compiled
    than interpreted), handed to CVODES, and the outputs ``h``. None where the plant runs
    interpreted: no C compiler (a one-line note, once per process), ``TURBOCTL_COMPILE=0``,
    a graph too small to gain (:data:`COMPILE_MIN_OPERATIONS`), or a plant whose graph
    is not known to recur: compiled are the registered plants (``plants.load``; their
    parameters are symbols, so every parameter set shares one library) and, with
    ``stable``, a caller's plant built the same way every time (the sampled loop's plant
    + LVDT filter); a study's one-off composed plant would pay gcc for a single run. Same
    numbers either way (the same graph; tested)."""
    cache = plant.__dict__.setdefault("_simulation", {})
    if "fast" in cache and (cache["fast"] is not None or not stable):
        return cache["fast"]
    cache["fast"] = None
    from .registry import available

    if not stable and plant.name not in available():
        return None
    z, dt, ode, ode_scaled = _odes(plant)
    rhs = ca.Function("plant_rhs", [z, plant.u, plant.p, dt], [ode_scaled],
                      ["z", "u", "p", "dt"], ["dz"])
    if rhs.n_instructions() + plant.h_function.n_instructions() < COMPILE_MIN_OPERATIONS:
        return None
    if not compiler_available():
        import os

        if os.environ.get("TURBOCTL_COMPILE", "1") != "0" and not _NOTE["shown"]:
            _NOTE["shown"] = True
            print("note: no C compiler found (gcc/cc): simulating with the interpreted "
                  "CasADi graph (same numbers, slower)", file=sys.stderr)
        return None
    fast_rhs = compiled_with_jacobian(rhs, only_input=0)
    if fast_rhs is rhs:
        return None
    # the outputs' library is loaded when outputs are first evaluated (:func:`_outputs_of`):
    # its cache key alone (the graph's serialization) costs the engine 80 ms
    cache["fast"] = {"rhs": fast_rhs}
    return cache["fast"]


def _oracle(plant, rhs: ca.Function, with_u: bool, scaled: bool) -> ca.Function:
    """The DAE of :func:`_integrator` (same parameters and controls as the SX one) calling
    the compiled right-hand side."""
    nx, nu, npar = plant.nstates, plant.ninputs, plant.p.numel()
    t, x, alg = ca.MX.sym("t"), ca.MX.sym("x", nx), ca.MX.sym("z", 0)
    extra = 1 if scaled else 0
    if with_u:
        p, u = ca.MX.sym("p", npar + extra), ca.MX.sym("u", nu)
        uu, pp = u, p[:npar]
    else:
        p, u = ca.MX.sym("p", nu + npar + extra), ca.MX.sym("u", 0)
        uu, pp = p[:nu], p[nu:nu + npar]
    dt = p[p.numel() - 1] if scaled else ca.MX(1.0)
    none = ca.MX(0, 1)
    return ca.Function(f"{plant.name}_dae", [t, x, alg, p, u],
                       [rhs(x, uu, pp, dt), none, none, none], ca.dyn_in(), ca.dyn_out())


def _integrator(plant, grid: np.ndarray, rtol: float, atol: float, interval_steps: int,
                with_u: bool, scaled: bool = False):
    """A CVODES integrator from 0 over ``grid`` (relative times [s]; with ``scaled``, in
    units of the last parameter ``dt``), cached on the plant: the plant is autonomous, so
    one integrator serves every chunk of the same relative grid. With ``with_u`` the inputs
    are piecewise-constant controls (one value per interval); otherwise they enter as
    parameters and CVODES steps freely across the grid and interpolates there. The
    right-hand side is the compiled one where there is one (:func:`_fast`)."""
    key = (grid.tobytes(), rtol, atol, interval_steps, with_u, scaled)
    cache = plant.__dict__.setdefault("_integrators", {})
    if key in cache:
        return cache[key]
    fast = _fast(plant)
    if fast is not None and fast["rhs"] is not None:
        integ = function_integrator(f"{plant.name}_sim",
                                    _oracle(plant, fast["rhs"], with_u, scaled),
                                    grid=[float(v) for v in grid], rtol=rtol, atol=atol,
                                    max_steps=interval_steps)
    else:
        z, dt, ode, ode_scaled = _odes(plant)
        pars = ca.vertcat(plant.p, dt) if scaled else plant.p
        rhs = ode_scaled if scaled else ode
        integ = scaled_integrator(f"{plant.name}_sim", z, rhs,
                                  p=pars if with_u else ca.vertcat(plant.u, pars),
                                  u=plant.u if with_u else None,
                                  grid=[float(v) for v in grid], rtol=rtol, atol=atol,
                                  max_steps=interval_steps)
    if len(cache) >= _CACHE_SIZE:
        cache.pop(next(iter(cache)))
    cache[key] = integ
    return integ


def interval_integrator_of(plant, interval: float, *, rtol: float = 1e-6,
                           atol: float = 1e-8, max_steps: int = 100000) -> ca.Function:
    """A CVODES integrator of ``plant`` over one ``interval`` [s] on its scaled states
    (``x0``, ``p`` = inputs then parameters -> ``xf``), on the compiled right-hand side
    where there is one (:func:`_fast`), else on the graph: for loops that step the plant
    sample by sample (the sampled ECU loop), which call it inside their own graphs."""
    fast = _fast(plant, stable=True)
    if fast is not None and fast["rhs"] is not None:
        return function_integrator(f"{plant.name}_interval",
                                   _oracle(plant, fast["rhs"], False, False),
                                   grid=float(interval), rtol=rtol, atol=atol,
                                   max_steps=max_steps)
    z, _dt, ode, _scaled = _odes(plant)
    return scaled_integrator(f"{plant.name}_interval", z, ode,
                             p=ca.vertcat(plant.u, plant.p), grid=float(interval),
                             rtol=rtol, atol=atol, max_steps=max_steps)


def _advance(integ, z0, p, u=None):
    """One integrator call (the only one: tests count them). Returns the states at the
    grid (nstates x points) and the CVODES steps taken; raises RuntimeError on failure."""
    names = integ.name_in()
    args = [None] * len(names)
    args[names.index("x0")], args[names.index("p")] = z0, p
    if u is not None:
        args[names.index("u")] = u
    outs, stats = evaluate(integ, args, stats=True)
    return outs[integ.index_out("xf")], int(stats.get("nsteps", 0))


def _steps_of_failed(integ) -> int:
    try:
        return int(integ.stats().get("nsteps", 0))
    except RuntimeError:
        return 0


def outputs_at(plant, x, u) -> np.ndarray:
    """The plant's outputs (noutputs x points) at states ``x`` and inputs ``u`` (columns),
    by the compiled output map where there is one."""
    x = np.asarray(x, dtype=float)
    return evaluate(_output_map(plant, x.shape[1]), [x, u, plant.parameter_vector])[0][0]


def _outputs_of(plant) -> ca.Function:
    """The output function ``h``, compiled where the plant's right-hand side is
    (:func:`_fast`; loaded on first use)."""
    fast = _fast(plant)
    if fast is None:
        return plant.h_function
    if "h" not in fast:
        fast["h"] = compiled_graph(plant.h_function)
    return fast["h"]


def _output_map(plant, n: int):
    """``h`` mapped over ``n`` samples, the parameters passed once (not repeated)."""
    cache = plant.__dict__.setdefault("_output_maps", {})
    if n not in cache:
        h = _outputs_of(plant)
        cache[n] = h.map("h_map", "serial", n, [2], [])
    return cache[n]


# -------------------------------------------------------------------- the domain
class _Domain:
    """The plant's domain bounds as arrays, evaluated on states and outputs."""

    def __init__(self, plant, stable: bool = False):
        self.plant = plant
        self.bounds = list(plant.domain)
        self.low = np.array([-np.inf if b.low is None else b.low for b in self.bounds])
        self.high = np.array([np.inf if b.high is None else b.high for b in self.bounds])
        states = {n: i for i, n in enumerate(plant.state_names)}
        self.rows = []  # (is_state, index)
        outs = []
        for b in self.bounds:
            if b.name in states:
                self.rows.append((True, states[b.name]))
            else:
                self.rows.append((False, len(outs)))
                outs.append(plant.output_index(b.name))
        self.out_rows = outs
        self._fn = (ca.Function(f"{plant.name}_domain", [plant.x, plant.u, plant.p],
                                [plant.h[outs]]) if outs else None)
        if self._fn is not None and (_fast(plant) is not None or (
                stable and self._fn.n_instructions() >= COMPILE_MIN_OPERATIONS)):
            # checked at every sample: compiled where the plant's graphs are, or for a
            # plant that recurs (the sampled loops'), the engine's 17 bounded pressures
            # and temperatures being ~5,000 operations
            self._fn = compiled_graph(self._fn)
        self._maps = {}

    def values(self, x: np.ndarray, u: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Bounded quantities (bounds x points) at states ``x`` and inputs ``u``."""
        m = x.shape[1]
        v = np.empty((len(self.bounds), m))
        y = None
        if self._fn is not None:
            # maps of few sizes (16 per octave, however the checks select samples),
            # the last sample repeated to fill
            size = m if m <= 16 else -(-m // (1 << (m.bit_length() - 4))) << (m.bit_length() - 4)
            if size not in self._maps:
                self._maps[size] = self._fn.map("domain_map", "serial", size, [2], [])
            xs, us = x, u
            if size > m:
                fill = np.repeat(np.arange(m), np.r_[np.ones(m - 1, int), size - m + 1])
                xs, us = x[:, fill], u[:, fill]
            y = evaluate(self._maps[size], [xs, us, p])[0][0][:, :m].reshape(
                len(self.out_rows), m)
        for r, (is_state, i) in enumerate(self.rows):
            v[r] = x[i] if is_state else y[i]
        return v

    def values_from(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bounded quantities from states ``x`` and all outputs ``y`` (same columns), for
        a caller that has the outputs already (:func:`check_domain`)."""
        v = np.empty((len(self.bounds), x.shape[1]))
        for r, (is_state, i) in enumerate(self.rows):
            v[r] = x[i] if is_state else y[self.out_rows[i]]
        return v

    def first_violation(self, v: np.ndarray):
        """``(point, bound row)`` of the first sample out of the domain, or None."""
        if not self.bounds:
            return None
        bad = ~np.isfinite(v) | (v < self.low[:, None]) | (v > self.high[:, None])
        cols = np.flatnonzero(np.any(bad, axis=0))
        if cols.size == 0:
            return None
        c = int(cols[0])
        return c, int(np.flatnonzero(bad[:, c])[0])

    def margin(self, row: int, value: float) -> float:
        """Signed distance inside the bound of ``row`` (negative: outside)."""
        lo, hi = self.low[row], self.high[row]
        if not np.isfinite(value):
            return -np.inf
        return min(value - lo, hi - value)


def _domain(plant, stable: bool = False) -> _Domain:
    cache = plant.__dict__.setdefault("_simulation", {})
    if "domain" not in cache:
        cache["domain"] = _Domain(plant, stable)
    return cache["domain"]


def check_domain(plant, t, x, u, y=None) -> None:
    """Raise :class:`SimulationError` at the first sample of a trajectory (``t``, states
    ``x`` and inputs ``u`` as columns) outside ``plant.domain``, the crossing interpolated
    linearly between the samples. For integrators other than :func:`simulate` (sampled
    loops, sinestreams), which hold the same graph. ``y``: the plant's outputs at those
    samples when the caller has them already (not evaluated again)."""
    t = np.asarray(t, dtype=float).ravel()
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    dom = _domain(plant, stable=True)
    if not np.all(np.isfinite(x)):
        k = int(np.flatnonzero(~np.all(np.isfinite(x), axis=0))[0])
        _fail(plant, t[k], x[:, max(k - 1, 0)], "the state became non-finite")
    if not dom.bounds:
        return
    v = dom.values(x, u, plant.parameter_vector) if y is None else \
        dom.values_from(x, np.asarray(y, dtype=float))
    hit = dom.first_violation(v)
    if hit is None:
        return
    k, row = hit
    tc = t[k]
    if k > 0:
        m0, m1 = dom.margin(row, v[row, k - 1]), dom.margin(row, v[row, k])
        if np.isfinite(m1) and m0 > 0 > m1:
            tc = t[k - 1] + (t[k] - t[k - 1]) * m0 / (m0 - m1)
    _leave(plant, dom.bounds[row], tc, v[row, k], x[:, max(k - 1, 0)])


def _leave(plant, bound, time: float, value: float, x_before):
    sig = plant.signal(bound.name)
    parts = ", ".join(f"{n}={v:.4g}" for n, v in zip(plant.state_names, x_before))
    err = SimulationError(
        f"plant {plant.name!r} left its physical domain: {bound.describe(sig.unit)} fails "
        f"({bound.name} = {value:.6g} {sig.unit} just after); reached t = {time:.6g} s "
        f"with state {parts}")
    err.time, err.signal, err.bound = float(time), bound.name, bound
    raise err


# -------------------------------------------------------------------- simulate
def simulate(plant, t, inputs=None, x0=None, *, rtol=1e-6, atol=1e-8, max_steps=100000,
             breakpoints=None):
    """See :meth:`plants.model.Plant.simulate`."""
    t = time_grid(t)
    rtol, atol, max_steps = _tolerances(rtol, atol, max_steps)
    from_op = x0 is not None and hasattr(x0, "states") and hasattr(x0, "inputs")
    x_init = plant.state_vector(x0)
    base = (np.asarray(x0.inputs, dtype=float).ravel() if from_op else plant.nominal_inputs())
    given = _Inputs(plant, t, inputs, base)
    u_samples, u_mid = given.on_grid()
    values = given.values
    restarts, splits = _breakpoints(t, breakpoints)
    edges = _edges(plant, u_mid)
    scale = plant.state_scales()
    p = plant.parameter_vector
    dom = _domain(plant)

    v0 = dom.values(x_init[:, None], u_samples[:, :1], p)
    hit = dom.first_violation(v0)
    if hit is not None:
        b = dom.bounds[hit[1]]
        raise SignalError(f"plant {plant.name!r}: the initial state is outside the physical "
                          f"domain: {b.describe(plant.signal(b.name).unit)} does not hold "
                          f"({b.name} = {v0[hit[1], 0]:.6g})")

    run = _Run(plant, t, u_samples, u_mid, values, rtol, atol, max_steps, dom, p, scale)
    run.z[:, 0] = x_init / scale
    n = t.size
    # segments between the user's breakpoints; an interval split by one is its own piece
    cuts = sorted(restarts | set(splits) | {k + 1 for k in splits} | {0, n - 1})
    for a, b in zip(cuts[:-1], cuts[1:]):
        if a in splits and b == a + 1:
            run.split_interval(a, splits[a])
        elif not run.whole(a, b):
            run.careful(a, b, edges)

    x = run.z * scale[:, None]
    return SimulationResponse(plant, t, x, u_samples, p)


class SimulationResponse(control.TimeResponseData):
    """The ``control.TimeResponseData`` of :func:`simulate`, its outputs evaluated when
    first read (``outputs``, ``y``, ``to_pandas()``, a plot, a pickle): all of them at
    every sample in one call of the compiled output map, then kept. The engine's 70
    outputs cost ~30 us a sample (the surge margins' Newton steps), 25 times its
    integration on 6,001 points, so a caller that reads states only, or reads nothing of
    a run that only had to stay in the domain, does not pay for them. The states and the
    domain are checked by :func:`simulate` itself; an output that is not finite raises
    :class:`SimulationError` when the outputs are evaluated, with its name and time."""

    def __init__(self, plant, t, x, u, p):
        self._pending = None
        # outputs' shape only: the array is replaced by the evaluated one when first read
        super().__init__(t, np.empty((plant.noutputs, t.size)), x, u,
                         output_labels=plant.output_names, state_labels=plant.state_names,
                         input_labels=plant.input_names, sysname=plant.name,
                         title=f"{plant.name} simulation")
        self._pending = (plant, x, u, p)

    @property
    def y(self):
        if self._pending is not None:
            plant, x, u, p = self._pending
            y = evaluate(_output_map(plant, x.shape[1]), [x, u, p])[0][0]
            if not np.all(np.isfinite(y)):
                k = int(np.flatnonzero(~np.all(np.isfinite(y), axis=0))[0])
                bad = plant.output_names[int(np.flatnonzero(~np.isfinite(y[:, k]))[0])]
                raise SimulationError(f"plant {plant.name!r}: output {bad!r} is not finite "
                                      f"at t = {self.t[k]:.6g} s")
            self._y, self._pending = y, None
        return self._y

    @y.setter
    def y(self, value):
        self._y = value

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_y"], state["_pending"] = self.y, None  # by value: no plant, no library
        return state


class _Run:
    """The state of one simulation: the scaled states so far and the work spent."""

    def __init__(self, plant, t, u_samples, u_mid, values, rtol, atol, max_steps, dom, p,
                 scale):
        self.plant, self.t, self.u_samples, self.u_mid = plant, t, u_samples, u_mid
        self.values = values
        self.rtol, self.atol, self.max_steps = rtol, atol, max_steps
        self.dom, self.p, self.scale = dom, p, scale
        self.z = np.empty((plant.nstates, t.size))
        self.used = 0
        self.interval_steps = max(500, max_steps // _INTERVAL_FRACTION)

    # ---------------------------------------------------------------- pieces
    def _one(self, z0, u, dt):
        """Integrate one held interval of length ``dt``; (z_end, steps)."""
        integ = _integrator(self.plant, np.array([1.0]), self.rtol, self.atol,
                            self.interval_steps, False, scaled=True)
        try:
            zf, steps = _advance(integ, z0, np.concatenate([u, self.p, [dt]]))
        except RuntimeError:
            self.used += _steps_of_failed(integ)
            raise
        return zf.ravel(), steps

    def _spend(self, steps: int, k_end: int, intervals: int):
        self.used += steps
        if self.used > self.max_steps:
            rate = steps / max(intervals, 1)
            _fail(self.plant, self.t[k_end], self.z[:, k_end] * self.scale,
                  f"the integration took more than max_steps = {self.max_steps} CVODES steps "
                  f"(about {rate:.0f} per output interval at the end: stiff or chattering, "
                  f"e.g. a valve on its seat); raise max_steps to integrate further")

    def _grid(self, k: int, length: int) -> np.ndarray:
        """The grid of intervals ``k .. k + length - 1`` relative to ``t[k]`` (a uniform
        one exactly uniform, so that chunks share their integrator)."""
        t = self.t
        grid = t[k + 1:k + length + 1] - t[k]
        h0 = grid[0]
        uniform = h0 * np.arange(1.0, length + 1.0)
        if np.allclose(grid, uniform, rtol=0.0, atol=1e-9 * h0 * length):
            grid = uniform
        return grid

    def _call(self, k: int, length: int, interval_steps: int):
        """One CVODES call over intervals ``k .. k + length - 1`` from ``z[:, k]``:
        ``(states or None on failure, steps)``."""
        u = self.u_mid[:, k:k + length]
        constant = bool(np.all(u == u[:, :1]))
        integ = _integrator(self.plant, self._grid(k, length), self.rtol, self.atol,
                            interval_steps, not constant)
        try:
            if constant:
                zs, steps = _advance(integ, self.z[:, k], np.concatenate([u[:, 0], self.p]))
            else:
                zs, steps = _advance(integ, self.z[:, k], self.p, u)
        except RuntimeError:
            return None, _steps_of_failed(integ)
        zs = zs.reshape(self.plant.nstates, length)
        return (zs if np.all(np.isfinite(zs)) else None), steps

    def whole(self, a: int, b: int) -> bool:
        """The fast path: grid points ``a .. b`` in one call, CVODES free to step across
        the inputs' edges, at most ``max(500, 4 max_steps / intervals)`` steps per
        interval. False if it fails (then :meth:`careful` takes over)."""
        length = b - a
        cap = int(min(self.interval_steps, max(500, 4 * self.max_steps // length)))
        zs, steps = self._call(a, length, cap)
        if zs is None:
            self.used += steps
            return False
        self.z[:, a + 1:b + 1] = zs
        self._check(a, length, coarse=True)
        self._spend(steps, b, length)
        return True

    def careful(self, a: int, b: int, edges: set[int]):
        """Grid points ``a .. b`` in chunks from ``z[:, a]``, restarted at every input
        edge, each chunk continuing from the last good state; the chunks grow while the
        work per interval leaves room in the budget ``max_steps``."""
        stops = sorted({e for e in edges if a < e < b} | {b})
        target, k = _FIRST_CHUNK, a
        while k < b:
            end = next(s for s in stops if s > k)
            length = min(end - k, target)
            steps = self.chunk(k, length)
            k += length
            rate = max(steps / length, 1.0)
            room = (self.max_steps - self.used) / (2.0 * rate)
            target = next((c for c in _CHUNKS if c <= room), 1)

    def chunk(self, k: int, length: int) -> int:
        """Intervals ``k .. k + length - 1`` in one call; on failure, interval by interval
        from ``z[:, k]``, the last good state. Returns the steps taken."""
        zs, steps = self._call(k, length, self.interval_steps)
        if zs is None:
            self._spend(steps, k, length)
            return steps + self._intervals(k, length)
        self.z[:, k + 1:k + length + 1] = zs
        self._check(k, length)
        self._spend(steps, k + length, length)
        return steps

    def _intervals(self, k: int, length: int) -> int:
        """The chunk again, one interval per call, from the last good state."""
        total = 0
        for j in range(k, k + length):
            zj = self.z[:, j]
            try:
                znext, steps = self._one(zj, self.u_mid[:, j], self.t[j + 1] - self.t[j])
            except RuntimeError as exc:
                self._failed(exc, self.t[j], self.t[j + 1], zj)
            if not np.all(np.isfinite(znext)):
                _fail(self.plant, self.t[j], zj * self.scale, "the state became non-finite")
            self.z[:, j + 1] = znext
            self._check(j, 1)
            self._spend(steps, j + 1, 1)
            total += steps
        return total

    def _failed(self, exc, ta: float, tb: float, z0):
        """Raise the error of a failed interval ``[ta, tb]`` started from ``z0``."""
        text = str(exc)
        if "mxstep" in text or "CV_TOO_MUCH_WORK" in text:
            reason = (f"more than {self.interval_steps} CVODES steps in the output interval "
                      f"[{ta:.6g}, {tb:.6g}] s (max_steps / {_INTERVAL_FRACTION}): stiff or "
                      f"chattering there, e.g. a valve on its seat; refine the grid or raise "
                      f"max_steps")
        else:
            reason = (f"CVODES failed in [{ta:.6g}, {tb:.6g}] s "
                      f"({text.strip().splitlines()[-1][:200] if text.strip() else 'no reason'})")
        _fail(self.plant, ta, z0 * self.scale, reason)

    def split_interval(self, k: int, inner: list[float]):
        """Interval ``k`` in pieces at the breakpoints ``inner``, each piece held at the
        inputs' value at its own midpoint."""
        edges = np.concatenate([[self.t[k]], sorted(inner), [self.t[k + 1]]])
        held = self.values(0.5 * (edges[1:] + edges[:-1]))
        zk = self.z[:, k]
        for i in range(edges.size - 1):
            try:
                znew, steps = self._one(zk, held[:, i], edges[i + 1] - edges[i])
            except RuntimeError as exc:
                self._failed(exc, edges[i], edges[i + 1], zk)
            if not np.all(np.isfinite(znew)):
                _fail(self.plant, edges[i], zk * self.scale, "the state became non-finite")
            v = self.dom.values((znew * self.scale)[:, None], held[:, i:i + 1], self.p)
            hit = self.dom.first_violation(v)
            if hit is not None:
                self._locate(zk, held[:, i], edges[i], edges[i + 1], hit[1], v[hit[1], 0])
            self.used += steps
            zk = znew
        self.z[:, k + 1] = zk
        self._check(k, 1)
        self._spend(0, k + 1, 1)

    def _check(self, k: int, length: int, coarse: bool = False):
        """Domain at the samples ``k + 1 .. k + length``; on a violation, locate it.

        With ``coarse`` (one integrator call over a dense grid), the bounded outputs
        (the engine's pressures and temperatures: ~4 us a sample, more than its
        integration on 6,001 samples; bounded states are read at every sample) are
        evaluated first at about :data:`DOMAIN_COARSE_CHECKS` samples evenly spread, then
        at every sample of each stretch where a bounded quantity comes closer to its
        bound than twice its change across the stretch: a crossing anywhere inside is
        found at its first sample, as by the check of every sample, unless the quantity
        leaves the domain and comes back within one stretch (10 ms of a 5 s run on
        6,001 samples)."""
        if not self.dom.bounds:
            return
        cols = np.arange(k + 1, k + length + 1)
        stride = length // DOMAIN_COARSE_CHECKS if coarse else 1
        if stride > 1 and self.dom.out_rows:
            cols, v = self._near_bounds(k, length, stride)
        else:
            v = self.dom.values(self.z[:, cols] * self.scale[:, None],
                                self.u_samples[:, cols], self.p)
        hit = self.dom.first_violation(v)
        if hit is None:
            return
        c, row = hit
        j = int(cols[c]) - 1  # the interval [t_j, t_j+1] in which the bound is crossed
        self._locate(self.z[:, j], self.u_mid[:, j], self.t[j], self.t[j + 1], row,
                     v[row, c])

    def _near_bounds(self, k: int, length: int, stride: int) -> np.ndarray:
        """The samples of ``k + 1 .. k + length`` to check (see :meth:`_check`), the
        coarse ones and every sample of the stretches that come near a bound, in order,
        and the bounded quantities there."""
        dom = self.dom
        coarse = np.unique(np.r_[k, np.arange(k + stride, k + length, stride), k + length])
        v = dom.values(self.z[:, coarse] * self.scale[:, None], self.u_samples[:, coarse],
                       self.p)
        with np.errstate(invalid="ignore"):
            margin = np.minimum(v - dom.low[:, None], dom.high[:, None] - v)
            change = np.abs(np.diff(v, axis=1))
            near = np.minimum(margin[:, :-1], margin[:, 1:]) <= 2.0 * change
        near = np.any(near | ~np.isfinite(change), axis=0)  # per stretch
        # bounded states (free to read) at every sample: a stretch with one out is dense
        rows = [(r, i) for r, (is_state, i) in enumerate(dom.rows) if is_state]
        if rows:
            xs = self.z[[i for _r, i in rows], k + 1:k + length + 1] \
                * self.scale[[i for _r, i in rows], None]
            lo, hi = dom.low[[r for r, _i in rows], None], dom.high[[r for r, _i in rows], None]
            out = np.flatnonzero(np.any(~np.isfinite(xs) | (xs < lo) | (xs > hi), axis=0))
            if out.size:
                near[np.searchsorted(coarse, k + 1 + out[0]) - 1] = True
        dense = np.concatenate([np.arange(coarse[i] + 1, coarse[i + 1])
                                for i in np.flatnonzero(near)] + [np.zeros(0, int)])
        if dense.size == 0:
            return coarse[1:], v[:, 1:]
        vd = dom.values(self.z[:, dense] * self.scale[:, None], self.u_samples[:, dense],
                        self.p)
        cols = np.concatenate([coarse[1:], dense])
        order = np.argsort(cols, kind="stable")
        return cols[order], np.hstack([v[:, 1:], vd])[:, order]

    def _locate(self, z0, u, ta: float, tb: float, row: int, value_after: float):
        """Bisect ``[ta, tb]`` for the first time the bound ``row`` fails, from ``z0`` at
        ``ta`` with the held inputs ``u``; raise the domain error there."""
        dom, scale = self.dom, self.scale
        lo, hi = 0.0, 1.0
        z_lo = z0
        for _ in range(_LOCATE_HALVINGS):
            mid = 0.5 * (lo + hi)
            try:
                zm, _steps = self._one(z0, u, mid * (tb - ta))
            except RuntimeError:
                hi = mid
                continue
            vm = dom.values((zm * scale)[:, None], u[:, None], self.p)[row, 0]
            if dom.margin(row, vm) >= 0:
                lo, z_lo = mid, zm
            else:
                hi, value_after = mid, vm
        _leave(self.plant, dom.bounds[row], ta + hi * (tb - ta), value_after, z_lo * scale)


def _fail(plant, time, x, reason):
    parts = ", ".join(f"{n}={v:.4g}" for n, v in zip(plant.state_names, x))
    err = SimulationError(f"plant {plant.name!r}: {reason}; reached t = {time:.6g} s with "
                          f"state {parts}")
    err.time, err.signal, err.bound = float(time), None, None
    raise err
