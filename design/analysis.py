"""Loop metrics: margins, disk margin, bandwidth, step metrics, steady and load errors.

:func:`loop_metrics` is the reference computation with python-control
(``stability_margins``, ``disk_margins``, ``step_info``) on the loop's ``StateSpace``
objects; it is what a :class:`~design.tuning.Design` reports. Where python-control
loops in Python over samples or frequencies (``dlsim`` in ``step_response``, one solve
per frequency, one spline evaluation per grid point in the FRD margins) the same
computation runs vectorized here (:func:`step_output`, ``_evaluate``,
``_frd_margins``, ``_disk_margins``): python-control's numbers to rounding
(tests/test_analysis_step.py), several times faster. :class:`FastLoopEvaluator`
computes the same quantities from precomputed frequency responses and matrices, for the
optimizer's inner loop (hundreds of evaluations per design); the tuner always re-checks
its result with :func:`loop_metrics`.

Definitions
-----------
- bandwidth: the lowest frequency where ``|T_xr(jw)|`` (reference to position) falls
  below ``|T_xr(0)|/sqrt(2)``; capped at the Nyquist frequency for a discrete loop.
- overshoot, settling time (2 %): of the reference-to-position unit step.
- steady-state error: ``|1 - T_xr(0)|`` (relative to the step).
- load error: ``|T_xF(0)| * load_step``, the position error a load-force step leaves.
- disk margin: balanced (skew 0) alpha, ``1/max_w |S - T|/2``.
"""

from __future__ import annotations

import math
import warnings

import control
import numpy as np
from scipy import signal as sps

from .controllers import Controller
from .ecu_law import discretize

__all__ = ["loop_metrics", "frequency_grid", "FastLoopEvaluator", "step_horizon", "step_output"]


def frequency_grid(loop, n: int = 600, discrete: bool = True) -> np.ndarray:
    """Log-spaced grid [rad/s] covering the loop's dynamics; up to Nyquist if discrete."""
    poles = np.abs(np.linalg.eigvals(loop.plant.A)) if loop.plant.nstates else np.array([1])
    poles = poles[poles > 1e-9]
    lo = 1e-3 * (poles.min() if poles.size else 1.0)
    lo = min(lo, 1e-2)
    nyq = math.pi / loop.ecu.sample_time
    hi = nyq if discrete else max(10 * nyq, 10 * (poles.max() if poles.size else 1.0))
    w = np.logspace(math.log10(lo), math.log10(hi), n)
    if discrete:
        w[-1] = nyq * (1 - 1e-9)
    return w


def step_horizon(loop, bandwidth_guess: float | None = None) -> float:
    """Time span for step metrics: 40 time constants of the slower of the design
    bandwidth and the slowest closed-loop mode's, at least 200 samples."""
    dt = loop.ecu.sample_time
    base = bandwidth_guess or 10.0
    return max(200 * dt, 40.0 / base)


def _response(sys, w, discrete):
    x = np.exp(1j * w * sys.dt) if discrete else 1j * w
    return _evaluate(sys, x)


def _evaluate(sys, x, chunk: int = 256):
    """``sys(x)`` of a ``StateSpace`` at the points ``x``, shape ``(outputs, inputs,
    len(x))``: python-control's own fallback (``C (xI - A)^-1 B + D`` by one LAPACK
    solve per point) with the solves stacked, ``chunk`` points per call (the same
    factorizations, so the same numbers, without a Python loop over the points);
    python-control's ``sys(x)`` where that cannot apply (no states, a singular point)."""
    x = np.atleast_1d(np.asarray(x, dtype=complex))
    n = sys.nstates
    if n < 2:
        return np.asarray(sys(x)).reshape(sys.noutputs, sys.ninputs, len(x))
    a, b, c, d = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
    out = np.empty((sys.noutputs, sys.ninputs, len(x)), dtype=complex)
    eye = np.eye(n)
    try:
        for k in range(0, len(x), chunk):
            xs = x[k:k + chunk]
            xr = np.linalg.solve(xs[:, None, None] * eye - a, b)
            out[:, :, k:k + chunk] = np.moveaxis(c @ xr + d, 0, -1)
    except np.linalg.LinAlgError:   # a point on a pole: python-control's handling
        return np.asarray(sys(x)).reshape(sys.noutputs, sys.ninputs, len(x))
    return out


