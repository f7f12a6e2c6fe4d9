"""Trim: solve an :class:`~linearize.spec.OperatingPointSpec` on the plant's exact graph.

Unknowns are scaled by their signals' scales (``z = v / scale``) and each equation by the
scale of its state (``(f_i - d_i) / scale_i``, a rate in 1/s) or output, so that a
pressure of 1e7 Pa and a displacement of 1e-4 m weigh alike. Square problems go to
Newton (CasADi ``rootfinder``, exact Jacobian); if Newton fails or leaves the bounds, a
continuation from the start point to the targets (:func:`_homotopy`), then a
bounded trust-region least squares (scipy ``least_squares`` with the exact Jacobian)
restarts from the guess. Non-square problems are rejected up front unless asked for
(``allow_nonsquare=True``: over-determined -> bounded least squares, under-determined ->
IPOPT, closest to the guess). The compiled residual, Jacobian and solvers are cached per
(plant, problem structure), so a sweep over a grid pays for them once.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping

import casadi as ca
import numpy as np

from plants.errors import ArgumentTypeError, SignalError, SteadyStateError
from plants.quiet import quiet_native_output

from .arguments import choice, flag, name_list, name_mapping, positive_number
from .degenerate import known_causes, null_directions
from .errors import DegeneratePointError, TrimError
from .functions import jacobians_at, plant_functions
from .operating_point import OperatingPoint
from .spec import OperatingPointSpec, Structure, check_keywords

__all__ = [
    "trim",
    "solve_spec",
    "nominal_operating_point",
    "operating_point_at",
    "balancing_inputs",
    "hold_stroke",
    "deliver_flow",
    "output_power",
    "ground_idle",
    "match_outputs",
]

#: Largest scaled residual (inf-norm) accepted as a solution.
DEFAULT_TOLERANCE = 1e-7

#: Trim methods.
METHODS = ("auto", "newton", "least_squares", "ipopt")

class _Problem:
    """Compiled residual ``r(z, q)`` of one structure; ``q = [x, u, targets, p]``."""

    def __init__(self, plant, s: Structure):
        self.structure = s
        nx, nu = plant.nstates, plant.ninputs
        sx, su, sy = plant.state_scales(), plant.input_scales(), plant.output_scales()
        self.free_scale = np.concatenate([sx[list(s.free_states)], su[list(s.free_inputs)]])
        nz, ne = s.n_unknowns, s.n_equations
        z = ca.SX.sym("z", nz)
        q = ca.SX.sym("q", nx + nu + ne + plant.p.numel())
        x, u = s.compose(z, q[:nx], q[nx:nx + nu], sx, su)
        targets = q[nx + nu:nx + nu + ne]
        p = q[nx + nu + ne:]
        f = plant.f_function(x, u, p)
        rows = []
        for j, i in enumerate(s.state_equations):
            rows.append((f[i] - targets[j]) / sx[i])
        if s.output_equations:
            h = plant.h_function(x, u, p)
            for j, i in enumerate(s.output_equations):
                rows.append((h[i] - targets[len(s.state_equations) + j]) / sy[i])
        r = ca.vertcat(*rows) if rows else ca.SX(0, 1)
        self.equation_names = ([f"d({plant.state_names[i]})/dt" for i in s.state_equations]
                               + [f"output {plant.output_names[i]}"
                                  for i in s.output_equations])
        self.variable_names = ([plant.state_names[i] for i in s.free_states]
                               + [plant.input_names[i] for i in s.free_inputs])
        jac = ca.jacobian(r, z)
        self.residual = ca.Function("r", [z, q], [r])
        self.residual_jacobian = ca.Function("rj", [z, q], [r, jac])
        self._z, self._q, self._r = z, q, r
        self._newton = None
        self._newton_error = None
        self.last_jacobian = None
        self._ipopt = None

    def newton(self):
        if self._newton is None and self._newton_error is None:
            try:
                self._newton = ca.rootfinder(
                    "trim", "newton", {"x": self._z, "p": self._q, "g": self._r},
                    {"abstol": 1e-12, "abstolStep": 1e-14, "max_iter": 60,
                     "error_on_fail": False, "print_iteration": False,
                     "show_eval_warnings": False})
            except RuntimeError as exc:
                self._newton_error = str(exc).strip().splitlines()[-1]
        return self._newton

    def ipopt(self):
        if self._ipopt is None:
            z0 = ca.SX.sym("z0", self._z.numel())
            nlp = {"x": self._z, "p": ca.vertcat(self._q, z0),
                   "f": 0.5 * ca.sumsqr(self._z - z0), "g": self._r}
            self._ipopt = ca.nlpsol("trim_ipopt", "ipopt", nlp,
                                    {"print_time": False, "ipopt.print_level": 0,
                                     "ipopt.sb": "yes", "ipopt.tol": 1e-12,
                                     "ipopt.constr_viol_tol": 1e-10})
        return self._ipopt


def _problem(plant, s: Structure) -> _Problem:
    cache = plant_functions(plant)
    prob = cache.get(s)
    if prob is None:
        prob = cache[s] = _Problem(plant, s)
    return prob


def _base_state(plant) -> np.ndarray:
    try:
        return plant.nominal_state()
    except SteadyStateError:
        return np.array([s.nominal for s in plant.states], dtype=float)


def trim(plant, fix: Mapping | None = None, free: Iterable[str] | None = None,
         bounds: Mapping | None = None, derivatives: Mapping | None = None,
         guess: Mapping | None = None, spec: OperatingPointSpec | None = None, *,
         hold: bool = False, method: str = "auto", allow_nonsquare: bool = False,
         tolerance: float = DEFAULT_TOLERANCE, initial=None) -> OperatingPoint:
    """Find an operating point of ``plant``.

    Default: every state free and steady, every input fixed at nominal.

    Parameters
    ----------
    plant : plants.model.Plant
    fix : mapping, optional
        ``name -> value`` (SI) of states and inputs to hold at a value, and of outputs to
        constrain (each adds an equation).
    free : iterable of str, optional
        Inputs to solve for (states are free unless fixed).
    bounds : mapping, optional
        ``name -> (low, high)`` on free states and inputs (``None`` = unbounded side);
        default: the signals' declared ranges.
    derivatives : mapping, optional
        ``state -> dx/dt`` (default 0, steady); ``None`` drops the state's equation.
    guess : mapping, optional
        ``name -> value`` initial guesses of free variables.
    spec : OperatingPointSpec, optional
        A prepared specification; the keyword arguments are applied on a copy of it.
    hold : bool
        Hold ``plant.held_states`` and drop their equations (static characteristics).
    method : {"auto", "newton", "least_squares", "ipopt"}
    allow_nonsquare : bool
        Accept over-determined (least squares) and under-determined (IPOPT, closest to
        the guess) specifications instead of rejecting them.
    tolerance : float
        Largest accepted scaled residual (equations divided by their signal scales).
    initial : OperatingPoint or (x, u), optional
        Start from this point (e.g. the previous point of a sweep); ``guess`` still wins.

    Returns
    -------
    OperatingPoint

    Raises
    ------
    TrimError
        Non-square specification (with the counts and the signals), a contradictory one
        (a signal both fixed and free, a free name that is not an input...), no solution
        (the message names the equations with the largest residuals and the variables at
        their bounds), or a degenerate solution (not unique: the trim Jacobian is
        singular there, e.g. an EHSA without supply pressure, with the cause).
    SignalError
        Unknown names, NaN values, an ``initial`` of the wrong shape, a tolerance that
        is not a positive number.
    ArgumentTypeError
        An argument of the wrong type (``fix`` not a mapping...).
    """
    if spec is None:
        spec = OperatingPointSpec.from_keywords(plant, fix, free, bounds, derivatives, guess,
                                                hold=hold)
    else:
        if spec.plant is not plant:
            raise TrimError(f"the specification is for plant {spec.plant.name!r}, "
                            f"not {plant.name!r}")
        if not isinstance(spec, OperatingPointSpec):
            raise ArgumentTypeError(f"spec: expected an OperatingPointSpec, got "
                                    f"{type(spec).__name__}")
        spec = spec.copy()
        fix, free, bounds, derivatives, guess = check_keywords(fix, free, bounds,
                                                               derivatives, guess)
        extra = OperatingPointSpec.from_keywords(plant, fix, free, bounds, derivatives, guess,
                                                 hold=hold, check=False)
        _merge(spec, extra, fix, free, bounds, derivatives, guess, hold)
    return solve_spec(spec, method=method, allow_nonsquare=allow_nonsquare,
                      tolerance=tolerance, initial=initial)


def _merge(spec, extra, fix, free, bounds, derivatives, guess, hold):
    for name in free:
        spec.set_free(name)
    for name, value in fix.items():
        spec.set_known(name, value)
    for name in derivatives:
        spec.derivatives[name] = extra.derivatives[name]
    spec.bounds.update(extra.bounds)
    spec.guess.update(extra.guess)
    if hold:
        for name, value in spec.plant.held_states.items():
            spec.state_known.setdefault(name, float(value))
            spec.derivatives[name] = None


def solve_spec(spec: OperatingPointSpec, *, method: str = "auto",
               allow_nonsquare: bool = False, tolerance: float = DEFAULT_TOLERANCE,
               initial=None) -> OperatingPoint:
    """Solve a prepared :class:`OperatingPointSpec` (see :func:`trim`)."""
    with quiet_native_output():  # the nominal-state rootfinder, Newton, IPOPT, scipy
        return _solve_spec(spec, method=method, allow_nonsquare=allow_nonsquare,
                           tolerance=tolerance, initial=initial)


def _solve_spec(spec, *, method, allow_nonsquare, tolerance, initial) -> OperatingPoint:
    if not isinstance(spec, OperatingPointSpec):
        raise ArgumentTypeError(f"spec: expected an OperatingPointSpec, got "
                                f"{type(spec).__name__}")
    plant = spec.plant
    method = choice("trim method", method, METHODS)
    allow_nonsquare = flag("allow_nonsquare", allow_nonsquare)
    tolerance = positive_number("tolerance", tolerance, upper=1.0)
    s = spec.structure() if allow_nonsquare else spec.check_square()
    if initial is not None:
        x_init, u_init = initial_point(plant, initial)
        base = x_init
    else:
        base, u_init = _base_state(plant), None
    x, u, targets, bnds = spec.values(base)
    if u_init is not None:
        for i in s.free_inputs:
            if plant.input_names[i] not in spec.guess:
                u[i] = u_init[i]
    prob = _problem(plant, s)
    pvec = plant.parameter_vector
    q = np.concatenate([x, u, targets, pvec])
    scale = prob.free_scale
    lo, hi = bnds[:, 0] / scale, bnds[:, 1] / scale
    z0 = np.concatenate([x[list(s.free_states)], u[list(s.free_inputs)]]) / scale

    def start():
        """The start point solves the problem posed at its own values: the origin of the
        continuation (computed only if Newton fails)."""
        x_start = np.array(base, dtype=float)
        u_start = plant.nominal_inputs() if u_init is None else np.array(u_init, dtype=float)
        f_start, h_start = plant.rhs(x_start, u_start), plant.output(x_start, u_start)
        t_start = np.concatenate([f_start[list(s.state_equations)],
                                  h_start[list(s.output_equations)]])
        return (np.concatenate([x_start, u_start, t_start, pvec]),
                np.concatenate([x_start[list(s.free_states)], u_start[list(s.free_inputs)]])
                / scale)

    if s.n_unknowns == 0:
        z, iters, used, res = z0, 0, "given", None
    else:
        z, iters, used, res = _solve(prob, z0, q, lo, hi, s, method, tolerance, start)
    if res is None:
        res = np.asarray(prob.residual(z, q)).ravel()
    norm = float(np.max(np.abs(res))) if res.size else 0.0
    at_bounds = _at_bounds(prob, z, lo, hi)
    if not (np.all(np.isfinite(z)) and norm <= tolerance):
        loose = [n for n in plant.held_states
                 if n not in spec.state_known and spec.derivatives.get(n) is not None]
        hint = (f"; {', '.join(loose)} integrates (a held state of this plant): fix it and "
                f"free an input, or hold it (hold=True / --hold)" if loose else "")
        causes = known_causes(plant, _solution(z, x, u, s, scale)[1])
        if causes:
            hint += f"; likely cause: {'; '.join(causes)}"
        _fail(plant, prob, z, res, at_bounds, used, hint)
    x, u = _solution(z, x, u, s, scale)
    if s.n_unknowns and s.n_unknowns == s.n_equations:
        _refuse_degenerate(plant, prob, z, q, u)
    return OperatingPoint.from_plant(plant, x, u, norm, iters, used, at_bounds)


def _solution(z, x, u, s: Structure, scale):
    """The state and input vectors with the free ones taken from ``z`` (copies)."""
    x, u = np.array(x, dtype=float), np.array(u, dtype=float)
    for k, i in enumerate(s.free_states):
        x[i] = z[k] * scale[k]
    for k, i in enumerate(s.free_inputs):
        u[i] = z[len(s.free_states) + k] * scale[len(s.free_states) + k]
    return x, u


def _refuse_degenerate(plant, prob: _Problem, z, q, u) -> None:
    """A converged square trim whose scaled Jacobian is singular has no unique solution
    (see :mod:`linearize.degenerate`): refuse it with the cause, instead of returning an
    arbitrary point with a zero gain."""
    cached = prob.last_jacobian
    if cached is not None and cached[0] == z.tobytes() and cached[1] == q.tobytes():
        jac = cached[2]
    else:
        jac = np.asarray(prob.residual_jacobian(z, q)[1])
    loose = null_directions(jac, prob.variable_names)
    if loose is None:
        return
    causes = known_causes(plant, u)
    cause = "; ".join(causes) if causes else "an input has lost its effect here"
    raise DegeneratePointError(
        f"plant {plant.name!r}: degenerate operating point: {cause}; the trim equations do "
        f"not determine {', '.join(loose)} (the Jacobian is singular), so any value would do")


def initial_point(plant, initial) -> tuple[np.ndarray, np.ndarray]:
    """``initial`` (an OperatingPoint of ``plant`` or an ``(x, u)`` pair) as two finite
    vectors of the plant's lengths, or a turboctl error naming what is expected."""
    if isinstance(initial, OperatingPoint):
        if initial.plant != plant.name:
            raise SignalError(f"initial: an operating point of plant {initial.plant!r}, "
                              f"not {plant.name!r}")
        pair = (initial.states, initial.inputs)
    elif hasattr(initial, "states") and hasattr(initial, "inputs"):
        pair = (initial.states, initial.inputs)
    else:
        try:
            pair = tuple(initial)
        except TypeError:
            pair = ()
        if len(pair) != 2:
            raise ArgumentTypeError(f"initial: expected an OperatingPoint or a pair (x, u) of "
                                    f"{plant.nstates} states and {plant.ninputs} inputs, got "
                                    f"{type(initial).__name__}")
    out = []
    for what, value, n, names in (("states", pair[0], plant.nstates, plant.state_names),
                                  ("inputs", pair[1], plant.ninputs, plant.input_names)):
        try:
            v = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise SignalError(f"initial {what}: not numbers ({type(value).__name__})") \
                from None
        if v.ndim > 1 and v.size == n:
            v = v.ravel()
        if v.shape != (n,):
            raise SignalError(f"initial {what}: expected {n} values (plant {plant.name!r}: "
                              f"{', '.join(names)}), got shape {v.shape}")
        if not np.all(np.isfinite(v)):
            bad = names[int(np.flatnonzero(~np.isfinite(v))[0])]
            raise SignalError(f"initial {what}: {bad} is not finite")
        out.append(v)
    return out[0], out[1]


