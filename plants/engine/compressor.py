"""Compressors by stage stacking, and the duct inertia that carries their flow (eqs 7-15).

The seed computes a compressor as ``N`` similar stages in one formula (eqs 7, 10). Here
the stages are stacked: each stage's exit total state is the next one's inlet, so density,
axial velocity and incidence change from stage to stage. The flow through a compressor is
a state of a Greitzer-type duct (``d mdot/dt = A/L (p_delivered - p_downstream)``): the
characteristic ``p_delivered(mdot, N)`` is then only evaluated, never inverted, and the
engine stays an explicit ODE.
"""

import casadi as ca

from ..elements.smooth import smooth_abs, smooth_positive
from .compressor_stage import axial_stage, radial_stage
from .thermo import gas_model, isentropic_efficiency, smooth_floor

__all__ = ["axial_compressor", "centrifugal_stage", "duct_flow_rate", "stage_inlet_area",
           "largest_incidence", "stall_flow", "surge_margin_ratio"]


def stage_inlet_area(first_area, contraction, stage_index):
    """Annulus area of stage ``k`` (0-based): ``A_k = A_1 c^k`` [m^2], a geometric
    contraction that keeps the axial velocity nearly constant as density rises."""
    return first_area * contraction**stage_index


def axial_compressor(mdot, omega, p_in, T_in, inlet_angle, *, stages, mean_radius,
                     first_area, contraction, rotor_inlet_angle, rotor_outlet_angle,
                     stator_inlet_angle, stator_outlet_angle, work_done_factor,
                     stage_efficiency, friction_group, cp=None, gamma=None, gas=None,
                     stator_stagger=()):
    """An ``N``-stage axial compressor by stage stacking (seed eqs 1-9 and 10, 12-13).

    Notes
    -----
    Stage ``k`` takes the exit total state of stage ``k-1``. The first stage's inlet flow
    angle is ``inlet_angle`` (for the LPC: the IGV, ``alpha_1 = pi/2 - theta_IGV``); the
    later stages see the upstream stator's exit angle ``stator_outlet_angle``. The
    overall work is the sum of the stage works; the efficiency is eq 8 solved for
    ``eta`` with the enthalpy: ``eta = (h(T_is) - h(T_o1)) / W``, ``T_is`` the isentropic
    exit temperature of the overall ratio
    (:func:`~plants.engine.thermo.isentropic_efficiency`); the exit temperature is eq 9,
    ``h(T_x) = h(T_o1) + W``, stage by stage.

    Variable stators: ``stator_stagger[k]`` [rad] turns the stator row behind rotor ``k``
    as a rigid vane (+ = closed, more swirl), so both its metal angles from tangential
    fall by it: the exit angle seen by rotor ``k + 1`` is ``alpha_3 - delta_k`` and the
    stator's inlet metal angle ``alpha_2 - delta_k`` (its incidence loss). Rows beyond
    the sequence are fixed.

    Parameters
    ----------
    stages : int
        Number of stages (a Python int: it sets the graph).
    stator_stagger : sequence of float or SX, optional
        Stagger changes of the first stator rows [rad] (default: all fixed).
    Other parameters
        As :func:`plants.engine.compressor_stage.axial_stage`.

    Returns
    -------
    dict
        ``p_out``, ``T_out``, ``pressure_ratio``, ``work`` [J/kg], ``torque`` [N m],
        ``efficiency``, ``first_stage`` (the dict of stage 1, with its ``incidence``),
        ``incidences`` (the rotor incidences of all stages, front to rear) [rad].
    """
    gas = gas_model(gas, cp, gamma)
    p, T = p_in, T_in
    work = 0.0
    torque = 0.0
    first = None
    incidences = []
    alpha = inlet_angle
    stagger = list(stator_stagger)
    for k in range(int(stages)):
        turn = stagger[k] if k < len(stagger) else 0.0
        st = axial_stage(mdot, omega, p, T, alpha, mean_radius=mean_radius,
                         area=stage_inlet_area(first_area, contraction, k),
                         rotor_inlet_angle=rotor_inlet_angle,
                         rotor_outlet_angle=rotor_outlet_angle,
                         stator_inlet_angle=stator_inlet_angle - turn,
                         work_done_factor=work_done_factor,
                         stage_efficiency=stage_efficiency, friction_group=friction_group,
                         gas=gas)
        first = st if first is None else first
        incidences.append(st["incidence"])
        p, T = st["p_out"], st["T_out"]
        work = work + st["work"]
        torque = torque + st["torque"]
        alpha = stator_outlet_angle - turn
    pr = p / p_in
    return {"p_out": p, "T_out": T, "pressure_ratio": pr, "work": work, "torque": torque,
            "efficiency": isentropic_efficiency(gas, T_in, pr, work),
            "first_stage": first, "incidences": incidences}


def centrifugal_stage(mdot, omega, p_in, T_in, inlet_angle, **geometry):
    """The radial HPC stage as a compressor (seed eqs 11, 14-15): the stage of
    :func:`plants.engine.compressor_stage.radial_stage` with its efficiency (eq 14 solved
    for ``eta``). Keyword arguments as there."""
    gas = gas_model(geometry.pop("gas", None), geometry.pop("cp", None),
                    geometry.pop("gamma", None))
    st = radial_stage(mdot, omega, p_in, T_in, inlet_angle, gas=gas, **geometry)
    st["efficiency"] = isentropic_efficiency(gas, T_in, st["pressure_ratio"], st["work"])
    return st