def _frd_margins(response, w):
    """``control.stability_margins(control.frd(response, w), returnall=True)`` of a
    SISO loop's response on the grid ``w``: ``(gm, pm, sm, w_180, wc, wstab)``.

    python-control's 'frd' method step by step (the same interpolating spline of the
    real and imaginary parts, the same sign changes on the grid, brentq and
    minimize_scalar refinements), the spline evaluated on the whole grid in one
    ``splev`` call where python-control calls it once per point (the same numbers)."""
    from scipy import optimize
    from scipy.interpolate import splev, splprep

    data = np.asarray(response, dtype=complex).reshape(-1)
    omega = np.sort(np.asarray(w, dtype=float))
    tck, _u = splprep(u=omega, x=[data.real, data.imag], w=1.0 / (np.abs(data) + 0.001),
                      s=0.0, k=3 if omega.size > 3 else omega.size - 1)

    def ev(x):
        re, im = splev(np.array(x, ndmin=1, dtype=float), tck, der=0)
        out = re + 1.0j * im
        return out if np.ndim(x) else out[0]

    def mod(x):  # |L| - 1
        return np.abs(ev(x)) - 1

    def arg(x):  # the phase angle from -180 deg
        return np.angle(-ev(x))

    def dstab(x):  # the distance from -1
        return np.abs(ev(x) + 1.0)

    widx = np.where(np.diff(np.sign(arg(omega))))[0]
    widx = widx[np.real(ev(omega[widx])) <= 0]
    w_180 = np.array([optimize.brentq(arg, omega[i], omega[i + 1]) for i in widx])
    w180_resp = ev(w_180)
    widx = np.where(np.diff(np.sign(mod(omega))))[0]
    wc = np.array([optimize.brentq(mod, omega[i], omega[i + 1]) for i in widx])
    wc_resp = ev(wc)
    widx, = np.where(np.diff(np.sign(np.diff(dstab(omega)))) > 0)
    wstab = np.array([optimize.minimize_scalar(dstab, bracket=(omega[i], omega[i + 1])).x
                      for i in widx])
    wstab = wstab[(wstab >= omega[0]) * (wstab <= omega[-1])]
    ws_resp = ev(wstab)
    with np.errstate(all="ignore"):  # |L| = 0 gives an infinite margin
        gm = 1.0 / np.abs(w180_resp)
    pm = np.remainder(np.angle(wc_resp, deg=True), 360.0) - 180.0
    sm = np.abs(ws_resp + 1.0)
    return gm, pm, sm, w_180, wc, wstab


def _disk_margins(lsys, w, discrete, response=None):
    """``control.disk_margins(lsys, w, skew=0)`` of a SISO loop (balanced disk margin
    ``alpha = 1 / max|S - 1/2|``, its gain and phase margins) with python-control's
    formulas elementwise, ``S = 1 / (1 + L)`` from the loop's response on ``w``
    (``response``, else computed by :func:`_evaluate`) where python-control evaluates
    the realization of ``feedback(1, L)`` (the same values to rounding)."""
    if response is None:
        response = _response(lsys, w, discrete)
    st_mag = np.abs(1.0 / (1.0 + response[0, 0]) - 0.5)
    dm = 1.0 / st_mag
    with np.errstate(divide="ignore", invalid="ignore"):
        gamma_min = (1 - 0.5 * dm) / (1 + 0.5 * dm)
        gamma_max = (1 + 0.5 * dm) / (1 - 0.5 * dm)
        dgm = 20.0 * np.log10(np.minimum(1 / gamma_min, gamma_max))
        dgm[np.isnan(dgm)] = math.inf
        cosine = (1 + gamma_min * gamma_max) / (gamma_min + gamma_max)
        dpm = np.where(np.abs(cosine) >= 1.0, math.inf,
                       np.rad2deg(np.arccos(np.clip(cosine, -1.0, 1.0))))
        dpm[np.isinf(gamma_max)] = 90.0
    gm = float(np.min(dgm)) if dgm.size and not np.isinf(dgm).all() else math.inf
    return float(np.min(dm)), gm, float(np.min(dpm))


