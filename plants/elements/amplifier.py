"""Fixed-orifice + variable-restriction hydraulic amplifier (seed eqs 47-50)."""

import casadi as ca

from .orifice import orifice_flow
from .smooth import smooth_positive


def hydraulic_amplifier_flows(supply_pressure, chamber_pressure, drain_pressure, gap,
                              inlet_diameter, nozzle_diameter, discharge_coefficient,
                              density, transition, gap_smoothing=1e-7):
    """Flows into and out of an amplifier (control) chamber [m^3/s]: ``(q_in, q_out)``.

    Notes
    -----
    Seed eqs 47-49: the chamber is fed through a fixed orifice of area
    :math:`A_{vo} = \\pi d_v^2/4` and drained through the annular restriction between a
    nozzle and the solenoid core tip (or spool end), :math:`A_{vx} = \\pi d_n h`:

    .. math:: Q_{in} = C_d A_{vo} \\sqrt{2(p_s - p_v)/\\rho},\\qquad
              Q_{out} = C_d A_{vx} \\sqrt{2(p_v - p_d)/\\rho}

    with the smooth orifice law of :func:`~plants.elements.orifice.orifice_flow` and
    :math:`h` made smoothly positive (a closed nozzle keeps a tiny leak). The chamber's
    continuity (eq 50) is :func:`~plants.elements.chamber.chamber_pressure_rate`.

    Parameters
    ----------
    supply_pressure, chamber_pressure, drain_pressure : float or SX
        [Pa].
    gap : float or SX
        Nozzle-to-flapper (core tip) distance [m].
    inlet_diameter, nozzle_diameter : float
        [m].
    discharge_coefficient : float
        (-).
    density : float
        [kg/m^3].
    transition : float or SX
        Laminar transition pressure of both restrictions [Pa].
    gap_smoothing : float
        [m].
    """
    inlet_area = ca.pi / 4.0 * inlet_diameter**2
    nozzle_area = ca.pi * nozzle_diameter * smooth_positive(gap, gap_smoothing)
    q_in = orifice_flow(discharge_coefficient, inlet_area, supply_pressure - chamber_pressure,
                        density, transition)
    q_out = orifice_flow(discharge_coefficient, nozzle_area, chamber_pressure - drain_pressure,
                         density, transition)
    return q_in, q_out


def nozzle_null_gap(inlet_diameter, nozzle_diameter, pressure_ratio):
    """Gap [m] at which the amplifier chamber sits at ``pressure_ratio`` of the supply.

    Notes
    -----
    Equating the turbulent inlet and nozzle flows of eqs 47-48 with drain at zero,
    :math:`A_{vo}\\sqrt{1-r} = \\pi d_n h \\sqrt{r}`, gives
    :math:`h = \\frac{d_v^2}{4 d_n}\\sqrt{(1-r)/r}`: independent of the supply pressure,
    which is why a contactless spool's null does not move with it (seed Fig 17).
    """
    return inlet_diameter**2 / (4.0 * nozzle_diameter) * ca.sqrt(
        (1.0 - pressure_ratio) / pressure_ratio)