def _inside(z, lo, hi) -> bool:
    span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    return bool(np.all(z >= lo - 1e-9 * span) and np.all(z <= hi + 1e-9 * span))


def _newton(prob: _Problem, z0, q, lo, hi, tol):
    """One Newton solve: (z, iterations, converged inside the bounds, residual)."""
    solver = prob.newton()
    z = np.asarray(solver(z0, q)).ravel()
    iters = int(solver.stats().get("iter_count", 0))
    ok, r = False, None
    if np.all(np.isfinite(z)):
        r, jac = (np.asarray(v) for v in prob.residual_jacobian(z, q))
        r = r.ravel()
        prob.last_jacobian = (z.tobytes(), q.tobytes(), jac)  # for the degenerate test
        ok = bool(np.max(np.abs(r)) <= tol and _inside(z, lo, hi))
    return z, iters, ok, r


def _corrector(prob: _Problem, z, q, lo, hi, tol, max_iter: int = 30):
    """Damped Newton on ``r(z, q) = 0`` from ``z``, inside the bounds: each step solves
    with the exact Jacobian, is projected onto the bounds and halved until the residual's
    2-norm falls (Armijo). Returns ``(z, iterations, converged, residual)``."""
    r = np.asarray(prob.residual(z, q)).ravel()
    for k in range(max_iter):
        if not np.all(np.isfinite(r)):
            return z, k, False, r
        if np.max(np.abs(r)) <= tol:
            return z, k, True, r
        jac = np.asarray(prob.residual_jacobian(z, q)[1])
        try:
            dz = -np.linalg.solve(jac, r)
        except np.linalg.LinAlgError:
            dz = -np.linalg.lstsq(jac, r, rcond=None)[0]
        norm, t = float(np.linalg.norm(r)), 1.0
        while t >= 1.0 / 1024:
            zn = np.clip(z + t * dz, lo, hi)
            rn = np.asarray(prob.residual(zn, q)).ravel()
            if np.all(np.isfinite(rn)) and np.linalg.norm(rn) < (1.0 - 1e-4 * t) * norm:
                break
            t *= 0.5
        else:
            return z, k + 1, False, r
        z, r = zn, rn
    return z, max_iter, bool(np.max(np.abs(r)) <= tol), r