def _bandwidth(mag, w, dc):
    """First frequency where ``mag`` drops below ``dc/sqrt(2)`` (log interpolation)."""
    target = abs(dc) / math.sqrt(2.0)
    below = np.nonzero(mag < target)[0]
    if below.size == 0:
        return float(w[-1])
    k = below[0]
    if k == 0:
        return float(w[0])
    m0, m1 = np.log(mag[k - 1]), np.log(mag[k])
    f = (np.log(target) - m0) / (m1 - m0) if m1 != m0 else 0.0
    return float(np.exp(np.log(w[k - 1]) + f * (np.log(w[k]) - np.log(w[k - 1]))))


def _gain_margins(gms, wpcs):
    """Upper gain margin (smallest gain increase that destabilizes), its frequency, and
    the lower one (largest gain decrease, None if there is none)."""
    up = gms > 1.0
    low = (gms < 1.0) & (gms > 0)
    if np.any(up):
        k = np.nonzero(up)[0][np.argmin(gms[up])]
        gm, wpc = float(gms[k]), float(wpcs[k])
    else:
        gm, wpc = math.inf, math.nan
    gm_low = float(np.max(gms[low])) if np.any(low) else None
    return gm, wpc, gm_low


def _nan_inf(v) -> float:
    v = float(v)
    return math.inf if math.isnan(v) else v


def _finite(v):
    return float(v) if v is not None and np.isfinite(v) else math.inf


