"""Fuel control unit: pressure-compensated metering valve with an electrohydraulic servo
(seed sec. 4, eqs 38-70).

A fixed-displacement pump driven from the HP spool through the accessory gearbox (eq 38)
delivers into the pump-exit node ``p1``. A relief valve and the spill port of the
differential pressure regulator valve (DPRV, eqs 39-43) return the excess to the pump
inlet ``p_o``, so that ``p1 - p2`` across the contoured metering valve (eq 59) stays at
its set value and the metered flow follows the metering area alone. The metered fuel
(node ``p2``) leaves through the pressure regulator, a pressurizing poppet with a damped
spring chamber (eqs 51-58), to the burner manifold (the ``downstream_pressure`` input).

The metering valve is positioned by a servo piston between two chambers: ``p_x``, fed
from ``p1`` through a throttle and drained through the hydraulic amplifier (fixed inlet,
then the nozzle whose gap the solenoid core throttles, eqs 44-50), and ``p_R``, a fixed
throttle bridge (eqs 60-63). More current pushes the core toward the nozzle, raises the
amplifier pressure ``p_v`` and with it ``p_x``, and opens the metering valve against its
spring (eqs 65-69). An LVDT reads the metering valve (eq 70).

Topology and every deviation from the seed: ``docs/plants/fcu.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from .elements import (
    chamber_pressure_rate,
    chamber_volume,
    conical_poppet_area,
    contoured_metering_area,
    end_stops_force,
    first_order_lag_rate,
    fixed_displacement_pump_flow,
    hydraulic_amplifier_flows,
    land_area,
    mass_spring_damper_acceleration,
    proportional_solenoid_force,
    relief_valve_area,
    sharp_orifice_flow,
    transition_pressure,
)
from .errors import ParameterError
from .fluid import VACUUM_GAUGE_PRESSURE, HydraulicFluidParameters
from .model import ModelBuilder, Plant, clip_number
from .output_table import declare_outputs
from .parameters import parameter

__all__ = ["FcuParameters", "build_fcu", "fcu_equations", "register_plants"]

MM = "mm"
LPM = "L/min"


@dataclass(frozen=True, kw_only=True)
class FcuParameters(HydraulicFluidParameters):
    """Parameters of the fuel control unit (SI inside; display units for tables)."""

    # fuel: density, bulk modulus, viscosity, C_d, Re_cr from HydraulicFluidParameters
    short_tube_discharge_coefficient: float = parameter(
        "", "damping-hole (short tube) discharge coefficient C_d,st (eq 54)",
        low=0.0, low_open=True, high=1.0)
    short_tube_critical_reynolds: float = parameter(
        "", "damping-hole (short tube) laminar/turbulent transition Re", positive=True)
    # boundaries and nominal inputs
    return_pressure: float = parameter("Pa", "pump inlet / return pressure p_o (boost), "
                                       "gauge", display="bar", low=0.0)
    nominal_current: float = parameter("A", "nominal solenoid current (input default)",
                                       low=0.0)
    nominal_pump_speed: float = parameter("rad/s", "pump speed at 100 % HP spool speed "
                                          "(input default)", display="rpm", positive=True)
    nominal_downstream_pressure: float = parameter(
        "Pa", "burner manifold pressure p3 at full power (input default), gauge",
        display="bar", low=0.0)
    # pump (eq 38)
    pump_displacement: float = parameter("m**3", "pump displacement per revolution V_g",
                                         display="cm**3", positive=True)
    pump_leakage_conductance: float = parameter(
        "m**3/(s*Pa)", "pump internal leakage 1/R_L (eq 38)", display="m**3/(s*Pa)",
        low=0.0)
    pump_chamber_volume: float = parameter("m**3", "pump-exit node volume V_1i (eq 42)",
                                           display="cm**3", positive=True)
    # relief valve
    relief_cracking_pressure: float = parameter("Pa", "relief valve cracking p1 - p_o",
                                                display="bar", positive=True)
    relief_area_gradient: float = parameter("m**2/Pa", "relief opening per overpressure",
                                            display="mm**2/bar", positive=True)
    relief_pressure_smoothing: float = parameter("Pa", "smoothing of the relief opening",
                                                 display="bar", positive=True)
    # differential pressure regulator valve (eqs 39-43)
    dprv_set_pressure: float = parameter("Pa", "DPRV set value of p1 - p2 at spill "
                                         "cracking", display="bar", positive=True)
    dprv_spool_diameter: float = parameter("m", "DPRV spool diameter (area A_spc)",
                                           display=MM, positive=True)
    dprv_port_diameter: float = parameter("m", "spill port diameter d_pc (eq 40)",
                                          display=MM, positive=True)
    dprv_overlap: float = parameter("m", "spill land overlap (overlapping spool)",
                                    display=MM, low=0.0)
    dprv_spring_stiffness: float = parameter("N/m", "DPRV spring k_pc (eq 43)",
                                             display="N/mm", positive=True)
    dprv_spool_mass: float = parameter("kg", "DPRV spool mass m_spc", display="g",
                                       positive=True)
    dprv_damping: float = parameter("N*s/m", "DPRV viscous friction f_pc", low=0.0)
    dprv_stroke: float = parameter("m", "DPRV spool travel to its end stop", display=MM,
                                   positive=True)
    # step-controlled solenoid and core (eqs 44-46)
    solenoid_force_gain: float = parameter("N/A", "proportional solenoid force gain",
                                           positive=True)
    solenoid_time_constant: float = parameter("s", "lag of magnetic force behind current",
                                              display="ms", positive=True)
    core_mass: float = parameter("kg", "solenoid core mass m_c", display="g", positive=True)
    core_damping: float = parameter("N*s/m", "core viscous friction f_c", low=0.0)
    core_spring_stiffness: float = parameter("N/m", "core spring k_c", display="N/mm",
                                             positive=True)
    core_spring_preload: float = parameter("N", "core spring force on its back stop",
                                           low=0.0)
    nozzle_max_gap: float = parameter("m", "nozzle gap x_i with the core on its back stop "
                                      "(core seats on the nozzle at x_c = x_i)", display=MM,
                                      positive=True)
    # hydraulic amplifier (eqs 47-50)
    amplifier_inlet_diameter: float = parameter("m", "amplifier inlet orifice diameter "
                                                "(A_vo)", display=MM, positive=True)
    nozzle_diameter: float = parameter("m", "nozzle diameter d_v (A_vx = pi d_v gap)",
                                       display=MM, positive=True)
    amplifier_chamber_volume: float = parameter("m**3", "amplifier chamber volume V_vo",
                                                display="cm**3", positive=True)
    # metering valve servo (eqs 60-66)
    servo_throttle_x_diameter: float = parameter("m", "p1 -> p_x supply throttle A_th "
                                                 "(eq 60)", display=MM, positive=True)
    servo_throttle_r_diameter: float = parameter("m", "p1 -> p_R supply throttle A_thR "
                                                 "(eq 61)", display=MM, positive=True)
    servo_drain_throttle_diameter: float = parameter("m", "p_R drain throttle A_th3 "
                                                     "(eq 62)", display=MM, positive=True)
    servo_piston_diameter: float = parameter("m", "servo piston diameter (A_mpr = A_mpc)",
                                             display=MM, positive=True)
    servo_chamber_volume_x: float = parameter("m**3", "p_x chamber dead volume V_xo at "
                                              "x_mv = 0", display="cm**3", positive=True)
    servo_chamber_volume_r: float = parameter("m**3", "p_R chamber dead volume V_Ro at "
                                              "full stroke", display="cm**3", positive=True)
    # metering valve (eqs 59, 67-69)
    metering_bore_radius: float = parameter("m", "metering bore radius R (eq 59)",
                                            display=MM, positive=True)
    metering_contour_quadratic: float = parameter("1/m", "contour coefficient a of "
                                                  "r_mv = R - (a x^2 + b x)", display="1/mm",
                                                  low=0.0)
    metering_contour_linear: float = parameter("", "contour coefficient b", low=0.0)
    metering_contour_end: float = parameter("m", "x_mv,max: end of the contour (full "
                                            "area)", display=MM, positive=True)
    metering_minimum_area: float = parameter("m**2", "minimum-flow bypass area",
                                             display="mm**2", low=0.0)
    metering_stroke: float = parameter("m", "metering valve upper seat (x_mvi)", display=MM,
                                       positive=True)
    metering_valve_mass: float = parameter("kg", "metering valve and piston mass m_mv",
                                           display="g", positive=True)
    metering_valve_damping: float = parameter("N*s/m", "metering valve friction f_mv",
                                              low=0.0)
    metering_spring_stiffness: float = parameter("N/m", "metering valve spring k_mv",
                                                 display="N/mm", positive=True)
    metering_spring_preload: float = parameter("N", "metering spring force at x_mv = 0",
                                               low=0.0)
    metering_pressure_area: float = parameter("m**2", "area A_met under p1 - p2 (eq 67)",
                                              display="mm**2", low=0.0)
    metered_chamber_volume: float = parameter("m**3", "metered-fuel node volume V_pro "
                                              "(eq 55)", display="cm**3", positive=True)
    # pressure regulator (pressurizing valve, eqs 51-58)
    regulator_cracking_pressure: float = parameter("Pa", "p2 - p_b at which the poppet "
                                                   "lifts", display="bar", positive=True)
    regulator_seat_diameter: float = parameter("m", "poppet seat diameter d_pr",
                                               display=MM, positive=True)
    regulator_cone_half_angle: float = parameter("rad", "poppet cone half angle theta",
                                                 display="deg", low=0.0, low_open=True,
                                                 high=1.5707963267948966, high_open=True)
    regulator_spring_stiffness: float = parameter("N/m", "poppet spring k_pr",
                                                  display="N/mm", positive=True)
    regulator_poppet_mass: float = parameter("kg", "poppet mass m_pr", display="g",
                                             positive=True)
    regulator_damping: float = parameter("N*s/m", "poppet viscous friction f_pr", low=0.0)
    regulator_stroke: float = parameter("m", "poppet lift to its end stop", display=MM,
                                        positive=True)
    damping_chamber_volume: float = parameter("m**3", "spring (damping) chamber volume "
                                              "at x_pr = 0", display="cm**3", positive=True)
    damping_hole_diameter: float = parameter("m", "damping hole diameter (A_st, eq 54)",
                                             display=MM, positive=True)
    # seats and stops (eqs 46, 58, 68-69), numerical smoothing
    seat_stiffness: float = parameter("N/m", "contact stiffness k_seat of every seat",
                                      display="N/mm", positive=True)
    seat_damping: float = parameter("N*s/m", "contact damping f_seat of every seat",
                                    low=0.0)
    opening_smoothing: float = parameter("m", "smoothing width of land, poppet and "
                                         "contour openings", display="um", positive=True)
    # feedback (eq 70)
    lvdt_gain: float = parameter("V/m", "LVDT sensitivity on the metering valve",
                                 display="V/mm", positive=True)
    lvdt_null_position: float = parameter("m", "metering valve position of LVDT zero",
                                          display=MM, low=0.0)

    def _check_consistency(self, source):
        xm = self.metering_contour_end
        depth = self.metering_contour_quadratic * xm**2 + self.metering_contour_linear * xm
        if depth >= self.metering_bore_radius:
            raise ParameterError(
                f"{source}: key 'metering_bore_radius' must exceed the contour depth "
                f"a x^2 + b x = {depth * 1e3:.4g} mm at 'metering_contour_end'")
        if self.metering_stroke < xm:
            raise ParameterError(f"{source}: key 'metering_stroke' must be at least "
                                 f"'metering_contour_end'")
        if self.dprv_overlap >= self.dprv_stroke:
            raise ParameterError(f"{source}: key 'dprv_overlap' must be smaller than "
                                 f"'dprv_stroke'")
        theta = self.regulator_cone_half_angle
        if self.regulator_stroke * math.sin(theta) * math.cos(theta) >= \
                self.regulator_seat_diameter:
            raise ParameterError(f"{source}: key 'regulator_stroke' too large for "
                                 f"'regulator_seat_diameter'")
        seat_area = math.pi / 4 * self.regulator_seat_diameter**2
        if seat_area * self.regulator_stroke >= self.damping_chamber_volume:
            raise ParameterError(f"{source}: key 'damping_chamber_volume' must exceed the "
                                 f"volume the poppet sweeps over 'regulator_stroke'")
        dprv_area = math.pi / 4 * self.dprv_spool_diameter**2
        if dprv_area * self.dprv_stroke >= self.metered_chamber_volume:
            raise ParameterError(f"{source}: key 'metered_chamber_volume' must exceed the "
                                 f"volume the DPRV spool sweeps over 'dprv_stroke'")
        if self.lvdt_null_position > self.metering_stroke:
            raise ParameterError(f"{source}: key 'lvdt_null_position' lies beyond "
                                 f"'metering_stroke'")


def build_fcu(params: FcuParameters, name: str = "fcu") -> Plant:
    """Assemble the stand-alone FCU plant: inputs ``current`` [A], ``pump_speed``
    [rad/s] and ``downstream_pressure`` [Pa] (burner manifold); equations in
    :func:`fcu_equations`. Every state is regulated, so the nominal state is the steady
    state at the nominal inputs (no state is held)."""
    b = ModelBuilder(name, params, "fuel control unit (pump, DPRV, servo metering valve)")
    current = b.input("current", "A", "solenoid current i", nominal=params.nominal_current,
                      scale=0.1, low=0.0, high=1.0)
    # ranges: the current driver's 0-1 A; pump speed up to twice that at 100 % HP speed
    # (beyond any overspeed); manifold pressure up to five times the nominal one (at least
    # 10 bar)
    speed = b.input("pump_speed", "rad/s", "pump shaft speed n (HP spool through the AGB)",
                    nominal=params.nominal_pump_speed, scale=100.0, display="rpm", low=0.0,
                    high=2.0 * params.nominal_pump_speed)
    downstream = b.input("downstream_pressure", "Pa", "burner manifold pressure p3, gauge",
                         nominal=params.nominal_downstream_pressure, scale=1e6,
                         display="bar", low=0.0,
                         high=5.0 * clip_number(params.nominal_downstream_pressure, 2e5))
    fcu_equations(b, current, speed, downstream)
    return b.build(rebuild=lambda prm: build_fcu(prm, name))


def _nominal_guess(n: FcuParameters) -> dict:
    """Rough steady values at the nominal inputs (initial guesses only)."""
    p3 = n.nominal_downstream_pressure
    p2 = p3 + n.regulator_cracking_pressure
    p1 = p2 + n.dprv_set_pressure
    frac = clip_number(n.nominal_current / 0.8, 0.05, 0.95)
    return {"p1": p1, "p2": p2, "pb": p3, "x_mv": frac * n.metering_contour_end,
            "px": n.return_pressure + 0.75 * (p1 - n.return_pressure),
            "pR": n.return_pressure + 0.5 * (p1 - n.return_pressure),
            "pv": n.return_pressure + 0.5 * (p1 - n.return_pressure),
            "x_c": 0.8 * n.nozzle_max_gap, "x_pc": n.dprv_overlap + 5e-5, "x_pr": 1e-4}


def fcu_equations(b: ModelBuilder, current, pump_speed, downstream_pressure) -> dict:
    """Declare the FCU's states, right-hand sides and outputs on builder ``b``.

    States (15): solenoid force; core position and velocity; amplifier pressure
    ``p_v``; servo pressures ``p_x`` and ``p_R``; metering valve position and velocity;
    pump-exit pressure ``p1``; DPRV position and velocity; metered pressure ``p2``;
    regulator poppet position and velocity; damping chamber pressure ``p_b``.

    ``current`` [A], ``pump_speed`` [rad/s] and ``downstream_pressure`` [Pa] are
    expressions: the stand-alone plant passes its inputs, a coupled plant its own
    signals (the HP-spool-driven pump speed, the combustor-side manifold pressure).

    Returns
    -------
    dict
        Named expressions for other subsystems: ``delivered_mass_flow`` [kg/s],
        ``delivered_flow`` [m^3/s], ``metered_flow`` [m^3/s], ``metered_mass_flow``
        [kg/s], ``metering_valve_position`` [m], ``pump_flow`` [m^3/s] and
        ``pump_pressure`` [Pa] (for the pump's absorbed power).

    Notes
    -----
    The physics is in the sub-assembly functions it calls (:func:`pump_and_relief`,
    :func:`dprv`, :func:`solenoid_and_amplifier`, :func:`metering_servo`,
    :func:`pressure_regulator`, :func:`fuel_nodes`); each sets the right-hand sides of
    its own states and returns its named flows. The outputs are the rows of
    :func:`fcu_output_rows`.
    """
    p = b.p
    n = b.params  # numeric values, for nominal guesses and scales only
    g = _nominal_guess(n)
    bar = "bar"

    force = b.state("solenoid_force", "N", "magnetic force of the solenoid", scale=1.0,
                    nominal=n.solenoid_force_gain * n.nominal_current)
    x_c = b.state("core_position", "m", "solenoid core position x_c (+ toward the nozzle)",
                  scale=1e-4, nominal=g["x_c"], display=MM)
    v_c = b.state("core_velocity", "m/s", "solenoid core velocity", scale=0.01)
    p_v = b.state("amplifier_pressure", "Pa", "hydraulic amplifier chamber pressure p_v",
                  scale=1e6, nominal=g["pv"], display=bar)
    p_x = b.state("servo_pressure_x", "Pa", "servo chamber p_x (opens the metering valve)",
                  scale=1e6, nominal=g["px"], display=bar)
    p_r = b.state("servo_pressure_r", "Pa", "servo chamber p_R (closes the metering valve)",
                  scale=1e6, nominal=g["pR"], display=bar)
    x_mv = b.state("metering_valve_position", "m", "metering valve stroke x_mv (0 = seated)",
                   scale=1e-3, nominal=g["x_mv"], display=MM)
    v_mv = b.state("metering_valve_velocity", "m/s", "metering valve velocity", scale=0.01)
    p_1 = b.state("pump_pressure", "Pa", "pump exit / metering inlet pressure p1",
                  scale=1e6, nominal=g["p1"], display=bar)
    x_pc = b.state("dprv_position", "m", "DPRV spool position x_pc (+ opens the spill)",
                   scale=1e-4, nominal=g["x_pc"], display=MM)
    v_pc = b.state("dprv_velocity", "m/s", "DPRV spool velocity", scale=0.01)
    p_2 = b.state("metered_pressure", "Pa", "metered fuel pressure p2", scale=1e6,
                  nominal=g["p2"], display=bar)
    x_pr = b.state("regulator_position", "m", "pressure regulator poppet lift x_pr",
                   scale=1e-4, nominal=g["x_pr"], display=MM)
    v_pr = b.state("regulator_velocity", "m/s", "pressure regulator poppet velocity",
                   scale=0.01)
    p_b = b.state("damping_pressure", "Pa", "regulator damping chamber pressure p_b",
                  scale=1e6, nominal=g["pb"], display=bar)
    b.domain("amplifier_pressure", "servo_pressure_x", "servo_pressure_r", "pump_pressure",
             "metered_pressure", "damping_pressure", low=VACUUM_GAUGE_PRESSURE,
             reason="absolute pressure (gauge above vacuum)")

    # sub-assemblies, each returning its named flows; node continuity last
    pump = pump_and_relief(p, pump_speed, p_1)
    spill = dprv(b, p_1, p_2, x_pc, v_pc)
    amp = solenoid_and_amplifier(b, current, force, x_c, v_c, p_v, p_x)
    servo = metering_servo(b, p_1, p_2, p_x, p_r, x_mv, v_mv, amp)
    reg = pressure_regulator(b, p_2, downstream_pressure, p_b, x_pr, v_pr)
    fuel_nodes(b, pump, spill, servo, reg, x_pc, v_pc, x_pr, v_pr)

    q_delivered = reg["regulator_flow"] + reg["damping_hole_flow"]
    declare_outputs(b, fcu_output_rows(p, pump, spill, servo, amp, reg, q_delivered,
                                       x_mv, p_1, p_2, x_pc, x_pr, x_c, p_v, p_x, p_r))
    rho, q_m = p.density, servo["metered_flow"]
    return {"delivered_mass_flow": rho * q_delivered, "delivered_flow": q_delivered,
            "metered_flow": q_m, "metered_mass_flow": rho * q_m,
            "metering_valve_position": x_mv, "pump_flow": pump["pump_flow"],
            "pump_pressure": p_1}


# ---------------------------------------------------------------------- sub-assemblies
def circle_area(diameter):
    """Area of a circle of ``diameter`` [m^2]."""
    return ca.pi / 4 * diameter**2


def fuel_orifice_flow(p, area, pressure_drop, coefficient=None, reynolds=None):
    """Fuel flow [m^3/s] through a sharp restriction of the FCU (the fuel's ``C_d`` and
    transition Reynolds number unless given):
    :func:`~plants.elements.orifice.sharp_orifice_flow`."""
    coefficient = p.discharge_coefficient if coefficient is None else coefficient
    reynolds = p.critical_reynolds if reynolds is None else reynolds
    return sharp_orifice_flow(coefficient, area, pressure_drop, p.density,
                              p.dynamic_viscosity / p.density, reynolds)


def seat_forces(p, position, velocity, low, high):
    """Contact forces of the two seats at ``low`` and ``high`` [N] (every FCU seat has
    the same stiffness and damping, seed eqs 46, 58, 68-69)."""
    return end_stops_force(position, velocity, low, high, p.seat_stiffness, p.seat_damping)


def pump_and_relief(p, pump_speed, pump_pressure) -> dict:
    """The fixed-displacement pump (seed eq 38) and the relief valve, both between the
    pump inlet ``p_o`` and the pump exit ``p1``.

    Returns
    -------
    dict
        ``pump_flow`` and ``relief_flow`` [m^3/s].
    """
    dp = pump_pressure - p.return_pressure
    q_pump = fixed_displacement_pump_flow(p.pump_displacement, pump_speed,
                                          p.pump_leakage_conductance, dp)
    q_relief = fuel_orifice_flow(p, relief_valve_area(dp, p.relief_cracking_pressure,
                                                      p.relief_area_gradient,
                                                      p.relief_pressure_smoothing), dp)
    return {"pump_flow": q_pump, "relief_flow": q_relief}


def dprv(b: ModelBuilder, pump_pressure, metered_pressure, position, velocity) -> dict:
    """The differential pressure regulator valve (seed eqs 39-43): ``p1`` opens the spool
    against ``p2`` and the spring; the spill port returns ``p1 -> p_o``. Sets the DPRV
    position and velocity rates.

    Returns
    -------
    dict
        ``spill_flow`` [m^3/s], ``spool_area`` [m^2] (its end area, which sweeps the
        ``p1`` and ``p2`` nodes).
    """
    p = b.p
    a_spc = circle_area(p.dprv_spool_diameter)
    q_spill = fuel_orifice_flow(p, land_area(ca.pi * p.dprv_port_diameter, position,
                                             p.dprv_overlap, p.opening_smoothing),
                                pump_pressure - p.return_pressure)
    preload = p.dprv_set_pressure * a_spc - p.dprv_spring_stiffness * p.dprv_overlap
    b.set_rhs("dprv_position", velocity)
    b.set_rhs("dprv_velocity", mass_spring_damper_acceleration(
        p.dprv_spool_mass,
        (pump_pressure - metered_pressure) * a_spc
        + seat_forces(p, position, velocity, 0.0, p.dprv_stroke),
        p.dprv_damping, velocity, stiffness=p.dprv_spring_stiffness, preload=preload,
        compression=position))
    return {"spill_flow": q_spill, "spool_area": a_spc}


def solenoid_and_amplifier(b: ModelBuilder, current, force, core_position, core_velocity,
                           amplifier_pressure, servo_pressure_x) -> dict:
    """The step-controlled solenoid and its core (seed eqs 44-46) and the hydraulic
    amplifier (eqs 47-50): ``p_x -> inlet -> p_v -> nozzle gap -> p_o``; current pushes
    the core toward the nozzle seat. Sets the solenoid force, core and amplifier-pressure
    rates.

    Returns
    -------
    dict
        ``inlet_flow`` (``p_x -> p_v``) and ``nozzle_flow`` (``p_v -> p_o``) [m^3/s].
    """
    p = b.p
    p_o = p.return_pressure
    b.set_rhs("solenoid_force", first_order_lag_rate(
        proportional_solenoid_force(current, p.solenoid_force_gain), force,
        p.solenoid_time_constant))
    b.set_rhs("core_position", core_velocity)
    b.set_rhs("core_velocity", mass_spring_damper_acceleration(
        p.core_mass,
        force - (amplifier_pressure - p_o) * circle_area(p.nozzle_diameter)
        + seat_forces(p, core_position, core_velocity, 0.0, p.nozzle_max_gap),
        p.core_damping, core_velocity, stiffness=p.core_spring_stiffness,
        preload=p.core_spring_preload, compression=core_position))
    cd, rho = p.discharge_coefficient, p.density
    q_x, q_3 = hydraulic_amplifier_flows(
        servo_pressure_x, amplifier_pressure, p_o, p.nozzle_max_gap - core_position,
        p.amplifier_inlet_diameter, p.nozzle_diameter, cd, rho,
        transition_pressure(cd, circle_area(p.amplifier_inlet_diameter), rho,
                            p.dynamic_viscosity / p.density, p.critical_reynolds))
    b.set_rhs("amplifier_pressure", chamber_pressure_rate(
        p.bulk_modulus, p.amplifier_chamber_volume, q_x - q_3))
    return {"inlet_flow": q_x, "nozzle_flow": q_3}


def metering_servo(b: ModelBuilder, pump_pressure, metered_pressure, servo_pressure_x,
                   servo_pressure_r, position, velocity, amplifier: dict) -> dict:
    """The metering valve (orifice, seed eqs 41, 59) on its servo piston: the throttles
    from ``p1`` (eqs 60-63), the chambers ``p_x`` and ``p_R`` (eqs 64-66) and the valve's
    motion with seats at both ends (eqs 67-69). ``amplifier`` is the result of
    :func:`solenoid_and_amplifier` (its inlet draws on ``p_x``). Sets the servo-pressure
    and metering-valve rates.

    Returns
    -------
    dict
        ``metering_area`` [m^2]; ``metered_flow``, ``throttle_x_flow``,
        ``throttle_r_flow``, ``drain_r_flow`` [m^3/s]; ``piston_area`` [m^2].
    """
    p = b.p
    bulk = p.bulk_modulus
    p_1, p_2, p_x, p_r = pump_pressure, metered_pressure, servo_pressure_x, servo_pressure_r
    a_mv = contoured_metering_area(position, p.metering_bore_radius,
                                   p.metering_contour_quadratic, p.metering_contour_linear,
                                   p.metering_contour_end, p.opening_smoothing,
                                   p.metering_minimum_area)
    q_m = fuel_orifice_flow(p, a_mv, p_1 - p_2)
    q_thx = fuel_orifice_flow(p, circle_area(p.servo_throttle_x_diameter), p_1 - p_x)
    q_thr = fuel_orifice_flow(p, circle_area(p.servo_throttle_r_diameter), p_1 - p_r)
    q_th3 = fuel_orifice_flow(p, circle_area(p.servo_drain_throttle_diameter),
                              p_r - p.return_pressure)
    a_piston = circle_area(p.servo_piston_diameter)
    b.set_rhs("servo_pressure_x", chamber_pressure_rate(
        bulk, chamber_volume(p.servo_chamber_volume_x, a_piston, position),
        q_thx - amplifier["inlet_flow"], a_piston * velocity))
    b.set_rhs("servo_pressure_r", chamber_pressure_rate(
        bulk, chamber_volume(p.servo_chamber_volume_r, a_piston, p.metering_stroke - position),
        q_thr - q_th3, -a_piston * velocity))
    b.set_rhs("metering_valve_position", velocity)
    b.set_rhs("metering_valve_velocity", mass_spring_damper_acceleration(
        p.metering_valve_mass,
        (p_x - p_r) * a_piston + (p_1 - p_2) * p.metering_pressure_area
        + seat_forces(p, position, velocity, 0.0, p.metering_stroke),
        p.metering_valve_damping, velocity, stiffness=p.metering_spring_stiffness,
        preload=p.metering_spring_preload, compression=position))
    return {"metering_area": a_mv, "metered_flow": q_m, "throttle_x_flow": q_thx,
            "throttle_r_flow": q_thr, "drain_r_flow": q_th3, "piston_area": a_piston}


def pressure_regulator(b: ModelBuilder, metered_pressure, downstream_pressure,
                       damping_pressure, position, velocity) -> dict:
    """The pressure regulator (pressurizing poppet, seed eqs 51-58): ``p2`` lifts the
    poppet against ``p_b`` and the spring; its damping chamber drains through the damping
    holes (a short tube, eq 54). Sets the poppet and damping-pressure rates.

    Returns
    -------
    dict
        ``regulator_flow`` (``p2 -> p3``) and ``damping_hole_flow`` (``p_b -> p3``)
        [m^3/s], ``seat_area`` [m^2].
    """
    p = b.p
    a_seat = circle_area(p.regulator_seat_diameter)
    q_pr = fuel_orifice_flow(p, conical_poppet_area(position, p.regulator_seat_diameter,
                                                    p.regulator_cone_half_angle,
                                                    p.opening_smoothing),
                             metered_pressure - downstream_pressure)
    q_b = fuel_orifice_flow(p, circle_area(p.damping_hole_diameter),
                            damping_pressure - downstream_pressure,
                            p.short_tube_discharge_coefficient, p.short_tube_critical_reynolds)
    b.set_rhs("regulator_position", velocity)
    b.set_rhs("regulator_velocity", mass_spring_damper_acceleration(
        p.regulator_poppet_mass,
        (metered_pressure - damping_pressure) * a_seat
        + seat_forces(p, position, velocity, 0.0, p.regulator_stroke),
        p.regulator_damping, velocity, stiffness=p.regulator_spring_stiffness,
        preload=p.regulator_cracking_pressure * a_seat, compression=position))
    b.set_rhs("damping_pressure", chamber_pressure_rate(
        p.bulk_modulus, chamber_volume(p.damping_chamber_volume, -a_seat, position), -q_b,
        -a_seat * velocity))
    return {"regulator_flow": q_pr, "damping_hole_flow": q_b, "seat_area": a_seat}


def fuel_nodes(b: ModelBuilder, pump: dict, spill: dict, servo: dict, regulator: dict,
               dprv_position, dprv_velocity, regulator_position, regulator_velocity) -> None:
    """Continuity of the pump-exit node ``p1`` (seed eq 42) and the metered-fuel node
    ``p2`` (eqs 55, 64), whose volumes the DPRV spool and the regulator poppet sweep."""
    p = b.p
    a_spc, a_seat = spill["spool_area"], regulator["seat_area"]
    servo_supply = servo["throttle_x_flow"] + servo["throttle_r_flow"]
    b.set_rhs("pump_pressure", chamber_pressure_rate(
        p.bulk_modulus, chamber_volume(p.pump_chamber_volume, a_spc, dprv_position),
        pump["pump_flow"] - servo["metered_flow"] - spill["spill_flow"]
        - pump["relief_flow"] - servo_supply, a_spc * dprv_velocity))
    b.set_rhs("metered_pressure", chamber_pressure_rate(
        p.bulk_modulus,
        p.metered_chamber_volume - a_spc * dprv_position + a_seat * regulator_position,
        servo["metered_flow"] - regulator["regulator_flow"],
        a_seat * regulator_velocity - a_spc * dprv_velocity))


def lvdt_signal(p, metering_valve_position):
    """LVDT output [V] on the metering valve (seed eq 70): ``k (x_mv - x_0)``."""
    return p.lvdt_gain * (metering_valve_position - p.lvdt_null_position)


def fcu_output_rows(p, pump, spill, servo, amp, reg, q_delivered, x_mv, p_1, p_2, x_pc,
                    x_pr, x_c, p_v, p_x, p_r) -> list:
    """The FCU's outputs as rows ``(name, unit, description, display, scale, expr)``
    (for :func:`plants.output_table.declare_outputs`)."""
    bar, rho = "bar", p.density
    q_m = servo["metered_flow"]
    rows = []
    for key, expr, text in (
            ("metered_flow", q_m, "metered flow Q_m through the metering valve (eq 41)"),
            ("delivered_flow", q_delivered, "flow delivered to the burner manifold")):
        rows += [(key, "m**3/s", text, LPM, 1e-4, expr),
                 (key.replace("_flow", "_mass_flow"), "kg/s",
                  text.replace("flow", "mass flow", 1), "kg/s", 0.1, rho * expr)]
    return rows + [
        ("metering_valve_position", "m", "metering valve stroke", MM, 1e-3, x_mv),
        ("lvdt_signal", "V", "LVDT output on the metering valve (eq 70)", None, 1.0,
         lvdt_signal(p, x_mv)),
        ("pump_pressure", "Pa", "pump exit pressure p1", bar, 1e6, p_1),
        ("metered_pressure", "Pa", "metered fuel pressure p2", bar, 1e6, p_2),
        ("metering_pressure_difference", "Pa", "p1 - p2 across the metering valve", bar,
         1e5, p_1 - p_2),
        ("metering_area", "m**2", "metering valve flow area A_mv (eq 59)", "mm**2", 1e-6,
         servo["metering_area"]),
        ("pump_flow", "m**3/s", "pump delivery Q_1 (eq 38)", LPM, 1e-4, pump["pump_flow"]),
        ("spill_flow", "m**3/s", "DPRV spill p1 -> p_o (eq 39)", LPM, 1e-4,
         spill["spill_flow"]),
        ("relief_flow", "m**3/s", "relief valve p1 -> p_o", LPM, 1e-4, pump["relief_flow"]),
        ("servo_supply_flow", "m**3/s", "servo throttles from p1 (eqs 60-61)", LPM, 1e-5,
         servo["throttle_x_flow"] + servo["throttle_r_flow"]),
        ("servo_drain_flow", "m**3/s", "servo drains to p_o (nozzle eq 48, eq 62)", LPM,
         1e-5, amp["nozzle_flow"] + servo["drain_r_flow"]),
        ("servo_throttle_x_flow", "m**3/s", "throttle p1 -> p_x (eq 60)", LPM, 1e-5,
         servo["throttle_x_flow"]),
        ("servo_throttle_r_flow", "m**3/s", "throttle p1 -> p_R (eq 61)", LPM, 1e-5,
         servo["throttle_r_flow"]),
        ("servo_drain_r_flow", "m**3/s", "throttle p_R -> p_o (eq 62)", LPM, 1e-5,
         servo["drain_r_flow"]),
        ("amplifier_inlet_flow", "m**3/s", "amplifier inlet p_x -> p_v (eq 47)", LPM, 1e-5,
         amp["inlet_flow"]),
        ("nozzle_flow", "m**3/s", "nozzle p_v -> p_o (eq 48)", LPM, 1e-5, amp["nozzle_flow"]),
        ("regulator_flow", "m**3/s", "pressure regulator p2 -> p3 (eq 51)", LPM, 1e-4,
         reg["regulator_flow"]),
        ("damping_hole_flow", "m**3/s", "damping holes p_b -> p3 (eq 54)", LPM, 1e-6,
         reg["damping_hole_flow"]),
        ("dprv_position", "m", "DPRV spool position", MM, 1e-4, x_pc),
        ("regulator_position", "m", "pressure regulator lift", MM, 1e-4, x_pr),
        ("core_position", "m", "solenoid core position", MM, 1e-4, x_c),
        ("amplifier_pressure", "Pa", "amplifier chamber p_v", bar, 1e6, p_v),
        ("servo_pressure_x", "Pa", "servo chamber p_x", bar, 1e6, p_x),
        ("servo_pressure_r", "Pa", "servo chamber p_R", bar, 1e6, p_r),
    ]


def register_plants(register) -> None:
    """Register the shipped FCU parameter set."""
    register("fcu", "fuel control unit (seed sec. 4)", FcuParameters, build_fcu, "fcu.toml")
