"""Parameter estimation: fit chosen parameters of a plant to measured records.

Method
------
The free parameters ``p_i`` are scaled by their nominal values, ``theta_i = p_i / p_i0``,
and bounded. For each record the simulated outputs are one CasADi function of ``theta``:

1. the initial state solves the record's trim equations (the structure of
   :func:`validation.compare.initial_condition`) by Newton (``rootfinder``), started from
   :func:`linearize.trim`'s solution at the nominal parameters; its derivative
   ``dx0/dtheta`` comes from the implicit function theorem;
2. the measured inputs are replayed by CVODES exactly as :meth:`plants.model.Plant.simulate`
   does (scaled states, inputs piecewise constant at the interval midpoints), with the
   parameters as integrator parameters, so that ``dy(t_k)/dtheta`` comes from CVODES's
   forward sensitivity equations;
3. the outputs are ``h(x, u, p)`` at the samples.

The residuals are ``r = (y_sim - y_meas) / sigma_j`` for every sample of every measured
output ``j``, with ``sigma_j`` the measurement noise (given, or estimated from the records
by :func:`validation.data.noise_std`), so that outputs in different units weigh by their
accuracy. ``scipy.optimize.least_squares`` (trust-region reflective, bounds) minimizes
``sum r^2 / 2`` with the exact Jacobian.

Uncertainty (Gauss-Newton, at the optimum): covariance
``C = s^2 (J^T J)^{-1}`` with ``s^2 = sum r^2 / (m - n)`` (``m`` residuals, ``n``
parameters), standard errors ``sqrt(diag C)``, confidence intervals
``estimate +- t_{(1+c)/2, m-n} se`` and correlations ``C_ij / (se_i se_j)``. They are
local and assume white noise and a correct model structure; a parameter at a bound, or a
nearly singular ``J^T J`` (an unidentifiable combination), is reported.

Limitation: the seat contacts of the plants (eq 73) switch their damping on at impact;
forward sensitivities do not carry the jump of such a switch, so the Jacobian is inexact
at the few samples of a seat impact (the optimizer still converges on the exact
residual; the covariance carries that small error).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy import optimize, stats

from linearize import OperatingPointSpec
from linearize.arguments import (
    choice,
    finite_number,
    flag,
    name_list,
    positive_integer,
    positive_number,
)
from linearize.errors import TrimError
from plants.errors import ArgumentTypeError, ParameterError, SimulationError
from plants.integration import scaled_integrator, scaled_ode
from plants.quiet import quiet_native_output
from plants.simulation import input_trajectory
from plants.suggest import did_you_mean
from plants.units import format_value, from_si, parse_typed_value

from .compare import (
    REPLAY_CHUNK,
    Comparison,
    compare,
    initial_condition,
    initial_operating_point,
)
from .data import Record, measured_outputs, noise_std, read_records
from .errors import DataError, EstimationError
from .files import atomic_write_text

__all__ = [
    "FreeParameter",
    "free_parameters",
    "EstimationResult",
    "fit",
    "fit_data",
    "calibrated_toml",
    "write_calibrated",
    "DEFAULT_BOUNDS",
]

#: Default bounds of a free parameter, as factors of its nominal value (clipped to the
#: parameter's declared range).
DEFAULT_BOUNDS = (0.5, 2.0)

#: Bound of the fitted initial offsets, in noise standard deviations of the output.
INITIAL_BOUND = 50.0

#: Residual size (in noise standard deviations) beyond which the first, robust pass of
#: the fit discounts a sample.
ROBUST_SCALE = 3.0

#: Fewest and most residual evaluations a fit may be given (each pass of the optimizer
#: needs one evaluation and one Jacobian to take a step at all).
MIN_EVALUATIONS, MAX_EVALUATIONS = 2, 100_000

#: Largest condition number of the column-normalized Fisher information ``J^T J`` of the
#: free parameters that still identifies them (1e12: correlations within 1e-12 of 1).
IDENTIFIABLE_CONDITION = 1e12

#: Smallest norm of a parameter's column of the weighted Jacobian (noise standard
#: deviations per unit relative change) that counts as a sensitivity.
SENSITIVITY_FLOOR = 1e-6


# ----------------------------------------------------------------- free parameters
@dataclass(frozen=True)
class FreeParameter:
    """One parameter to estimate, with its bounds (SI)."""

    name: str
    index: int
    nominal: float
    low: float
    high: float
    unit: str
    display_unit: str

    @property
    def scale(self) -> float:
        """Scale of the fitted variable ``theta = value / scale``."""
        return abs(self.nominal) if self.nominal != 0 else max(abs(self.low), abs(self.high))


def free_parameters(plant, items: Sequence) -> list[FreeParameter]:
    """The parameters to estimate, from names and optional bounds.

    Parameters
    ----------
    plant : plants.model.Plant
    items : sequence
        Each ``"name"`` or ``"name:low:high"`` (bounds with units, ``"bulk_modulus:5000
        bar:20000 bar"``; a bare number only where the parameter's display unit is SI),
        a ``(name, low, high)`` tuple in SI, or a :class:`FreeParameter`. Without bounds:
        :data:`DEFAULT_BOUNDS` times the nominal value, within the declared range.

    Raises
    ------
    ParameterError
        Unknown parameter, a bound of the wrong unit or outside the declared range,
        ``low >= high``, a nominal value outside its bounds, or a parameter given twice.
    """
    params = plant.params
    names = list(params.names())
    values = params.vector()
    out: list[FreeParameter] = []
    if isinstance(items, (str, FreeParameter)):
        items = [items]  # one parameter, not its letters
    elif isinstance(items, Mapping) or not isinstance(items, Sequence):
        raise ArgumentTypeError(f"free parameters: expected a list of names (or 'name:low:"
                                f"high', (name, low, high)), got {type(items).__name__}")
    if not items:
        raise ParameterError("no free parameter given (e.g. discharge_coefficient:0.4:0.9)")
    for item in items:
        if isinstance(item, FreeParameter):
            out.append(item)
            continue
        if isinstance(item, str):
            name, *bounds = [s.strip() for s in item.split(":")]
            if len(bounds) not in (0, 2):
                raise ParameterError(f"free parameter {item!r}: write name or name:low:high")
        elif isinstance(item, (tuple, list)) and item and isinstance(item[0], str):
            name, *bounds = item
            if len(bounds) not in (0, 2):
                raise ParameterError(f"free parameter {item!r}: give (name, low, high)")
        else:
            raise ArgumentTypeError(f"free parameter {item!r:.60}: expected a name, "
                                    f"'name:low:high' or (name, low, high)")
        if name not in names:
            hint = did_you_mean(name, names)
            raise ParameterError(f"unknown parameter {name!r} for plant {plant.name!r}{hint}")
        spec = params.spec(name)
        i = names.index(name)
        nominal = float(values[i])
        if bounds:
            lo, hi = (_bound(name, b, spec) for b in bounds)
        else:
            if nominal == 0:
                raise ParameterError(f"free parameter {name!r}: its nominal value is 0; give "
                                     f"bounds, e.g. {name}:low:high")
            lo, hi = sorted((DEFAULT_BOUNDS[0] * nominal, DEFAULT_BOUNDS[1] * nominal))
            lo = max(lo, spec.low) if spec.low is not None else lo
            hi = min(hi, spec.high) if spec.high is not None else hi
            if spec.low is not None and spec.low_open and lo <= spec.low:
                lo = spec.low + 1e-6 * (hi - spec.low)
        for v, side in ((lo, "low"), (hi, "high")):
            reason = spec.check(v)
            if reason:
                raise ParameterError(f"free parameter {name!r}: {side} bound "
                                     f"{format_value(v)} {spec.unit}: {reason}")
        if not lo < hi:
            raise ParameterError(f"free parameter {name!r}: low bound must be below the high")
        if not lo <= nominal <= hi:
            raise ParameterError(f"free parameter {name!r}: nominal value "
                                 f"{format_value(from_si(nominal, spec.unit, spec.display_unit))}"
                                 f" {spec.display_unit} lies outside its bounds")
        out.append(FreeParameter(name, i, nominal, float(lo), float(hi), spec.unit,
                                 spec.display_unit))
    seen = set()
    for f in out:
        if f.name in seen:
            raise ParameterError(f"free parameter {f.name!r} is given twice")
        seen.add(f.name)
    return out


def _bound(name: str, text, spec) -> float:
    if not isinstance(text, str):
        try:
            return finite_number(f"free parameter {name!r}: bound", text)
        except (ArgumentTypeError, ValueError) as exc:
            raise ParameterError(str(exc)) from None
    try:
        return parse_typed_value(text, spec.unit, spec.display_unit)
    except ValueError as exc:
        raise ParameterError(f"free parameter {name!r}: bound {text!r}: {exc}") from None


# ------------------------------------------------------------- record functions
class _RecordModel:
    """Weighted residuals of one record and their exact Jacobian with respect to the
    scaled free parameters ``theta`` and the record's own initial offsets ``ell``.

    ``ell`` holds, for each held state the record measures (the EHSA piston), the
    deviation of its true initial value from the measured rest value, in units of that
    output's noise: ``x_i(0) = rest_i + ell_i sigma_i``. The rest value is an average of
    noisy samples; without ``ell`` its error shifts the whole transient (and the instant
    of a seat impact) and biases the parameters.

    The sensitivities ``S = dx/d(theta, ell)`` are propagated explicitly with the state
    (forward sensitivity equations ``dS/dt = f_x S + f_p D``, ``D = dp/dtheta``) by one
    CVODES integration of the augmented system, from ``S(0)`` given by the implicit
    function theorem on the trim equations; ``dy/d(theta, ell) = h_x S + h_p D``.
    """

    def __init__(self, plant, record: Record, free: list[FreeParameter], outputs: list[str],
                 sigma: Mapping[str, float], mode: str, rtol: float, atol: float,
                 fit_initial: bool, chunk: int | None = REPLAY_CHUNK):
        self.plant = plant
        self.record = record
        self.free = free
        self.outputs = [k for k in outputs if k in record.outputs]
        nx, npar = plant.nstates, plant.p.numel()
        self.sx, self.su = plant.state_scales(), plant.input_scales()
        t = record.time
        self.op = initial_operating_point(plant, record, mode)
        ic = initial_condition(plant, record, mode)
        self.structure = OperatingPointSpec.from_keywords(
            plant, ic.fix, ic.free, None, ic.derivatives, None).structure()
        self.u_samples, self.u_mid = input_trajectory(plant, t, dict(record.inputs),
                                                      np.asarray(self.op.inputs, dtype=float))
        self.initial_names = [k for k in plant.held_states
                              if fit_initial and k in record.outputs and k in ic.fix]
        self.n_local = len(self.initial_names)
        self.sigma = dict(sigma)
        nd = len(free) + self.n_local
        self.D = np.zeros((npar, nd))
        for j, fp in enumerate(free):
            self.D[fp.index, j] = fp.scale
        self.trim_equations = _trim_equations(plant, self.structure)
        rows = [plant.output_index(k) for k in self.outputs]
        # (first sample, last sample, integrators, output map) of each chunk: one for the
        # whole record up to `chunk` samples, else chunks of `chunk` intervals, each
        # integrated from the last state and sensitivities of the one before, so that the
        # memory of an evaluation is that of a chunk (the residuals and the Jacobian
        # excepted: they are the least-squares problem)
        self.chunks = []
        for a, b, grid in _chunk_grids(t, chunk):
            self.chunks.append((a, b, _sensitivity_integrator(plant, grid, nd, rtol, atol),
                                _output_sensitivities(plant, rows, nd, b - a + 1)))
        self.measured = np.concatenate([record.outputs[k] for k in self.outputs])
        self.weights = np.concatenate([np.full(t.size, 1.0 / sigma[k]) for k in self.outputs])
        self.n_residuals = int(self.measured.size)
        self._z = None
        self._nx, self._npar, self._nd = nx, npar, nd

    def _parameters(self, theta):
        p = self.plant.parameter_vector
        for j, fp in enumerate(self.free):
            p[fp.index] = theta[j] * fp.scale
        return p

    def _initial(self, p, ell, sens: bool):
        """x(0) and, if asked, dx(0)/d(theta, ell) by the implicit function theorem."""
        s, plant = self.structure, self.plant
        nx, nd = self._nx, self._nd
        x_known = np.asarray(self.op.states, dtype=float).copy()
        for j, name in enumerate(self.initial_names):
            i = plant.state_index(name)
            x_known[i] += ell[j] * self.sigma[name]
        u_known = self.u_samples[:, 0].copy()
        q = np.concatenate([p, x_known, u_known])
        fs, fi = list(s.free_states), list(s.free_inputs)
        z0 = self._z if self._z is not None else np.concatenate(
            [self.op.states[fs] / self.sx[fs], self.op.inputs[fi] / self.su[fi]])
        g, solver, g_jac = self.trim_equations
        if s.n_unknowns:
            z = np.asarray(solver(z0, q)).ravel()
            res = np.asarray(g(z, q)).ravel()
            if not (np.all(np.isfinite(z)) and np.max(np.abs(res)) < 1e-7):
                raise RuntimeError("the initial operating point does not converge")
            self._z = z
        else:
            z = np.zeros(0)
        x = x_known.copy()
        x[fs] = z[:len(fs)] * self.sx[fs]
        if not sens:
            return x, None
        S = np.zeros((nx, nd))
        for j, name in enumerate(self.initial_names):
            S[plant.state_index(name), len(self.free) + j] = self.sigma[name]
        if s.n_unknowns:
            gz, gq = (np.asarray(v) for v in g_jac(z, q))
            npar = self._npar
            dq = np.zeros((q.size, nd))
            dq[:npar, :] = self.D
            dq[npar:npar + nx, :] = S
            dz = -np.linalg.solve(gz, gq @ dq)
            S[fs, :] = dz[:len(fs)] * self.sx[fs][:, None]
        return x, S

    def evaluate(self, theta, ell, jac: bool):
        p = self._parameters(theta)
        x0, S0 = self._initial(p, ell, jac)
        sx = self.sx
        nx, nd = self._nx, self._nd
        if jac:
            w = np.concatenate([x0 / sx, (S0 / sx[:, None]).ravel(order="F")])
        else:
            w = x0 / sx
        n = self.record.n_samples
        y = np.empty(n * len(self.outputs))
        dy = np.empty((y.size, nd)) if jac else None
        Dvec = self.D.ravel(order="F")
        x_start = x0
        for a, b, integrators, outputs_map in self.chunks:
            u_mid = self.u_mid[:, a:b]
            if jac:
                out = integrators[0](x0=w, p=np.concatenate([p, Dvec]), u=u_mid)
            else:
                out = integrators[1](x0=w, p=p, u=u_mid)
            wf = np.asarray(out["xf"])
            X = np.hstack([x_start[:, None], wf[:nx, :] * sx[:, None]])
            U = self.u_samples[:, a:b + 1]
            # output-major, as the measured vector: output j's samples a..b
            at = (np.arange(len(self.outputs))[:, None] * n + np.arange(a, b + 1)).ravel()
            if jac:
                Sz = np.hstack([w[nx:, None], wf[nx:, :]])
                yc, dyc = outputs_map(X, U, p, Sz, Dvec)
                y[at] = np.asarray(yc).ravel()
                dy[at] = np.asarray(dyc)
            else:
                y[at] = np.asarray(outputs_map.values(X, U, p)).ravel()
            w, x_start = wf[:, -1].copy(), X[:, -1].copy()
        r = (y - self.measured) * self.weights
        if jac:
            dy *= self.weights[:, None]  # in place: the Jacobian is the largest array
            return r, dy[:, :len(self.free)], dy[:, len(self.free):]
        return r, None, None


def _chunk_grids(t: np.ndarray, chunk: int | None):
    """``(a, b, grid)`` per chunk of the samples ``t``: the samples ``a .. b`` and the
    integration grid: ``t`` itself for a record of at most ``chunk`` samples (or
    ``chunk`` None or 0), else chunks of ``chunk`` intervals on grids relative to their
    first sample (the plants are time-invariant), the same array for every chunk of a
    uniformly sampled record, so that they share one integrator."""
    n = t.size
    if not chunk or n <= chunk:
        return [(0, n - 1, t)]
    h = (t[-1] - t[0]) / (n - 1)
    uniform = bool(np.allclose(np.diff(t), h, rtol=0.0, atol=1e-9 * h))
    out, a = [], 0
    while a < n - 1:
        b = min(a + int(chunk), n - 1)
        grid = h * np.arange(b - a + 1.0) if uniform else t[a:b + 1] - t[a]
        out.append((a, b, grid))
        a = b
    return out


def _trim_equations(plant, s):
    """Scaled trim residual ``g(z, q)``, its Newton solver and ``(g_z, g_q)``, with
    ``q = [p, known states, known inputs]``; cached per plant and structure."""
    cache = plant.__dict__.setdefault("_estimation_trim", {})
    if s in cache:
        return cache[s]
    nx, nu, npar = plant.nstates, plant.ninputs, plant.p.numel()
    sx, su = plant.state_scales(), plant.input_scales()
    z = ca.SX.sym("z", s.n_unknowns)
    q = ca.SX.sym("q", npar + nx + nu)
    x, u = s.compose(z, q[npar:npar + nx], q[npar + nx:], sx, su)
    f = ca.substitute(plant.f, ca.vertcat(plant.x, plant.u, plant.p),
                      ca.vertcat(x, u, q[:npar]))
    g = ca.vertcat(*[f[i] / sx[i] for i in s.state_equations])
    g_fun = ca.Function("g", [z, q], [g])
    solver = ca.rootfinder(f"{plant.name}_fit_x0", "newton", {"x": z, "p": q, "g": g},
                           {"abstol": 1e-12, "max_iter": 50, "error_on_fail": False,
                            "show_eval_warnings": False})
    g_jac = ca.Function("g_jac", [z, q], [ca.jacobian(g, z), ca.jacobian(g, q)])
    cache[s] = (g_fun, solver, g_jac)
    return cache[s]


def _sensitivity_integrator(plant, t, nd, rtol, atol):
    """CVODES integrators on the grid ``t`` (as :meth:`Plant.simulate`: scaled states,
    piecewise-constant inputs): ``[0]`` of the state and its ``nd`` forward
    sensitivities (parameters ``[p, vec(D)]``), ``[1]`` of the state alone."""
    cache = plant.__dict__.setdefault("_estimation_integrators", {})
    key = (t.tobytes(), nd, rtol, atol)
    if key in cache:
        return cache[key]
    nx, npar = plant.nstates, plant.p.numel()
    z, fz = scaled_ode(plant.x, plant.f, plant.state_scales())
    Sz = ca.SX.sym("S", nx, nd)
    D = ca.SX.sym("D", npar, nd)
    dS = ca.mtimes(ca.jacobian(fz, z), Sz) + ca.mtimes(ca.jacobian(fz, plant.p), D)
    # the sensitivities are of the scaled states already: the augmented state is integrated
    # as it is (no second scaling)
    common = {"u": plant.u, "grid": [float(v) for v in t[1:]], "t0": float(t[0]),
              "rtol": rtol, "atol": atol, "max_steps": 200000}
    aug = scaled_integrator(f"{plant.name}_fit_sens", ca.vertcat(z, ca.vec(Sz)),
                            ca.vertcat(fz, ca.vec(dS)), p=ca.vertcat(plant.p, ca.vec(D)),
                            **common)
    plain = scaled_integrator(f"{plant.name}_fit", z, fz, p=plant.p, **common)
    if len(cache) > 16:
        cache.pop(next(iter(cache)))
    cache[key] = (aug, plain)
    return cache[key]


class _OutputMap:
    """Selected outputs over the samples and their sensitivities ``h_x S + h_p D``."""

    def __init__(self, plant, rows, nd, n):
        nx, npar = plant.nstates, plant.p.numel()
        sx = ca.DM(plant.state_scales())
        h = plant.h[rows]
        Sz = ca.SX.sym("S", nx * nd)
        D = ca.SX.sym("D", npar * nd)
        Sx = ca.reshape(Sz, nx, nd) * ca.repmat(sx, 1, nd)
        dh = ca.mtimes(ca.jacobian(h, plant.x), Sx) + ca.mtimes(ca.jacobian(h, plant.p),
                                                                  ca.reshape(D, npar, nd))
        one = ca.Function("h_sens", [plant.x, plant.u, plant.p, Sz, D], [h, dh])
        self._map = one.map(n)
        self._values = ca.Function("h_sel", [plant.x, plant.u, plant.p], [h]).map(n)
        self.n, self.nd, self.nrows = n, nd, len(rows)

    def __call__(self, X, U, p, Sz, Dvec):
        n = self.n
        P = np.repeat(p[:, None], n, axis=1)
        Dm = np.repeat(Dvec[:, None], n, axis=1)
        y, dy = self._map(X, U, P, Sz, Dm)
        y = np.asarray(y)                       # (nrows, n)
        dy = np.asarray(dy).reshape(self.nrows, n, self.nd)  # columns: sample-major
        # stack output by output over time, like the measured vector
        return y.reshape(-1), dy.reshape(self.nrows * n, self.nd)

    def values(self, X, U, p):
        return np.asarray(self._values(X, U, np.repeat(p[:, None], self.n, axis=1)))


def _output_sensitivities(plant, rows, nd, n):
    cache = plant.__dict__.setdefault("_estimation_outputs", {})
    key = (tuple(rows), nd, n)
    if key not in cache:
        cache[key] = _OutputMap(plant, rows, nd, n)
    return cache[key]


# ------------------------------------------------------------------------ result
@dataclass
class EstimationResult:
    """Result of :func:`fit` (values SI unless a name says otherwise).

    Attributes
    ----------
    plant : plants.model.Plant
        The plant as given (nominal parameters).
    calibrated : plants.model.Plant
        The plant with the estimates (their provenance ``calibrated``).
    parameters : list of FreeParameter
    estimate, std_error, ci_low, ci_high : ndarray
    covariance, correlation : ndarray
    confidence : float
    noise : dict
        ``sigma`` of each output used as its weight (SI).
    residual_std : float
        ``s``, the standard deviation of the weighted residuals (about 1 when the model
        explains the data to within the noise).
    n_residuals, dof : int
    cost_before, cost_after : float
        ``sum r^2 / 2`` at the nominal values and at the estimates.
    condition : float
        Condition number of the scaled ``J^T J``.
    at_bounds : list of str
    nfev, njev : int
    message : str
    before, after : Comparison
        The comparison of the records with the nominal and the calibrated plant.
    records : list of Record
    initial_offsets : dict
        ``record -> {state: fitted initial value - measured rest value}`` (SI).
    """

    plant: object
    calibrated: object
    parameters: list
    estimate: np.ndarray
    std_error: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray
    covariance: np.ndarray
    correlation: np.ndarray
    confidence: float
    noise: dict
    residual_std: float
    n_residuals: int
    dof: int
    cost_before: float
    cost_after: float
    condition: float
    at_bounds: list
    nfev: int
    njev: int
    message: str
    before: Comparison
    after: Comparison
    records: list = field(default_factory=list)
    initial_offsets: dict = field(default_factory=dict)

    def estimates(self) -> dict[str, float]:
        """``name -> estimate`` (SI)."""
        return {fp.name: float(v) for fp, v in zip(self.parameters, self.estimate)}

    def parameter_rows(self) -> list[dict]:
        """One row per free parameter in its display unit."""
        rows = []
        for j, fp in enumerate(self.parameters):
            def disp(v, fp=fp):
                return from_si(float(v), fp.unit, fp.display_unit)

            rows.append({
                "name": fp.name, "unit": fp.display_unit, "nominal": disp(fp.nominal),
                "estimate": disp(self.estimate[j]),
                "std_error": self.std_error[j] * (disp(1.0) - disp(0.0)),
                "ci_low": disp(self.ci_low[j]), "ci_high": disp(self.ci_high[j]),
                "change_percent": 100 * (self.estimate[j] - fp.nominal) / fp.nominal
                if fp.nominal else None,
                "low": disp(fp.low), "high": disp(fp.high),
                "at_bound": fp.name in self.at_bounds,
            })
        return rows

    def correlation_rows(self) -> list[dict]:
        names = [fp.name for fp in self.parameters]
        return [{"name": a, **{b: float(self.correlation[i, j]) for j, b in enumerate(names)}}
                for i, a in enumerate(names)]

    def figures(self) -> list:
        """Overlays of the records with the nominal and the calibrated plant (see
        :func:`validation.compare.comparison_figures`)."""
        return self.before.figures(other=self.after)

    def toml_text(self) -> str:
        return calibrated_toml(self)

    def as_dict(self) -> dict:
        return {
            "plant": self.plant.name,
            "parameters": self.parameter_rows(),
            "correlation": self.correlation_rows(),
            "confidence": self.confidence,
            "residual_std": self.residual_std,
            "n_residuals": self.n_residuals,
            "dof": self.dof,
            "cost_before": self.cost_before,
            "cost_after": self.cost_after,
            "condition": self.condition,
            "at_bounds": list(self.at_bounds),
            "message": self.message,
            "before": self.before.summary(),
            "after": self.after.summary(),
        }


# --------------------------------------------------------------------------- fit
def fit(plant, records: Sequence[Record], free: Sequence, *,
        outputs: Sequence[str] | None = None, noise: Mapping[str, float] | None = None,
        mode: str = "fixed", fit_initial: bool = True, confidence: float = 0.95,
        max_nfev: int = 40, rtol: float = 1e-6, atol: float = 1e-8,
        chunk: int | None = REPLAY_CHUNK) -> EstimationResult:
    """Estimate ``free`` parameters of ``plant`` from ``records`` by least squares.

    Parameters
    ----------
    plant : plants.model.Plant
    records : sequence of Record
    free : sequence
        Free parameters and bounds, see :func:`free_parameters`.
    outputs : sequence of str, optional
        Measured outputs to fit (default: all the records measure).
    noise : mapping, optional
        ``output -> measurement standard deviation`` (SI); default estimated from the
        records (:func:`validation.data.noise_std`, pooled).
    mode : {"fixed", "free"}
        Initial condition, see :func:`validation.compare.initial_condition`.
    fit_initial : bool
        Estimate, with the parameters, each record's initial value of the held states it
        measures (the piston's rest position), as a nuisance parameter bounded to
        +-:data:`INITIAL_BOUND` noise standard deviations about the measured rest value.
    confidence : float
        Level of the confidence intervals.
    max_nfev : int
        Most residual evaluations of the optimizer.
    rtol, atol : float
        CVODES tolerances (as :meth:`plants.model.Plant.simulate`).
    chunk : int or None
        A record of more samples is integrated (residuals, sensitivities, the
        comparisons) in chunks of this many intervals, each from the last state of the
        one before (:data:`validation.compare.REPLAY_CHUNK`); None or 0: in one run.

    Returns
    -------
    EstimationResult

    Raises
    ------
    ParameterError
        Bad free-parameter list.
    DataError
        No records, or an output no record measures.
    TrimError, SimulationError
        At the first sample of a record, or during the fit (with the parameter values).
    """
    records = _records(records)
    if not records:
        raise DataError("fit: no records given")
    options = check_fit_options(confidence=confidence, max_nfev=max_nfev, rtol=rtol,
                                atol=atol, mode=mode, fit_initial=fit_initial)
    confidence, max_nfev, rtol, atol = (options[k] for k in ("confidence", "max_nfev",
                                                             "rtol", "atol"))
    if outputs is not None:
        outputs = name_list("fit: outputs", outputs)
    if noise is not None and not isinstance(noise, Mapping):
        raise ArgumentTypeError(f"fit: noise must be a mapping output -> standard deviation "
                                f"(SI), not {type(noise).__name__}")
    fps = free_parameters(plant, free)
    measured = measured_outputs(records, outputs)
    sigma = _noise(records, measured, noise)
    models = [_RecordModel(plant, r, fps, measured, sigma, mode, rtol, atol, fit_initial,
                           chunk) for r in records]
    m = sum(rm.n_residuals for rm in models)
    n = len(fps)
    offsets = np.cumsum([0] + [rm.n_local for rm in models])
    n_local = int(offsets[-1])
    if m <= n + n_local:
        raise DataError(f"fit: {m} residuals for {n + n_local} unknowns; give more samples")
    lo = np.concatenate([[fp.low / fp.scale for fp in fps], np.full(n_local, -INITIAL_BOUND)])
    hi = np.concatenate([[fp.high / fp.scale for fp in fps], np.full(n_local, INITIAL_BOUND)])
    theta0 = np.concatenate([[fp.nominal / fp.scale for fp in fps], np.zeros(n_local)])

    def describe(vec):
        return ", ".join(f"{fp.name}={format_value(v * fp.scale)} {fp.unit}"
                         for fp, v in zip(fps, vec[:n]))

    cache: dict = {}
    # evaluations kept for the optimizer's repeated points: up to 9, fewer when one
    # (residuals and Jacobian) is large, so that a long record's cache stays under 64 MB
    cache_size = max(0, min(8, int(64e6 // (8.0 * m * (n + n_local + 1))) - 1))

    def evaluate_loud(vec, jac: bool):
        key = vec.tobytes()
        hit = cache.get(key)
        if hit is not None and (hit[1] is not None or not jac):
            return hit
        th = vec[:n]
        try:
            if jac:
                J = np.zeros((m, n + n_local))
                parts, row = [], 0
                for k, rm in enumerate(models):
                    rk, jt, jl = rm.evaluate(th, vec[n + offsets[k]:n + offsets[k + 1]], True)
                    J[row:row + rk.size, :n] = jt
                    J[row:row + rk.size, n + offsets[k]:n + offsets[k + 1]] = jl
                    parts.append(rk)
                    row += rk.size
                out = (np.concatenate(parts), J)
            else:
                out = (np.concatenate([
                    rm.evaluate(th, vec[n + offsets[k]:n + offsets[k + 1]], False)[0]
                    for k, rm in enumerate(models)]), None)
        except RuntimeError as exc:
            reason = str(exc).strip().splitlines()[-1][:160]
            raise SimulationError(f"fit: the model cannot be evaluated at {describe(vec)} "
                                  f"({reason}); narrow the bounds") from None
        if not np.all(np.isfinite(out[0])):
            raise SimulationError(f"fit: non-finite residuals at {describe(vec)}; narrow "
                                  f"the bounds")
        if len(cache) > cache_size:
            cache.clear()
        cache[key] = out
        return out

    def evaluate(vec, jac: bool):
        with quiet_native_output():  # CVODES and rootfinder warnings stay off stderr
            return evaluate_loud(vec, jac)

    r0 = evaluate(theta0, False)[0]
    # two passes: a robust loss first, so that the few samples where a fast transient
    # (a seat impact) is still misplaced in time do not dictate the early steps; then
    # plain least squares from there, whose optimum and Jacobian give the covariance
    start = theta0
    nfev = njev = 0
    for loss, tol, budget in (("soft_l1", 1e-3, max_nfev // 2), ("linear", 1e-6, max_nfev)):
        sol = optimize.least_squares(lambda v: evaluate(v, False)[0],
                                     start, jac=lambda v: evaluate(v, True)[1],
                                     bounds=(lo, hi), method="trf", x_scale="jac",
                                     loss=loss, f_scale=ROBUST_SCALE, xtol=tol, ftol=tol,
                                     gtol=tol, max_nfev=max(budget, 2))
        start = sol.x
        nfev += int(sol.nfev)
        njev += int(sol.njev or 0)
    vec = sol.x
    r, J = evaluate(vec, True)
    _refuse_unidentified(fps, theta0, vec, J, nfev)
    dof = m - n - n_local
    s2 = float(r @ r) / dof
    jtj = J.T @ J
    cond = float(np.linalg.cond(jtj[:n, :n])) if np.all(np.isfinite(jtj)) else math.inf
    # marginal covariance of the parameters: the nuisance offsets are integrated out
    cov_theta = (s2 * np.linalg.pinv(jtj))[:n, :n]
    theta = vec[:n]
    scales = np.array([fp.scale for fp in fps])
    cov = cov_theta * np.outer(scales, scales)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    corr = np.where(np.isfinite(corr), corr, 0.0)
    np.fill_diagonal(corr, 1.0)
    tq = float(stats.t.ppf(0.5 + confidence / 2, dof))
    estimate = theta * scales
    at_bounds = [fp.name for fp, v, a, b in zip(fps, theta, lo, hi)
                 if v <= a + 1e-6 * (b - a) or v >= b - 1e-6 * (b - a)]
    message = sol.message
    if cond > 1e12:
        message += ("; J^T J is nearly singular: the data do not separate these parameters "
                    "(see the correlation matrix)")
    initial = {}
    for k, rm in enumerate(models):
        for j, name in enumerate(rm.initial_names):
            initial.setdefault(rm.record.name, {})[name] = float(
                vec[n + offsets[k] + j] * sigma[name])
    source = _source_note(records)
    overrides = {}
    for j, fp in enumerate(fps):
        half = tq * se[j]
        overrides[fp.name] = {
            "value": float(estimate[j]), "provenance": "calibrated",
            "source": f"{source}; {100 * confidence:g} % CI +-{_quantity(half, fp)}; "
                      f"was {_quantity(fp.nominal, fp)}"}
    try:
        calibrated = plant.with_params(overrides)
    except ParameterError as exc:
        raise ParameterError(f"fit: the estimates are not admissible: {exc}") from None
    before = compare(plant, records, measured, mode=mode, label="nominal", chunk=chunk)
    try:
        after = compare(calibrated, records, measured, mode=mode, label="calibrated",
                        chunk=chunk)
    except (TrimError, SimulationError) as exc:
        raise SimulationError(f"fit: the calibrated plant fails on the records: {exc}") \
            from None
    return EstimationResult(
        plant=plant, calibrated=calibrated, parameters=fps, estimate=estimate, std_error=se,
        ci_low=estimate - tq * se, ci_high=estimate + tq * se, covariance=cov,
        correlation=corr, confidence=confidence, noise=dict(sigma),
        residual_std=math.sqrt(s2), n_residuals=m, dof=dof,
        cost_before=0.5 * float(r0 @ r0), cost_after=0.5 * float(r @ r), condition=cond,
        at_bounds=at_bounds, nfev=nfev, njev=njev, message=message,
        before=before, after=after, records=list(records), initial_offsets=initial)


def check_fit_options(*, confidence=0.95, max_nfev=40, rtol=1e-6, atol=1e-8, mode="fixed",
                      fit_initial=True) -> dict:
    """The options of :func:`fit`, checked before any record is simulated: a confidence
    level in (0, 1), an evaluation budget in [:data:`MIN_EVALUATIONS`,
    :data:`MAX_EVALUATIONS`] (0 would estimate nothing), positive tolerances."""
    level = finite_number("fit: confidence", confidence)
    if not 0 < level < 1:
        raise DataError(f"fit: confidence {level:g} must lie in (0, 1), e.g. 0.95")
    budget = positive_integer("fit: max evaluations", max_nfev, minimum=0)
    if budget < MIN_EVALUATIONS:
        raise EstimationError(f"fit: max evaluations = {budget}: nothing would be estimated "
                              f"(the optimizer needs at least {MIN_EVALUATIONS} evaluations "
                              f"to take a step); no calibrated file is written")
    if budget > MAX_EVALUATIONS:
        raise DataError(f"fit: max evaluations = {budget} exceeds the limit "
                        f"{MAX_EVALUATIONS}")
    return {"confidence": level, "max_nfev": budget,
            "rtol": positive_number("fit: rtol", rtol, upper=1.0),
            "atol": positive_number("fit: atol", atol, upper=1.0),
            "mode": choice("fit: initial-condition mode", mode, ("fixed", "free")),
            "fit_initial": flag("fit: fit_initial", fit_initial)}


def _records(records) -> list:
    """A sequence of :class:`Record` (one record is a list of one)."""
    if isinstance(records, Record):
        return [records]
    if isinstance(records, (str, bytes, Mapping)) or not isinstance(records, Sequence):
        raise ArgumentTypeError(f"fit: records must be a list of validation.data.Record "
                                f"(read them with read_records, or call fit_data with file "
                                f"names), not {type(records).__name__}")
    for r in records:
        if not isinstance(r, Record):
            raise ArgumentTypeError(f"fit: records must be Record objects, got "
                                    f"{type(r).__name__} (fit_data takes file names)")
    return list(records)


def _refuse_unidentified(fps, theta0, vec, J, nfev) -> None:
    """EstimationError when the fit did not estimate: the optimizer never moved from the
    nominal values, a parameter has zero sensitivity on every measured sample, or the
    column-normalized Fisher information is singular (the records do not separate the
    parameters); the message names the parameters."""
    n = len(fps)
    names = [fp.name for fp in fps]
    Jp = np.asarray(J, dtype=float)[:, :n]
    norms = np.sqrt(np.sum(Jp ** 2, axis=0))
    big = float(np.max(norms)) if norms.size else 0.0
    # J is in noise standard deviations per unit relative change of a parameter: a
    # column below SENSITIVITY_FLOOR (or a vanishing fraction of the largest) means that
    # doubling the parameter would not move the fit by a measurable amount
    flat = [names[j] for j in range(n)
            if not (norms[j] > SENSITIVITY_FLOOR and norms[j] > 1e-12 * big)]
    if flat:
        raise EstimationError(f"fit: {', '.join(flat)} cannot be estimated from these "
                              f"records: the measured outputs do not depend on "
                              f"{'it' if len(flat) == 1 else 'them'} (sensitivity 0); "
                              f"measure an output it acts on, or do not free it; nothing "
                              f"is written")
    if n > 1:
        Jn = Jp / norms[None, :]
        sv = np.linalg.svd(Jn, compute_uv=False)
        cond = float((sv[0] / sv[-1]) ** 2) if sv[-1] > 0 else math.inf
        if cond > IDENTIFIABLE_CONDITION:
            _, _, vt = np.linalg.svd(Jn)
            w = np.abs(vt[-1])
            involved = [names[j] for j in range(n) if w[j] >= 0.1 * np.max(w)]
            raise EstimationError(f"fit: the records do not separate {', '.join(involved)} "
                                  f"(their Fisher information is singular, condition "
                                  f"{cond:.3g}); free fewer of them or add records that "
                                  f"excite them differently; nothing is written")
    if np.all(np.abs(vec[:n] - theta0[:n]) <= 1e-9 * np.maximum(1.0, np.abs(theta0[:n]))):
        raise EstimationError(f"fit: the optimizer did not move from the nominal values in "
                              f"{nfev} evaluations, so nothing was estimated; nothing is "
                              f"written")


def _quantity(value: float, fp: FreeParameter) -> str:
    text = format_value(from_si(value, fp.unit, fp.display_unit), 4)
    return f"{text} {fp.display_unit}" if fp.display_unit else text




def _noise(records, outputs, given) -> dict[str, float]:
    sigma = {}
    for name in outputs:
        if given and name in given:
            v = float(given[name])
            if not v > 0:
                raise DataError(f"noise of {name!r} must be > 0")
            sigma[name] = v
            continue
        series = [r.outputs[name] for r in records if name in r.outputs]
        estimates = [noise_std(y) for y in series]
        span = max(float(np.max(y) - np.min(y)) for y in series)
        pooled = float(np.sqrt(np.mean(np.square(estimates))))
        if not (pooled > 0 or span > 0):
            # a weight of 1/0: every residual of this output would overflow the fit
            raise EstimationError(
                f"output {name!r} is constant in every record, so its noise cannot be "
                f"estimated from the data; give it (--noise {name}=STD) or leave the "
                f"output out")
        sigma[name] = max(pooled, 1e-6 * span)
    return sigma


def _source_note(records) -> str:
    names = [r.name for r in records]
    shown = ", ".join(names[:4]) + (f" and {len(names) - 4} more" if len(names) > 4 else "")
    return f"turboctl fit to {len(names)} record(s): {shown}"


# ------------------------------------------------------------------------- output
def calibrated_toml(result: EstimationResult) -> str:
    """A complete parameter file of the calibrated plant, which ``plants.load(name,
    path)`` accepts: every parameter in its display unit with its provenance and source;
    the estimated ones with provenance ``calibrated``, their confidence interval and the
    value they replace."""
    plant = result.calibrated
    lines = [f"# {plant.name}: parameters calibrated by turboctl fit on "
             f"{len(result.records)} record(s)",
             "# estimates and " f"{100 * result.confidence:g} % confidence intervals:"]
    for row in result.parameter_rows():
        lines.append(f"#   {row['name']} = {format_value(row['estimate'])} {row['unit']} "
                     f"[{format_value(row['ci_low'])}, {format_value(row['ci_high'])}]"
                     f" (nominal {format_value(row['nominal'])})")
    lines += ["", "[meta]", f'plant = "{plant.name}"',
              f'description = "{_escape(plant.description)} (calibrated)"', ""]
    rows = plant.params.table()
    if hasattr(plant.params, "parts"):
        current = None
        for row in rows:
            part, _, name = row["name"].partition(".")
            if part != current:
                lines += ["", f"[{part}]"]
                current = part
            lines.append(_toml_row(name, row))
    else:
        lines.append("[parameters]")
        for row in rows:
            lines.append(_toml_row(row["name"], row))
    return "\n".join(lines) + "\n"


def _toml_row(name: str, row: dict) -> str:
    value = row["value"]
    unit = row["unit"]
    text = f'"{value!r} {unit}"' if unit else repr(float(value))
    prov = row["provenance"]
    src = _escape(row["source"] or "")
    return f'{name} = {{ value = {text}, provenance = "{prov}", source = "{src}" }}'


def _escape(text: str) -> str:
    return text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", " ")


def write_calibrated(path, result: EstimationResult):
    """Write :func:`calibrated_toml` to ``path`` atomically."""
    return atomic_write_text(path, calibrated_toml(result))


def fit_data(plant, sources: Sequence, free: Sequence, *, ignore: Sequence[str] = (),
             **kw) -> EstimationResult:
    """Read measured records (files or DataFrames) and :func:`fit` ``free`` parameters of
    ``plant`` to them: the entry point of ``turboctl fit`` and of the report. Keywords as
    :func:`fit`."""
    check_fit_options(**{k: kw[k] for k in ("confidence", "max_nfev", "rtol", "atol", "mode",
                                            "fit_initial") if k in kw})
    if isinstance(sources, (str, bytes)) or not isinstance(sources, Sequence):
        sources = [sources]
    records = read_records(list(sources), plant, ignore=ignore)
    return fit(plant, records, free, **kw)