def loop_metrics(loop, discrete: bool = True, load_step: float = 500.0,
                 horizon: float | None = None, load_time: float = 0.2) -> dict:
    """Metrics of a loop with a controller, computed with python-control.

    Parameters
    ----------
    loop : FeedbackLoop
    discrete : bool
        True (default): the exactly sampled loop; False: the continuous approximation
        (Pade delay + ZOH).
    load_step : float
        Load-force step for ``load_error`` [N].
    load_time : float
        Time after the load step at which ``load_error`` is read [s].
    horizon : float, optional
        Step-response duration [s].

    Returns
    -------
    dict
        ``stable``, ``phase_margin_deg``, ``gain_margin_db``, ``crossover_hz``,
        ``phase_crossover_hz``, ``disk_margin``, ``disk_gain_margin_db``,
        ``disk_phase_margin_deg``, ``bandwidth_hz``, ``overshoot_pct``,
        ``settling_time_s``, ``rise_time_s``, ``steady_state_error``, ``load_error`` (at
        ``load_time``), ``load_error_steady``,
        ``peak_command_per_unit``: the largest current command per unit reference step.
    """
    lsys = loop.loop_transfer(discrete)
    cl = loop.closed_loop(discrete)
    poles = cl.poles()
    stable = bool(np.all(np.abs(poles) < 1.0 - 1e-12) if discrete
                  else np.all(poles.real < 0))
    w = frequency_grid(loop, 3000, discrete)
    # margins from the frequency response on a dense grid: the polynomial method of
    # stability_margins is ill-conditioned on these stiff, high-order sampled loops
    lresp = _response(lsys, w, discrete)
    gms, pms, _sms, wpcs, wgcs, _wms = _frd_margins(lresp, w)
    gm, wpc, gm_low = _gain_margins(np.asarray(gms), np.asarray(wpcs))
    pms, wgcs = np.asarray(pms, dtype=float), np.asarray(wgcs, dtype=float)
    if pms.size:
        k = int(np.argmin(pms))
        pm, wgc = pms[k], wgcs[k]
    else:
        pm, wgc = math.inf, math.nan
    # dgm is in dB already, as python-control gives it
    dm, dgm, dpm = _disk_margins(lsys, w, discrete, lresp)
    txr = cl[0, 0]
    one = np.array([1.0]) if discrete else np.array([0.0])
    dc = complex(np.squeeze(txr(one[0] if discrete else 0.0))) if stable else math.nan
    resp = _response(txr, w, discrete)[0, 0]
    bw = _bandwidth(np.abs(resp), w, dc) if stable else 0.0
    out = {
        "stable": stable,
        "phase_margin_deg": _finite(pm),
        "gain_margin_db": 20 * math.log10(gm) if np.isfinite(gm) else math.inf,
        "gain_reduction_margin_db": (20 * math.log10(gm_low) if gm_low is not None
                                     else -math.inf),
        "crossover_hz": _finite(wgc) / (2 * math.pi),
        "phase_crossover_hz": _finite(wpc) / (2 * math.pi),
        "disk_margin": float(dm),
        "disk_gain_margin_db": float(dgm) if np.isfinite(dgm) else math.inf,
        "disk_phase_margin_deg": float(dpm),
        "bandwidth_hz": bw / (2 * math.pi),
        "steady_state_error": abs(1.0 - dc.real) if stable else math.inf,
    }
    if stable:
        # long enough for the slowest closed-loop mode to decay (8 time constants)
        rates = (-np.log(np.abs(poles)) / loop.ecu.sample_time if discrete
                 else -poles.real)
        slowest = float(np.min(rates[rates > 0])) if np.any(rates > 0) else bw
        tend = horizon or min(max(step_horizon(loop, bw), 8.0 / slowest),
                              400.0 / max(bw, 1e-9))
        if discrete:
            t = np.arange(0.0, tend + loop.ecu.sample_time / 2, loop.ecu.sample_time)
        else:
            t = np.linspace(0.0, tend, 4000)
        final = txr.dcgain()
        # step_info on the response as step_info(txr, t) would compute it (same final
        # value, the dcgain; a zero one would make it take the last sample instead)
        info = (control.step_info(step_output(txr, t), t, yfinal=final) if final
                else control.step_info(txr, t))
        out["overshoot_pct"] = float(info["Overshoot"])
        # step_info gives nan when the response has not settled within the horizon
        out["settling_time_s"] = _nan_inf(info["SettlingTime"])
        out["rise_time_s"] = _nan_inf(info["RiseTime"])
        out["peak_command_per_unit"] = float(np.max(np.abs(step_output(cl[2, 0], t))))
        if loop.disturbance:
            gf = complex(np.squeeze(cl[0, 1](1.0 if discrete else 0.0)))
            out["load_error_steady"] = abs(gf.real) * load_step
            tl = (np.arange(0.0, load_time + loop.ecu.sample_time / 2, loop.ecu.sample_time)
                  if discrete else np.linspace(0.0, load_time, 2000))
            out["load_error"] = abs(float(step_output(cl[0, 1], tl)[-1])) * load_step
    else:
        out.update(overshoot_pct=math.inf, settling_time_s=math.inf, rise_time_s=math.inf,
                   peak_command_per_unit=math.inf)
        if loop.disturbance:
            out["load_error"] = out["load_error_steady"] = math.inf
    return out