def _homotopy(prob: _Problem, start, q, lo, hi, tol, max_solves: int = 400,
              first_step: float = 0.1, min_step: float = 1e-5):
    """Continuation from the start point (which solves the problem posed at its own
    values, lambda = 0) to the requested values (lambda = 1), the parameter vector (the
    fixed values, the targets, the inputs not solved for) moving linearly.

    Each step predicts from the last two solutions (secant) and corrects with
    :func:`_corrector`; a failed step is halved (down to ``min_step``), a step that
    converged quickly is lengthened by half. Returns ``(z, total iterations, residual)``
    or ``None``."""
    q0, z = start()
    if not _inside(z, lo, hi):
        return None
    z_prev, lam_prev = None, 0.0
    lam, step, total, solves, r = 0.0, first_step, 0, 0, None
    while lam < 1.0 and solves < max_solves:
        target = min(1.0, lam + step)
        guess = z
        if z_prev is not None and lam > lam_prev:
            guess = np.clip(z + (z - z_prev) * (target - lam) / (lam - lam_prev), lo, hi)
        zn, iters, ok, rn = _corrector(prob, guess, q0 + target * (q - q0), lo, hi, tol)
        solves += 1
        total += iters
        if ok:
            z_prev, lam_prev = z, lam
            lam, z, r = target, zn, rn
            step = min(1.5 * step if iters <= 6 else step, 1.0)
        else:
            step *= 0.5
            if step < min_step:
                return None
    if lam < 1.0:
        return None
    z, r = _polish(prob, z, q, lo, hi, r)
    return z, total, r