def duct_flow_rate(area_over_length, p_delivered, p_downstream, mdot=None,
                   reverse_cutoff=None, dp_smoothing=100.0):
    """Compressor duct momentum (Greitzer): ``d mdot/dt = (A/L) (p_delivered - p_down)``
    [kg/s^2], optionally without flow reversal.

    Notes
    -----
    Not in the seed (which computes the compressors quasi-statically). ``A/L`` [m] is the
    flow area over the length of the duct whose air is accelerated; with the plenum
    downstream it forms the Helmholtz resonator of Greitzer's surge model, stable while
    the characteristic slope ``d p_delivered / d mdot`` is negative.

    With ``mdot`` and ``reverse_cutoff`` given, a decelerating pressure difference acts
    through the factor ``s = (1 + tanh(2 (mdot - m_0) / m_0)) / 2`` (1 at any real flow,
    1.8 % at zero flow, vanishing below)::

        d mdot/dt = (A/L) [ (dp)+ - (-dp)+ s(mdot) ]

    so the flow decays toward zero but does not reverse: the stage model is a
    forward-flow mean line, and deep surge with reverse flow is outside the modelled
    range (a surge there is a flow collapse to about zero and a recovery, flagged by the
    surge margins). At the design flow ``s = 1`` to machine precision; at a steady state
    the split of ``dp`` into its smooth positive and negative parts cancels exactly.
    """
    dp = p_delivered - p_downstream
    if mdot is None or reverse_cutoff is None:
        return area_over_length * dp
    s = 0.5 * (1.0 + ca.tanh(2.0 * (mdot - reverse_cutoff) / reverse_cutoff))
    return area_over_length * (smooth_positive(dp, dp_smoothing)
                               - smooth_positive(-dp, dp_smoothing) * s)


def largest_incidence(incidences, width=1e-3):
    """Smooth maximum [rad] of the stage rotor incidences (``max(a, b) = a + (b - a)+``,
    each step within ``width / 2`` of the exact maximum): the stage nearest to stall."""
    worst = incidences[0]
    for inc in incidences[1:]:
        worst = smooth_floor(inc, worst, width)
    return worst


def stall_flow(mdot, worst_incidence_at, stall_incidence, iterations=3, min_flow=0.02,
               min_slope=1e-3):
    """The flow [kg/s] at which the worst stage of a compressor reaches its stall incidence,
    at the speed and inlet state of the operating point (stage-stacking surge line).

    Notes
    -----
    Solves ``g(m) = i_max(m) - i_stall = 0`` by ``iterations`` Newton steps from the
    operating flow ``m_0``: ``m_{n+1} = m_n - g(m_n) / g'(m_n)``, ``g'`` the exact
    derivative (``g`` and ``g'`` are built once on a fresh flow symbol as a CasADi
    function of it and of every other symbol they contain, then called on each iterate,
    so the graph holds ``iterations`` copies of the compressor and its derivative).
    Incidence rises as the flow falls (``g' < 0``); the slope magnitude is floored at
    ``min_slope`` rad/(kg/s) and every iterate at ``min_flow`` (smoothly), so the result
    is finite for any state. In the modelled range the incidence is close to linear in
    flow at constant speed (``i = beta_blade - atan(C_x / (U - C_u1))``) and three steps
    reach the root to better than 1e-6 rad.

    Parameters
    ----------
    mdot : SX
        Operating flow [kg/s] (the starting iterate).
    worst_incidence_at : callable
        ``m -> i_max(m)``, the largest stage incidence [rad] of the compressor at flow ``m``
        (same speed and inlet state), e.g. :func:`largest_incidence` of a re-evaluated
        compressor.
    stall_incidence : float or SX
        [rad].
    """
    m_sym = ca.SX.sym("stall_flow_iterate")
    g = worst_incidence_at(m_sym) - stall_incidence
    slope = -smooth_floor(-ca.jacobian(g, m_sym), min_slope, 0.1 * min_slope)
    others = [v for v in ca.symvar(ca.vertcat(g, slope)) if not ca.is_equal(v, m_sym)]
    newton = ca.Function("stall_flow_newton", [m_sym, *others], [g, slope])
    m = mdot
    for _ in range(iterations):
        g_n, slope_n = newton(m, *others)
        m = smooth_floor(m - g_n / slope_n, min_flow, 0.1 * min_flow)
    return m


def surge_margin_ratio(surge_pressure_ratio, operating_pressure_ratio, flow, surge_flow,
                       sign_width=0.01):
    """Surge margin ``SM = pi_surge / pi_op - 1`` at the same corrected speed (> 0: stable
    side), signed by the flow margin.

    Notes
    -----
    .. math:: SM = \\tanh\\left(\\frac{\\dot m - \\dot m_s}{w\\,\\dot m_s}\\right)
              \\left|\\frac{\\pi_s}{\\pi} - 1\\right|

    On the stable side (``mdot - mdot_s >> w mdot_s``, ``w = sign_width``) this is
    ``pi_s / pi - 1`` exactly; beyond the surge line, where a speed line may droop (a
    lower pressure ratio at less flow), the sign of the flow margin keeps it negative.
    The product is smooth (``|.|`` smoothed at 1e-4) and zero on the line. ``pi_op`` and
    ``mdot_s`` are floored smoothly (0.1, 1e-3 kg/s).
    """
    ratio = surge_pressure_ratio / smooth_floor(operating_pressure_ratio, 0.1, 0.01) - 1.0
    m_s = smooth_floor(surge_flow, 1e-3, 1e-4)
    return ca.tanh((flow - m_s) / (sign_width * m_s)) * smooth_abs(ratio, 1e-4)