def step_output(sys, t) -> np.ndarray:
    """Unit-step response of a SISO ``StateSpace`` from rest on the evenly spaced times
    ``t`` (from 0): ``control.step_response(sys, t).outputs`` (to rounding, ~1e-13
    relative; tests/test_analysis_step.py) without its Python loop over the samples.

    Discrete (``t`` on the sample grid): ``x+ = A x + B``, ``y = C x + D``, as
    ``scipy.signal.dlsim`` steps it. Continuous: python-control's exact sampling of the
    linearly interpolated (here constant) input, ``x+ = Ad x + Bd0 + Bd1`` with ``Ad``,
    ``Bd0``, ``Bd1`` from one matrix exponential, ``y = C x + D``.
    """
    from scipy.linalg import expm

    t = np.asarray(t, dtype=float)
    a, b, c, d = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    n = a.shape[0]
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise ValueError(f"step_output: a SISO system is needed, not {sys.noutputs} "
                         f"outputs x {sys.ninputs} inputs")
    if n == 0:
        return np.full(t.size, d[0, 0])
    if not control.isdtime(sys, strict=True):
        dt = (t[-1] - t[0]) / (t.size - 1)
        m = np.zeros((n + 2, n + 2))
        m[:n, :n] = a * dt
        m[:n, n] = b[:, 0] * dt
        m[n, n + 1] = 1.0
        em = expm(m)
        ad, bd1 = em[:n, :n], em[:n, n + 1]
        bd0 = em[:n, n] - bd1
        a, bvec = ad, bd0 + bd1
    else:
        bvec = b[:, 0]
    return _recursion(a, bvec, c[0], d[0, 0], t.size)


def _recursion(a, b, c, d, npts: int) -> np.ndarray:
    """``y_k = c x_k + d`` for ``x_{k+1} = a x_k + b``, ``x_0 = 0``, ``k < npts``, in
    blocks of ``m`` samples: ``x_{j+i} = a^i x_j + s_i`` (``s_i`` the state ``i``
    samples after rest), so a block's outputs are one matrix product,
    ``[c a^i]_i x_j + [c s_i + d]_i``, and ``x_{j+m} = a^m x_j + s_m``."""
    n = a.shape[0]
    m = int(min(max(8, math.isqrt(npts)), 256, npts))
    rows = np.empty((m, n))
    s = np.zeros((m + 1, n))
    row = np.array(c, dtype=float)
    for i in range(m):
        rows[i] = row
        row = row @ a
        s[i + 1] = a @ s[i] + b
    am = np.linalg.matrix_power(a, m)
    offsets = s[:m] @ c + d
    y = np.empty(npts)
    x = np.zeros(n)
    for j in range(0, npts, m):
        k = min(m, npts - j)
        y[j:j + k] = rows[:k] @ x + offsets[:k]
        x = am @ x + s[m]
    return y