def _polish(prob: _Problem, z, q, lo, hi, r, steps: int = 3):
    """A converged point refined by up to ``steps`` full Newton steps, each kept only if
    it at least halves the residual: the continuation's corrector stops at the tolerance,
    the last digits come cheap."""
    for _ in range(steps):
        jac = np.asarray(prob.residual_jacobian(z, q)[1])
        try:
            dz = -np.linalg.solve(jac, r)
        except np.linalg.LinAlgError:
            break
        zn = np.clip(z + dz, lo, hi)
        rn = np.asarray(prob.residual(zn, q)).ravel()
        if not (np.all(np.isfinite(rn)) and np.max(np.abs(rn)) <= 0.5 * np.max(np.abs(r))):
            break
        z, r = zn, rn
    return z, r


def _solve(prob: _Problem, z0, q, lo, hi, s: Structure, method, tol, start=None):
    square = s.n_unknowns == s.n_equations
    z0 = np.clip(z0, lo, hi)
    if method == "ipopt" or (method == "auto" and s.n_unknowns > s.n_equations):
        return (*_ipopt(prob, z0, q, lo, hi), None)
    if square and method in ("auto", "newton"):
        if prob.newton() is None:
            if method == "newton":
                raise TrimError(f"Newton cannot be set up for this specification: "
                                f"{prob._newton_error}")
        else:
            z, iters, ok, r = _newton(prob, z0, q, lo, hi, tol)
            if ok:
                return z, iters, "newton", r
            found = _homotopy(prob, start, q, lo, hi, tol) if start is not None else None
            if found is not None:
                return found[0], iters + found[1], "newton (continuation)", found[2]
            if method == "newton":
                return (z if np.all(np.isfinite(z)) else z0), iters, "newton", None
    return (*_least_squares(prob, z0, q, lo, hi), None)


