"""The one place a CVODES integrator is built: scaled states, tolerances, work limit.

Every integration in the package (``Plant.simulate``, the continuous closed loop, the
sampled ECU loop, the sine-stream frequency response, the estimation's sensitivities)
goes through :func:`scaled_integrator`, so the state scaling, the tolerances and the
CVODES options are set once. The states are integrated divided by their signal scales
(``z = x / s``, ``dz/dt = f(z s) / s``): a pressure of 1e7 Pa and a stroke of 1e-2 m
then share one absolute tolerance.

>>> import casadi as ca
>>> x = ca.SX.sym("x")
>>> integ = scaled_integrator("decay", x, -x, scale=[10.0], grid=1.0)
>>> round(float(integ(x0=1.0)["xf"]), 6)  # scaled state: 10 e^-1 / 10
0.367879
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

__all__ = ["scaled_ode", "scaled_integrator", "function_integrator", "cvodes_options",
           "rosenbrock_integrator", "interval_integrator", "RODAS3", "CVODES",
           "RODAS3_METHOD", "INTERVAL_METHODS", "DEFAULT_MAX_STEPS"]

#: CVODES steps per call unless the caller bounds the work otherwise.
DEFAULT_MAX_STEPS = 100000


def scaled_ode(x: ca.SX, ode: ca.SX, scale) -> tuple[ca.SX, ca.SX]:
    """The right-hand side on scaled states.

    ``z = x / s``, ``dz/dt = f(z s) / s`` (elementwise; ``s`` the states' scales).

    Parameters
    ----------
    x : casadi.SX
        The physical state symbols ``ode`` is written in.
    ode : casadi.SX
        ``dx/dt`` (same length as ``x``).
    scale : array_like
        One positive scale per state (units of the state).

    Returns
    -------
    (z, dz/dt) : casadi.SX
    """
    s = ca.DM(np.asarray(scale, dtype=float).reshape(-1))
    if s.numel() != x.numel():
        raise ValueError(f"scaled_ode: {s.numel()} scales for {x.numel()} states")
    z = ca.SX.sym("z", x.numel())
    return z, ca.substitute(ode, x, z * s) / s


def scaled_integrator(name: str, x: ca.SX, ode: ca.SX, *, scale=None, p: ca.SX | None = None,
                      u: ca.SX | None = None, t: ca.SX | None = None,
                      grid: float | Sequence[float] = 1.0, t0: float = 0.0,
                      rtol: float = 1e-6, atol: float = 1e-8,
                      max_steps: int = DEFAULT_MAX_STEPS) -> ca.Function:
    """A CVODES integrator of ``dx/dt = ode`` on scaled states.

    Parameters
    ----------
    name : str
        Of the CasADi function.
    x, ode : casadi.SX
        The states and their derivatives. With ``scale`` they are physical and the
        integrator runs on ``z = x / scale`` (its ``x0``/``xf`` are scaled); without,
        ``x`` is already the integrated (scaled) state.
    scale : array_like, optional
        The states' scales (see :func:`scaled_ode`).
    p, u : casadi.SX, optional
        Parameters (constant over the call) and piecewise-constant controls (one value
        per grid interval).
    t : casadi.SX, optional
        The time symbol, when ``ode`` depends on time explicitly.
    grid : float or sequence of float
        The output time(s) [s, or the caller's time unit]; the integration starts at
        ``t0``.
    rtol, atol : float
        CVODES tolerances (``atol`` on the scaled states).
    max_steps : int
        CVODES steps allowed per output interval (``max_num_steps``).

    Returns
    -------
    casadi.Function
        The integrator (``x0``, ``p``, ``u`` -> ``xf`` at every grid point). CVODES's
        own warnings are silenced: a failure raises RuntimeError, which the callers turn
        into their errors.
    """
    if scale is not None:
        x, ode = scaled_ode(x, ode, scale)
    dae = {"x": x, "ode": ode}
    if p is not None:
        dae["p"] = p
    if u is not None:
        dae["u"] = u
    if t is not None:
        dae["t"] = t
    tf = float(grid) if np.ndim(grid) == 0 else [float(v) for v in grid]
    return ca.integrator(name, "cvodes", dae, float(t0), tf,
                         cvodes_options(rtol, atol, max_steps))


def cvodes_options(rtol: float, atol: float, max_steps: int) -> dict:
    """The CVODES options of every integrator built here (tolerances, the step budget
    per output interval, CVODES's own warnings silenced)."""
    return {"abstol": float(atol), "reltol": float(rtol), "max_num_steps": int(max_steps),
            "show_eval_warnings": False, "disable_internal_warnings": True}


def function_integrator(name: str, dae: ca.Function, *, grid: float | Sequence[float] = 1.0,
                        t0: float = 0.0, rtol: float = 1e-6, atol: float = 1e-8,
                        max_steps: int = DEFAULT_MAX_STEPS) -> ca.Function:
    """A CVODES integrator of a DAE given as a function (inputs ``casadi.dyn_in()``:
    t, x, z, p, u; outputs ``casadi.dyn_out()``: ode, alg, quad, zero), e.g. one calling
    a compiled right-hand side (:func:`plants.compiled.compiled_with_jacobian`); states
    already scaled. Options as :func:`scaled_integrator`."""
    tf = float(grid) if np.ndim(grid) == 0 else [float(v) for v in grid]
    return ca.integrator(name, "cvodes", dae, float(t0), tf,
                         cvodes_options(rtol, atol, max_steps))


# ------------------------------------------------------------------ fixed-step Rosenbrock
#: RODAS3 (Sandu et al., Atmos. Environ. 31, 1997, "Benchmarking stiff ODE solvers for
#: atmospheric chemistry problems II: Rosenbrock solvers", table 4; the coefficients of
#: KPP's ``Rodas3``): 4 stages, order 3, stiffly accurate, L-stable. Stage ``i``:
#: ``(I/(h gamma) - J) K_i = f(y + sum_j a_ij K_j) + sum_j (c_ij / h) K_j``,
#: ``y_next = y + sum_i m_i K_i``.
RODAS3 = {"gamma": 0.5,
          "a": {(2, 0): 2.0, (3, 0): 2.0, (3, 2): 1.0},
          "c": {(1, 0): 4.0, (2, 0): 1.0, (2, 1): -1.0, (3, 0): 1.0, (3, 1): -1.0,
                (3, 2): -8.0 / 3.0},
          "m": (2.0, 0.0, 1.0, 1.0)}


def rosenbrock_integrator(name: str, x: ca.SX, ode: ca.SX, *, scale=None,
                          p: ca.SX | None = None, interval: float, steps: int = 2
                          ) -> ca.Function:
    """A fixed-step RODAS3 integrator over one ``interval`` (``steps`` equal steps).

    The fast path of the sampled ECU loops: per step one exact Jacobian, one sparse
    factorization and four stage solves, no error control, no restart cost, so one ECU
    interval costs the same however stiff the plant. L-stability damps the modes the step
    does not resolve (the EHSA's 2.4 kHz oil-column resonance at a 0.5 ms step) instead
    of resolving them as CVODES does at its tolerance: the callers state the agreement
    with CVODES on what they measure (``docs/validation.md``).

    Parameters
    ----------
    name : str
    x, ode : casadi.SX
        States and derivatives; physical with ``scale`` (integrated on ``x / scale``),
        else already scaled.
    scale : array_like, optional
    p : casadi.SX, optional
        Parameters held over the interval (the ZOH inputs).
    interval : float
        [s].
    steps : int
        Steps per interval (>= 1).

    Returns
    -------
    casadi.Function
        ``x0``, ``p`` -> ``xf``, called like :func:`scaled_integrator`'s result.
    """
    if scale is not None:
        x, ode = scaled_ode(x, ode, scale)
    if int(steps) < 1 or not float(interval) > 0.0:
        raise ValueError(f"rosenbrock_integrator: steps={steps!r} and interval="
                         f"{interval!r} must be positive")
    p = ca.SX.sym("p", 0) if p is None else p
    h = float(interval) / int(steps)
    coef = RODAS3
    n = x.numel()
    jac = ca.jacobian(ode, x)
    x0 = ca.SX.sym("x0", n)
    y = x0
    for _ in range(int(steps)):
        # one sparse QR of the step's matrix (SX, so the run stays one compilable graph),
        # four stage solves with it
        matrix = ca.SX.eye(n) / (h * coef["gamma"]) - ca.substitute(jac, x, y)
        qr = ca.qr_sparse(matrix)
        stages = []
        for i in range(4):
            yi = y + sum((coef["a"].get((i, j), 0.0) * stages[j] for j in range(i)),
                         ca.SX.zeros(n))
            rhs = ca.substitute(ode, x, yi) + sum(
                ((coef["c"].get((i, j), 0.0) / h) * stages[j] for j in range(i)),
                ca.SX.zeros(n))
            stages.append(ca.qr_solve(rhs, *qr))
        y = y + sum(m * k for m, k in zip(coef["m"], stages) if m)
    return ca.Function(name, [x0, p], [y], ["x0", "p"], ["xf"])


#: the integration methods of a sampled loop's intervals: error-controlled CVODES (the
#: reference) and the fixed-step RODAS3 fast path
CVODES, RODAS3_METHOD = "cvodes", "rodas3"
INTERVAL_METHODS = (CVODES, RODAS3_METHOD)


def interval_integrator(name: str, x: ca.SX, ode: ca.SX, *, p: ca.SX | None = None,
                        interval: float, method: str = CVODES, rtol: float = 1e-6,
                        atol: float = 1e-8, steps: int = 2,
                        max_steps: int = DEFAULT_MAX_STEPS) -> ca.Function:
    """The integrator of one sampled-loop interval (``x0``, ``p`` -> ``xf``): CVODES at
    ``rtol``/``atol`` (:func:`scaled_integrator`) or RODAS3 in ``steps`` fixed steps
    (:func:`rosenbrock_integrator`). ``x`` are the integrated (scaled) states.

    Raises
    ------
    ValueError
        An unknown ``method`` (the message lists :data:`INTERVAL_METHODS`).
    """
    if method == CVODES:
        return scaled_integrator(name, x, ode, p=p, grid=interval, rtol=rtol, atol=atol,
                                 max_steps=max_steps)
    if method == RODAS3_METHOD:
        return rosenbrock_integrator(name, x, ode, p=p, interval=interval, steps=steps)
    raise ValueError(f"unknown integration method {method!r} (use "
                     f"{', '.join(INTERVAL_METHODS)})")