class FastLoopEvaluator:
    """Metrics of the discrete loop for many controllers of one structure, fast.

    The sampled plant (with delay) is fixed, so its frequency responses to the command
    (measurement and position) are computed once; a controller changes only its own
    factor. Margins come from the grid (crossings refined by interpolation), stability
    from the closed-loop eigenvalues, step metrics from a direct simulation.
    """

    def __init__(self, loop, load_step: float = 500.0, n: int = 500, load_time: float = 0.2):
        self.loop = loop
        self.load_step = load_step
        self.load_time = load_time
        pd = loop.discrete_plant()
        self.dt = pd.dt
        self.a, self.b, self.c, self.d = pd.A, pd.B, pd.C, pd.D
        self.w = frequency_grid(loop, n, True)
        self.z = np.exp(1j * self.w * self.dt)
        resp = _response(pd, self.w, True)
        self.p_meas = resp[1, 0]
        self.p_pos = resp[0, 0]
        self.k_ref = 1.0 if loop.unity_sensor else loop.sensor.gain
        self.sign = loop.sign
        self.method = loop.ecu.discretization

    def controller_discrete(self, ctrl: Controller):
        """Discrete controller polynomials in z (highest power first)."""
        num, den = ctrl.tf_coefficients()
        num = np.array([ctrl.sign * v for v in num], dtype=float)
        # scipy's bilinear (or ZOH) map of the whole C(s): the same transfer function as
        # the ECU law's split realization (tests/test_ecu_law.py)
        return discretize(num, den, self.dt, self.method)

    def metrics(self, ctrl: Controller, horizon: float | None = None) -> dict:
        numd, dend = self.controller_discrete(ctrl)
        cz = np.polyval(numd, self.z) / np.polyval(dend, self.z)
        lz = cz * self.p_meas
        # closed loop matrices
        with warnings.catch_warnings():   # a tiny leading numerator term is harmless here
            warnings.simplefilter("ignore", sps.BadCoefficients)
            ac, bc, cc, dc_ = sps.tf2ss(numd, dend)
        acl, bcl, ccl = _close(self.a, self.b, self.c, self.d, ac, bc, cc, dc_, self.k_ref)
        eig = np.linalg.eigvals(acl)
        stable = bool(np.max(np.abs(eig)) < 1.0 - 1e-9)
        out = {"stable": stable, "spectral_radius": float(np.max(np.abs(eig)))}
        out.update(_grid_margins(lz, self.w))
        s_resp = 1.0 / (1.0 + lz)
        out["disk_margin"] = float(1.0 / np.max(np.abs(s_resp - 0.5)))
        if not stable:
            out.update(bandwidth_hz=0.0, overshoot_pct=math.inf, settling_time_s=math.inf,
                       steady_state_error=math.inf, load_error=math.inf)
            return out
        txr = self.k_ref * cz * self.p_pos / (1.0 + lz)
        n = acl.shape[0]
        ss_gain = np.linalg.solve(np.eye(n) - acl, bcl)
        dc = float(ccl[0] @ ss_gain[:, 0])
        out["steady_state_error"] = abs(1.0 - dc)
        bw = _bandwidth(np.abs(txr), self.w, dc)
        out["bandwidth_hz"] = bw / (2 * math.pi)
        if bcl.shape[1] > 1:
            out["load_error_steady"] = abs(float(ccl[0] @ ss_gain[:, 1])) * self.load_step
            nl = int(round(self.load_time / self.dt)) + 1
            yl, _ = _step(acl, bcl[:, 1], ccl[0], nl, max_points=nl)
            out["load_error"] = abs(float(yl[-1])) * self.load_step
        tend = horizon or step_horizon(self.loop, bw)
        nsteps = int(round(tend / self.dt)) + 1
        y, stride = _step(acl, bcl[:, 0], ccl[0], nsteps)
        out.update(_step_metrics(y, self.dt * stride, dc))
        return out


def _close(a, b, c, d, ac, bc, cc, dc, k_ref):
    """Closed-loop matrices of the discrete plant (input 0: command, 1: disturbance;
    output 0: position, 1: measurement) with the controller on ``e = k r - y``.
    Inputs of the closed loop: reference (position units) and disturbance; output 0:
    position."""
    n, nc = a.shape[0], ac.shape[0]
    dc = float(np.squeeze(dc))
    cc = np.atleast_2d(cc)
    bc = np.atleast_2d(bc).reshape(nc, 1) if nc else np.zeros((0, 1))
    dyu = d[1, 0]
    # u = (cc xc + dc (k r - cy x - dyw w)) / (1 + dc dyu)
    den = 1.0 + dc * dyu
    cy = c[1]
    ku_x = -dc * cy / den
    ku_c = cc[0] / den if nc else np.zeros(0)
    ku_r = dc * k_ref / den
    m = b.shape[1]
    dyw = d[1, 1] if m > 1 else 0.0
    ku_w = -dc * dyw / den
    acl = np.zeros((n + nc, n + nc))
    acl[:n, :n] = a + np.outer(b[:, 0], ku_x)
    acl[:n, n:] = np.outer(b[:, 0], ku_c)
    # e = k r - cy x - dyu u - dyw w
    e_x = -cy - dyu * ku_x
    e_c = -dyu * ku_c
    e_r = k_ref - dyu * ku_r
    e_w = -dyw - dyu * ku_w
    if nc:
        acl[n:, :n] = np.outer(bc[:, 0], e_x)
        acl[n:, n:] = ac + np.outer(bc[:, 0], e_c)
    bcl = np.zeros((n + nc, m))
    bcl[:n, 0] = b[:, 0] * ku_r
    if nc:
        bcl[n:, 0] = bc[:, 0] * e_r
    if m > 1:
        bcl[:n, 1] = b[:, 1] + b[:, 0] * ku_w
        if nc:
            bcl[n:, 1] = bc[:, 0] * e_w
    ccl = np.zeros((1, n + nc))
    ccl[0, :n] = c[0] + d[0, 0] * ku_x
    ccl[0, n:] = d[0, 0] * ku_c
    return acl, bcl, ccl