def _least_squares(prob: _Problem, z0, q, lo, hi):
    # scipy.optimize costs about 0.3 s to import: only a trim that needs it pays
    from scipy.optimize import least_squares

    rj = prob.residual_jacobian

    def fun(z):
        return np.asarray(prob.residual(z, q)).ravel()

    def jac(z):
        return np.asarray(rj(z, q)[1])

    sol = least_squares(fun, z0, jac=jac, bounds=(lo, hi), method="trf", x_scale="jac",
                        xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=400)
    z = sol.x
    # polish with Newton steps if the problem is square and the solution is interior
    return z, int(sol.nfev), "least_squares"


def _ipopt(prob: _Problem, z0, q, lo, hi):
    solver = prob.ipopt()
    sol = solver(x0=z0, p=np.concatenate([q, z0]), lbx=lo, ubx=hi, lbg=0.0, ubg=0.0)
    stats = solver.stats()
    return np.asarray(sol["x"]).ravel(), int(stats.get("iter_count", 0)), "ipopt"


def _at_bounds(prob: _Problem, z, lo, hi) -> tuple[str, ...]:
    out = []
    for k, name in enumerate(prob.variable_names):
        span = hi[k] - lo[k] if np.isfinite(hi[k] - lo[k]) else max(abs(z[k]), 1.0)
        if np.isfinite(lo[k]) and z[k] <= lo[k] + 1e-6 * span:
            out.append(f"{name} (low)")
        elif np.isfinite(hi[k]) and z[k] >= hi[k] - 1e-6 * span:
            out.append(f"{name} (high)")
    return tuple(out)


def _fail(plant, prob, z, res, at_bounds, used, hint=""):
    if res.size and np.all(np.isfinite(res)):
        order = np.argsort(-np.abs(res))[:3]
        worst = ", ".join(f"{prob.equation_names[k]} = {res[k]:.3g}" for k in order)
    else:
        worst = "non-finite residuals"
    bound_txt = f"; at bounds: {', '.join(at_bounds)}" if at_bounds else "; no variable at " \
        "a bound"
    raise TrimError(f"plant {plant.name!r}: trim did not converge ({used}); largest scaled "
                    f"residuals: {worst}{bound_txt}{hint}")


# ---------------------------------------------------------------------- helpers
def nominal_operating_point(plant, **kw) -> OperatingPoint:
    """The plant's nominal operating point.

    Without held states: the default trim (every state steady at nominal inputs). With
    held states (an integrating actuator): those states at their held values, every
    equation kept, and as many inputs freed as states held, chosen by
    :func:`balancing_inputs` (the EHSA: the null current at mid-stroke).
    """
    held = plant.held_states
    if not held:
        return trim(plant, **kw)
    return trim(plant, fix=dict(held), free=balancing_inputs(plant, list(held)), **kw)


def balancing_inputs(plant, fixed_states: list[str], fixed_outputs=(), dropped=(),
                     exclude=()) -> list[str]:
    """The inputs to free so that fixing ``fixed_states`` and ``fixed_outputs`` (and
    dropping the equations of ``dropped`` states) leaves a square problem: the
    combination whose scaled steady-state Jacobian is best conditioned at the plant's
    nominal state (for an EHSA held at a stroke: its current; for the coupled
    turboshaft: each actuator's own current)."""
    candidates = [n for n in plant.input_names if n not in exclude]
    k = len(fixed_states) + len(fixed_outputs) - len(dropped)
    if k <= 0:
        return []
    if k > len(candidates):
        raise TrimError(f"plant {plant.name!r}: {k} inputs would have to be freed but only "
                        f"{len(candidates)} are not fixed")
    x0, u0 = _base_state(plant), plant.nominal_inputs()
    A, B, C, D = jacobians_at(plant, x0, u0)
    sx, su, sy = plant.state_scales(), plant.input_scales(), plant.output_scales()
    cols_x = [i for i, n in enumerate(plant.state_names) if n not in fixed_states]
    rows_x = [i for i, n in enumerate(plant.state_names) if n not in dropped]
    rows_y = [plant.output_index(n) for n in fixed_outputs]
    top = np.hstack([A * sx[None, :] / sx[:, None], B * su[None, :] / sx[:, None]])
    bottom = np.hstack([C * sx[None, :] / sy[:, None], D * su[None, :] / sy[:, None]])
    M = np.vstack([top[rows_x], bottom[rows_y]])
    best, best_score = None, -np.inf
    combos = itertools.combinations([plant.input_index(n) for n in candidates], k)
    for combo in itertools.islice(combos, 500):
        J = M[:, cols_x + [plant.nstates + i for i in combo]]
        sv = np.linalg.svd(J, compute_uv=False)
        score = sv[-1] / sv[0] if sv[0] > 0 else 0.0
        if score > best_score * (1 + 1e-9):
            best, best_score = combo, score
    return [plant.input_names[i] for i in best]