def _step(acl, bcol, crow, nsteps, max_points: int = 2500):
    """Unit-step response of ``x+ = A x + b``, ``y = c x`` from rest, every ``stride``-th
    sample (``stride`` keeps at most ``max_points`` points; the stride map is exact:
    ``[A b; 0 1]**stride``). Returns ``(y, stride)``."""
    n = acl.shape[0]
    stride = max(1, math.ceil(nsteps / max_points))
    if stride > 1:
        big = np.zeros((n + 1, n + 1))
        big[:n, :n] = acl
        big[:n, n] = bcol
        big[n, n] = 1.0
        big = np.linalg.matrix_power(big, stride)
        a, b = big[:n, :n], big[:n, n]
    else:
        a, b = acl, bcol
    return _recursion(a, b, crow, 0.0, math.ceil(nsteps / stride)), stride


def _step_metrics(y, dt, final):
    if final == 0 or not np.isfinite(final):
        return {"overshoot_pct": math.inf, "settling_time_s": math.inf}
    yn = y / final
    overshoot = max(0.0, (np.max(yn) - 1.0) * 100.0)
    outside = np.nonzero(np.abs(yn - 1.0) > 0.02)[0]
    settling = (outside[-1] + 1) * dt if outside.size else 0.0
    if outside.size and outside[-1] == len(y) - 1:
        settling = math.inf
    return {"overshoot_pct": float(overshoot), "settling_time_s": float(settling)}


def _grid_margins(lz, w):
    """Phase and gain margins from the loop's response on a grid."""
    mag = np.abs(lz)
    phase = np.unwrap(np.angle(lz))
    # low-frequency phase of a positive loop gain with n integrators is -n 90 deg: put
    # the start in (-270, 90] deg
    phase -= 2 * math.pi * math.floor((phase[0] + 1.5 * math.pi) / (2 * math.pi))
    logm = np.log(mag)
    pm, wc = math.inf, math.nan
    idx = np.nonzero(np.sign(logm[:-1]) != np.sign(logm[1:]))[0]
    for k in idx:
        f = logm[k] / (logm[k] - logm[k + 1])
        ph = phase[k] + f * (phase[k + 1] - phase[k])
        margin = (math.degrees(ph) + 180.0 + 180.0) % 360.0 - 180.0
        if margin < pm:
            pm, wc = margin, w[k] * (w[k + 1] / w[k]) ** f
    gm, wpc = math.inf, math.nan
    shifted = (phase + math.pi) / (2 * math.pi)  # integer where phase = -180 + k 360
    cross = np.nonzero(np.floor(shifted[:-1]) != np.floor(shifted[1:]))[0]
    for k in cross:
        level = max(math.floor(shifted[k]), math.floor(shifted[k + 1]))
        f = (level - shifted[k]) / (shifted[k + 1] - shifted[k])
        m = math.exp(logm[k] + f * (logm[k + 1] - logm[k]))
        g = -20 * math.log10(m)
        if 0 < g < gm:
            gm, wpc = g, w[k] * (w[k + 1] / w[k]) ** f
    # the Nyquist end: a real response there is a phase crossing when negative
    if lz[-1].real < 0 and abs(lz[-1].imag) < 1e-3 * abs(lz[-1]):
        g = -20 * math.log10(abs(lz[-1]))
        if 0 < g < gm:
            gm, wpc = g, w[-1]
    return {"phase_margin_deg": float(pm), "gain_margin_db": float(gm),
            "crossover_hz": float(wc / (2 * math.pi)),
            "phase_crossover_hz": float(wpc / (2 * math.pi))}