def operating_point_at(plant, at: Mapping | None = None, free: Iterable[str] | None = None,
                       **kw) -> OperatingPoint:
    """The steady state with the signals in ``at`` fixed (the command line's ``--at``).

    Without ``at``: :func:`nominal_operating_point`. Without ``free``: each fixed state
    or output takes an equation's worth of freedom from the inputs, so as many inputs are
    freed as states and outputs are fixed, chosen by :func:`balancing_inputs` among those
    not fixed themselves (for the EHSA ``at={"piston_position": 0.03}`` frees the
    current). With ``hold=True`` the held states are held and their equations dropped.
    """
    at = name_mapping("at", at)
    free = None if free is None else name_list("free", free)
    if not at:
        if free is None and not kw.get("hold"):
            return nominal_operating_point(plant, **kw)
        return trim(plant, free=free, **kw)
    if free is None:
        hold = kw.get("hold", False)
        fixed_states = [n for n in at if n in plant.state_names]
        fixed_outputs = [n for n in at if n in plant.output_names and n not in plant.state_names]
        dropped = list(plant.held_states) if hold else []
        fixed_states += [n for n in dropped if n not in fixed_states]
        free = balancing_inputs(plant, fixed_states, fixed_outputs, dropped, exclude=list(at))
    return trim(plant, fix=at, free=free, **kw)


def match_outputs(plant, targets: Mapping[str, float], free: Iterable[str],
                  fix: Mapping | None = None, **kw) -> OperatingPoint:
    """Steady state with the given outputs: solve ``free`` inputs so that each output
    in ``targets`` takes its value (``fix`` holds other states/inputs). The generic form
    of the questions below."""
    fixed = name_mapping("fix", fix)
    free = name_list("free", free)
    targets = name_mapping("targets", targets)
    for name, value in targets.items():
        if name not in plant.output_names:
            raise SignalError(f"plant {plant.name!r} has no output {name!r}; outputs: "
                              f"{', '.join(plant.output_names)}")
        fixed[name] = value
    try:
        return trim(plant, fix=fixed, free=free, **kw)
    except TrimError as exc:
        if len(targets) != 1 or len(free) != 1 or free[0] not in plant.input_names:
            raise
        error = exc
    # one output, one input: a secant search on the input over steady states at a fixed
    # input (each a continuation from the previous), for a nearly singular coupled problem
    (out, target), = targets.items()
    try:
        return _secant_match(plant, out, float(target), free[0], dict(fix or {}), kw)
    except TrimError:
        raise error from None


def _secant_match(plant, out, target, inp, fix, kw, max_iter: int = 40):
    k_out, k_in = plant.output_index(out), plant.input_index(inp)
    y_scale, u_scale = plant.outputs[k_out].scale, plant.inputs[k_in].scale
    tol = kw.get("tolerance", DEFAULT_TOLERANCE)
    lo, hi = (kw.get("bounds") or {}).get(inp, (plant.inputs[k_in].low, plant.inputs[k_in].high))
    lo = -np.inf if lo is None else lo
    hi = np.inf if hi is None else hi
    # the input is swept here, so it is fixed: its bounds and guess do not apply
    opts = {k: v for k, v in kw.items() if k not in ("guess", "bounds")}
    if kw.get("bounds"):
        opts["bounds"] = {k: v for k, v in kw["bounds"].items() if k != inp} or None

    def steady(value, start):
        return trim(plant, fix={**fix, inp: value}, **{**opts, "initial": start})

    u0 = float(kw["initial"].inputs[k_in]) if kw.get("initial") is not None else \
        float(plant.nominal_inputs()[k_in])
    op_a = steady(u0, kw.get("initial"))
    u_a, e_a = u0, (op_a.outputs[k_out] - target) / y_scale
    u_b = float(np.clip(u0 + 0.01 * u_scale, lo, hi))
    if u_b == u_a:
        u_b = float(np.clip(u0 - 0.01 * u_scale, lo, hi))
    op_b = steady(u_b, op_a)
    e_b = (op_b.outputs[k_out] - target) / y_scale
    for it in range(max_iter):
        if abs(e_b) <= tol:
            return OperatingPoint.from_plant(plant, op_b.states, op_b.inputs,
                                             max(abs(e_b), op_b.residual_norm), it + 2,
                                             "secant on steady states",
                                             op_b.at_bounds)
        if e_b == e_a:
            break
        u_new = u_b - e_b * (u_b - u_a) / (e_b - e_a)
        # limit the step to a tenth of the input's scale, stay inside the bounds
        u_new = float(np.clip(np.clip(u_new, u_b - 0.1 * u_scale, u_b + 0.1 * u_scale),
                              lo, hi))
        op_new = steady(u_new, op_b)
        u_a, e_a, op_a = u_b, e_b, op_b
        u_b, e_b, op_b = u_new, (op_new.outputs[k_out] - target) / y_scale, op_new
    raise TrimError(f"plant {plant.name!r}: no steady state with {out} = {target:.6g}")


def hold_stroke(plant, stroke: float, *, load_force: float | None = None,
                supply_pressure: float | None = None, position: str = "piston_position",
                current: str = "current", current_bounds=None, **kw) -> OperatingPoint:
    """EHSA: the current that holds the piston still at ``stroke`` [m].

    Every state steady (piston velocity zero), the piston at ``stroke``, optionally a load
    force [N] and supply pressure [Pa]; ``op.input("current")`` is the answer.
    """
    fix = {position: stroke}
    if load_force is not None:
        fix["load_force"] = load_force
    if supply_pressure is not None:
        fix["supply_pressure"] = supply_pressure
    bounds = dict(kw.pop("bounds", {}) or {})
    if current_bounds is not None:
        bounds[current] = current_bounds
    return trim(plant, fix=fix, free=[current], bounds=bounds, **kw)


def deliver_flow(plant, fuel_flow: float, pump_speed: float | None = None, *,
                 flow_output: str = "delivered_mass_flow", speed_input: str = "pump_speed",
                 current: str = "current", fix: Mapping | None = None,
                 **kw) -> OperatingPoint:
    """FCU: the current (and so the metering-valve position) that delivers ``fuel_flow``
    [kg/s] at ``pump_speed`` [rad/s]. ``op.input(current)`` and
    ``op.output("metering_valve_position")`` (or the state) are the answer."""
    fixed = dict(fix or {})
    if pump_speed is not None:
        fixed[speed_input] = pump_speed
    return match_outputs(plant, {flow_output: fuel_flow}, [current], fix=fixed, **kw)


def output_power(plant, power: float, pt_speed: float, *, power_output: str = "shaft_power",
                 speed: str = "pt_speed", fuel_input: str = "fuel_flow",
                 load_input: str = "load_torque", fix: Mapping | None = None,
                 **kw) -> OperatingPoint:
    """Engine: the fuel flow that gives ``power`` [W] at power-turbine speed ``pt_speed``
    [rad/s]. Where the speed is a state, holding it steady at a given power needs the
    load to match, so ``load_input`` is freed too (the governor-and-load picture);
    ``op.input(fuel_input)`` is the answer."""
    fixed = dict(fix or {})
    fixed[speed] = pt_speed
    free = [fuel_input]
    if speed in plant.state_names and load_input in plant.input_names:
        free.append(load_input)
    return match_outputs(plant, {power_output: power}, free, fix=fixed, **kw)


def ground_idle(plant, *, speed: str = "pt_speed", hp_speed: str = "hp_speed",
                fuel_input: str = "fuel_flow", load_input: str = "load_torque",
                **kw) -> OperatingPoint:
    """Engine: the ground-idle point, HP and PT speeds held at the plant's parameters
    ``hp_speed_idle`` and ``pt_speed_idle``, the fuel flow and the load torque that
    balance it solved (``docs/plants/engine.md``, Idle). ``kw`` goes to :func:`trim`
    (``fix``: other fixed signals, e.g. an ambient). Far from the start the trim
    continues from it by itself."""
    prm = plant.params
    try:
        w_hp, w_pt = float(prm.hp_speed_idle), float(prm.pt_speed_idle)
    except AttributeError:
        raise TrimError(f"plant {plant.name!r} declares no ground idle (parameters "
                        f"hp_speed_idle, pt_speed_idle)") from None
    fixed = {**dict(kw.pop("fix", None) or {}), hp_speed: w_hp, speed: w_pt}
    return trim(plant, fix=fixed, free=[fuel_input, load_input], **kw)
