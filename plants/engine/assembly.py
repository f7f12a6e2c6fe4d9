"""The engine plant: components assembled into one explicit ODE (seed sec. 3).

Stations (seed numbering): 1 LPC inlet (after the IGV), x LPC exit / HPC inlet, 2a axial
HPC exit, 2 HPC exit / recuperator cold inlet, 3 recuperator cold exit / combustor inlet,
4 combustor exit / HPT inlet (TIT), 5 HPT exit / LPT inlet, 6 = 7 LPT exit / PTS / PT
inlet, 8 PT exit / recuperator hot inlet, 9 exhaust.

States (21): the three spool speeds; the LPC and HPC duct flows (Greitzer inertia);
pressure and temperature of the gas volumes at x, 3, 4 (the combustor), 5, 6 and 8, and
the fuel-air ratio of the products in the combustor and the volumes at 5, 6 and 8.
:func:`engine_equations` declares them and calls one function per component
(:func:`inlet_and_igv` ... :func:`plenums`), each returning its named downstream
quantities; the outputs are the rows of :func:`engine_output_rows`.
Equations and deviations from the seed: ``docs/plants/engine.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from ..elements.smooth import smooth_abs
from ..errors import ParameterError
from ..model import ModelBuilder, Plant, clip_number
from ..output_table import declare_outputs
from ..parameters import ParameterSet, parameter
from ..vanes import intake_air_flow
from .combustor import (
    burning_fraction,
    burnt_fuel_flow,
    combustor_rates,
    dissociation_fraction,
    heat_release,
)
from .compressor import (
    axial_compressor,
    centrifugal_stage,
    duct_flow_rate,
    largest_incidence,
    stall_flow,
    surge_margin_ratio,
)
from .duct import quadratic_pressure_loss, resistance_flow
from .gearbox import gearbox_loss, output_speed, turbine_side_torque
from .load import driven_load_torque
from .performance import (
    air_fuel_ratio,
    shaft_power,
    specific_fuel_consumption,
    thermal_efficiency,
)
from .recuperator import (
    recuperator_cold_outlet_temperature,
    recuperator_heat_flow,
    recuperator_hot_outlet_temperature,
)
from .shaft import friction_torque, spool_acceleration
from .thermo import (
    AIR,
    STOICHIOMETRIC_FUEL_AIR_RATIO,
    SemiPerfectGas,
    burnt_mass_fraction,
    isentropic_efficiency,
    mixture_sensible_enthalpy,
    smooth_floor,
    softplus_floor,
    stagnation_density,
)
from .turbine import stator_area_factor, turbine
from .volume import gas_volume_rates

__all__ = ["EngineParameters", "build_engine", "engine_equations", "LPC_STAGES",
           "HPC_AXIAL_STAGES"]

#: Number of LPC stages (seed sec. 2); structural, so not a parameter.
LPC_STAGES = 5
#: Number of axial HPC stages (seed sec. 2), followed by one radial stage.
HPC_AXIAL_STAGES = 4

DEG = "deg"
RPM = "rpm"

# Design-point station values relative to ambient (from plants.engine.sizing), used only
# as the initial guess of the nominal steady state.
#: states and outputs that are absolute pressures and temperatures (the physical domain)
_ABSOLUTE_PRESSURES = ("lpc_delivery_pressure", "combustor_inlet_pressure", "combustor_pressure",
                       "hpt_exit_pressure", "lpt_exit_pressure", "pt_exit_pressure", "p1", "px",
                       "p2", "p3", "p4", "p5", "p6", "p8")
_ABSOLUTE_TEMPERATURES = ("turbine_inlet_temperature", "lpc_delivery_temperature",
                          "combustor_inlet_temperature", "hpt_exit_temperature",
                          "lpt_exit_temperature", "pt_exit_temperature", "tit", "T1", "Tx",
                          "T2", "T3", "T5", "T6", "T8", "T9")

#: Heat per kg of fuel that takes the stoichiometric products from 298.15 K to 2000 K
#: [J/kg] (the smallest heating value the model accepts).
_STOICHIOMETRIC_HEAT_TO_2000K = float(
    (1.0 + STOICHIOMETRIC_FUEL_AIR_RATIO) / STOICHIOMETRIC_FUEL_AIR_RATIO
    * mixture_sensible_enthalpy(2000.0, STOICHIOMETRIC_FUEL_AIR_RATIO))

_GUESS = {"px": 3.663, "p3": 13.924, "p4": 13.367, "p5": 6.229, "p6": 3.636, "p8": 1.0417,
          "T4": 1463.15, "Tx": 452.7, "T3": 803.7, "T5": 1238.4, "T6": 1102.8, "T8": 880.2,
          "far": 0.01968}


@dataclass(frozen=True, kw_only=True)
class EngineParameters(ParameterSet):
    """Parameters of the turboshaft engine (seed sec. 3). Angles from tangential unless
    said otherwise; values and provenance in ``plants/data/engine.toml``."""

    # gas and fuel
    # (air and combustion gas: plants.engine.thermo, NASA polynomials, no parameters)
    fuel_heating_value: float = parameter("J/kg", "fuel lower heating value H_u",
                                          display="MJ/kg", positive=True)
    combustion_efficiency: float = parameter("", "eta_cc (eq 17)", low=0.0, low_open=True,
                                             high=1.0)
    stoichiometric_air_fuel_ratio: float = parameter("", "air-fuel ratio of complete "
                                                     "combustion (caps the heat release)",
                                                     positive=True)
    intake_pressure_recovery: float = parameter("", "p_1 / p_ambient", low=0.0,
                                                low_open=True, high=1.0)
    # nominal inputs (design point)
    ambient_pressure_nominal: float = parameter("Pa", "nominal ambient pressure",
                                                display="kPa", positive=True)
    ambient_temperature_nominal: float = parameter("K", "nominal ambient temperature",
                                                   positive=True)
    fuel_flow_nominal: float = parameter("kg/s", "design fuel flow", display="kg/h",
                                         positive=True)
    igv_angle_nominal: float = parameter("rad", "design IGV swirl angle (from axial)",
                                         display=DEG)
    pts_angle_nominal: float = parameter("rad", "design PTS stagger change", display=DEG)
    load_torque_nominal: float = parameter("N*m", "design output-shaft load torque",
                                           low=0.0)
    # ground idle (linearize.ground_idle)
    hp_speed_idle: float = parameter("rad/s", "HP speed at ground idle", display=RPM,
                                     positive=True)
    pt_speed_idle: float = parameter("rad/s", "PT speed at ground idle", display=RPM,
                                     positive=True)
    # LPC (5 axial stages)
    lpc_mean_radius: float = parameter("m", "LPC mean radius", display="mm", positive=True)
    lpc_inlet_area: float = parameter("m**2", "LPC first-stage annulus area",
                                      display="cm**2", positive=True)
    lpc_area_contraction: float = parameter("", "LPC stage-to-stage area ratio",
                                            positive=True, high=1.0)
    lpc_rotor_inlet_angle: float = parameter("rad", "LPC rotor inlet metal angle beta_1",
                                             display=DEG, positive=True, high=math.pi)
    lpc_rotor_outlet_angle: float = parameter("rad", "LPC rotor outlet metal angle beta_2",
                                              display=DEG, positive=True, high=math.pi)
    lpc_stator_inlet_angle: float = parameter("rad", "LPC stator inlet metal angle alpha_2",
                                              display=DEG, positive=True, high=math.pi)
    lpc_stator_outlet_angle: float = parameter("rad", "LPC stator exit angle alpha_3",
                                               display=DEG, positive=True, high=math.pi)
    lpc_stator1_gang_ratio: float = parameter("", "LPC first stator row's stagger change "
                                              "per IGV angle change (ganged variable "
                                              "stator)", low=0.0, high=2.0)
    lpc_stator2_gang_ratio: float = parameter("", "LPC second stator row's stagger change "
                                              "per IGV angle change (ganged variable "
                                              "stator)", low=0.0, high=2.0)
    lpc_work_done_factor: float = parameter("", "LPC work-done factor lambda (eq 7)",
                                            positive=True, high=1.0)
    lpc_stage_efficiency: float = parameter("", "LPC stage efficiency eta_s (eq 7)",
                                            positive=True, high=1.0)
    lpc_friction_group: float = parameter("", "LPC friction group C_h L / (2 D) (eq 5)",
                                          low=0.0)
    lpc_duct_area_over_length: float = parameter("m", "LPC duct A/L (flow inertia)",
                                                 positive=True)
    # HPC: 4 axial stages
    hpc_mean_radius: float = parameter("m", "axial HPC mean radius", display="mm",
                                       positive=True)
    hpc_inlet_area: float = parameter("m**2", "axial HPC first-stage annulus area",
                                      display="cm**2", positive=True)
    hpc_area_contraction: float = parameter("", "axial HPC stage-to-stage area ratio",
                                            positive=True, high=1.0)
    hpc_rotor_inlet_angle: float = parameter("rad", "HPC rotor inlet metal angle",
                                             display=DEG, positive=True, high=math.pi)
    hpc_rotor_outlet_angle: float = parameter("rad", "HPC rotor outlet metal angle",
                                              display=DEG, positive=True, high=math.pi)
    hpc_stator_inlet_angle: float = parameter("rad", "HPC stator inlet metal angle",
                                              display=DEG, positive=True, high=math.pi)
    hpc_stator_outlet_angle: float = parameter("rad", "HPC stator exit angle (also HPC "
                                               "inlet guide and impeller inlet)", display=DEG,
                                               positive=True, high=math.pi)
    hpc_work_done_factor: float = parameter("", "HPC work-done factor lambda (eq 10)",
                                            positive=True, high=1.0)
    hpc_stage_efficiency: float = parameter("", "HPC stage efficiency eta_s (eq 10)",
                                            positive=True, high=1.0)
    hpc_friction_group: float = parameter("", "HPC friction group (eq 5)", low=0.0)
    hpc_duct_area_over_length: float = parameter("m", "HPC duct A/L (flow inertia)",
                                                 positive=True)
    reverse_flow_cutoff: float = parameter("kg/s", "duct flow below which a decelerating "
                                           "pressure stops acting (no reverse flow)",
                                           positive=True)
    # HPC: radial stage
    radial_inlet_radius: float = parameter("m", "impeller inducer mean radius r_1",
                                           display="mm", positive=True)
    radial_tip_radius: float = parameter("m", "impeller tip radius r_2", display="mm",
                                         positive=True)
    radial_inlet_area: float = parameter("m**2", "inducer flow area", display="cm**2",
                                         positive=True)
    radial_diffuser_area: float = parameter("m**2", "effective diffuser inlet area",
                                            display="cm**2", positive=True)
    radial_inducer_angle: float = parameter("rad", "inducer metal angle beta_1",
                                            display=DEG, positive=True, high=math.pi)
    radial_diffuser_angle: float = parameter("rad", "diffuser vane angle alpha_2",
                                             display=DEG, positive=True, high=math.pi)
    radial_slip_factor: float = parameter("", "slip factor sigma (eq 4)", positive=True,
                                          high=1.0)
    radial_stage_efficiency: float = parameter("", "radial stage efficiency eta_s (eq 11)",
                                               positive=True, high=1.0)
    radial_friction_group: float = parameter("", "radial friction group (eq 5)", low=0.0)
    # recuperator, liner, exhaust
    recuperator_effectiveness: float = parameter("", "recuperator effectiveness",
                                                 low=0.0, high=1.0, high_open=True)
    recuperator_cold_loss_factor: float = parameter("1/m**4", "cold-side loss zeta "
                                                    "(dp = zeta mdot^2 / rho, eq 18)",
                                                    low=0.0)
    combustor_liner_area: float = parameter("m**2", "liner effective flow area (eq 19)",
                                            display="cm**2", positive=True)
    exhaust_area: float = parameter("m**2", "hot side + exhaust effective area (eq 30)",
                                    display="cm**2", positive=True)
    flow_transition_pressure: float = parameter("Pa", "laminar region of the loss laws",
                                                positive=True)
    flow_smoothing: float = parameter("kg/s", "smoothing of |mdot| in loss laws",
                                      positive=True)
    # volumes
    interstage_volume: float = parameter("m**3", "LPC-HPC duct volume", display="L",
                                         positive=True)
    recuperator_cold_volume: float = parameter("m**3", "HPC diffuser + recuperator cold "
                                               "side volume", display="L", positive=True)
    combustor_volume: float = parameter("m**3", "combustor volume", display="L",
                                        positive=True)
    hpt_exit_volume: float = parameter("m**3", "HPT-LPT duct volume", display="L",
                                       positive=True)
    lpt_exit_volume: float = parameter("m**3", "LPT-PT duct volume", display="L",
                                       positive=True)
    exhaust_volume: float = parameter("m**3", "PT exit + recuperator hot side volume",
                                      display="L", positive=True)
    # turbines
    hpt_flow_capacity: float = parameter("kg*K**0.5/(s*Pa)", "HPT flow capacity K",
                                         positive=True)
    hpt_peak_efficiency: float = parameter("", "HPT peak efficiency", positive=True,
                                           high=1.0)
    hpt_mean_radius: float = parameter("m", "HPT mean radius", display="mm", positive=True)
    hpt_design_velocity_ratio: float = parameter("", "HPT U/C0 of peak efficiency",
                                                 positive=True)
    lpt_flow_capacity: float = parameter("kg*K**0.5/(s*Pa)", "LPT flow capacity K",
                                         positive=True)
    lpt_peak_efficiency: float = parameter("", "LPT peak efficiency", positive=True,
                                           high=1.0)
    lpt_mean_radius: float = parameter("m", "LPT mean radius", display="mm", positive=True)
    lpt_design_velocity_ratio: float = parameter("", "LPT U/C0 of peak efficiency",
                                                 positive=True)
    pt_flow_capacity: float = parameter("kg*K**0.5/(s*Pa)", "PT flow capacity at design "
                                        "stator", positive=True)
    pt_peak_efficiency: float = parameter("", "PT peak efficiency", positive=True, high=1.0)
    pt_mean_radius: float = parameter("m", "PT mean radius", display="mm", positive=True)
    pt_design_velocity_ratio: float = parameter("", "PT stage U/C0 of peak efficiency",
                                                positive=True)
    pt_stages: float = parameter("", "PT stages (seed sec. 2: two)", low=1.0)
    pts_exit_angle: float = parameter("rad", "PTS exit angle at design (from tangential)",
                                      display=DEG, positive=True, high=math.pi / 2)
    pts_efficiency_penalty: float = parameter("1/rad**2", "PT efficiency loss per "
                                              "stagger change squared", low=0.0)
    turbine_flow_smoothing: float = parameter("", "epsilon of the ellipse law near pi = 1",
                                              positive=True)
    # spools and gearbox
    lp_inertia: float = parameter("kg*m**2", "LP spool inertia j (eq 28)", positive=True)
    hp_inertia: float = parameter("kg*m**2", "HP spool inertia j (eq 26)", positive=True)
    pt_inertia: float = parameter("kg*m**2", "PT rotor + RGB inertia at PT speed",
                                  positive=True)
    lp_friction: float = parameter("N*m*s/rad", "LP bearing loss f (eq 28)", low=0.0)
    hp_friction: float = parameter("N*m*s/rad", "HP bearing loss f (eq 26)", low=0.0)
    pt_friction: float = parameter("N*m*s/rad", "PT bearing loss", low=0.0)
    gear_ratio: float = parameter("", "RGB reduction ratio PT / output", positive=True)
    gearbox_efficiency: float = parameter("", "RGB efficiency", positive=True, high=1.0)
    load_inertia: float = parameter("kg*m**2", "driven load inertia at the output shaft",
                                    low=0.0)
    load_speed_coefficient: float = parameter("N*m*s/rad", "load torque per output speed "
                                              "(0: pure torque load)", low=0.0)
    drivetrain_torque_constant: float = parameter("N*m", "drivetrain load a (G = a + b w + "
                                                  "c w^2 at full demand)", low=0.0)
    drivetrain_torque_linear: float = parameter(
        "N*m*s/rad", "drivetrain load b", low=0.0, high=100.0,
        range_reason="100 N m s/rad absorbs 9 times the rated torque at rated speed")
    drivetrain_torque_quadratic: float = parameter(
        "N*m*s**2/rad**2", "drivetrain load c", low=0.0, high=1.0,
        range_reason="1 N m s^2/rad^2 absorbs 28 times the rated torque at rated speed")
    load_standstill_speed: float = parameter("rad/s", "output speed w_0 below which a load "
                                             "fades (one-way: tanh(w / w_0))", display=RPM,
                                             positive=True)
    # combustion limits
    flameout_fuel_air_ratio: float = parameter("", "lean extinction fuel-air ratio "
                                               "(overall, combustor)", positive=True)
    flameout_band: float = parameter("", "width of the flameout step in fuel-air ratio",
                                     positive=True)
    # limits (flags)
    tit_limit: float = parameter("K", "maximum TIT (seed sec. 3.8: 2200 K)", positive=True)
    incidence_limit: float = parameter("rad", "|incidence| the loss model covers",
                                       display=DEG, positive=True)
    stall_incidence: float = parameter("rad", "rotor incidence at which a stage stalls "
                                       "(the surge line)", display=DEG, positive=True)
    hp_speed_limit: float = parameter("rad/s", "HP overspeed limit", display=RPM,
                                      positive=True)
    pt_speed_limit: float = parameter("rad/s", "PT overspeed limit", display=RPM,
                                      positive=True)

    def _check_consistency(self, source):
        if self.radial_tip_radius <= self.radial_inlet_radius:
            raise ParameterError(f"{source}: key 'radial_tip_radius' must exceed "
                                 f"'radial_inlet_radius'")
        if self.fuel_heating_value <= _STOICHIOMETRIC_HEAT_TO_2000K:
            raise ParameterError(f"{source}: key 'fuel_heating_value' is too small for "
                                 f"combustion to 2000 K")


def build_engine(params: EngineParameters, name: str = "engine") -> Plant:
    """Assemble the stand-alone engine plant.

    Inputs: ``fuel_flow`` [kg/s], ``igv_angle`` [rad], ``pts_angle`` [rad],
    ``load_torque`` [N m] on the output shaft, ``ambient_pressure`` [Pa],
    ``ambient_temperature`` [K]. Equations in :func:`engine_equations`.
    """
    b = ModelBuilder(name, params, "free-power-turbine turboshaft engine (seed sec. 3)")
    n = params
    # fuel up to five times the design flow (far past the TIT limit)
    fuel = b.input("fuel_flow", "kg/s", "fuel mass flow into the combustor",
                   nominal=n.fuel_flow_nominal, scale=0.05, display="kg/h", low=0.0,
                   high=5.0 * n.fuel_flow_nominal)
    igv = b.input("igv_angle", "rad", "IGV swirl angle (from axial, + = with rotation)",
                  nominal=n.igv_angle_nominal, scale=0.1, display=DEG,
                  low=math.radians(-5.0), high=math.radians(35.0))
    pts = b.input("pts_angle", "rad", "PTS stagger change from design (+ opens)",
                  nominal=n.pts_angle_nominal, scale=0.1, display=DEG,
                  low=math.radians(-20.0), high=math.radians(20.0))
    load, p_amb, t_amb = load_and_ambient_inputs(b, n)
    demand = load_demand_input(b)
    engine_equations(b, fuel, igv, pts, load, p_amb, t_amb, load_demand=demand)
    return b.build(rebuild=lambda prm: build_engine(prm, name))


def load_and_ambient_inputs(b: ModelBuilder, n):
    """Declare the inputs every plant with this engine has: load torque and ambient
    pressure and temperature (nominal values from the engine parameters ``n``)."""
    # load up to five times the design torque (at least 5 kN m; the gearbox's rating is
    # below it); the
    # ambient ranges are the engine's flight envelope
    load = b.input("load_torque", "N*m", "load torque on the output shaft",
                   nominal=n.load_torque_nominal, scale=1000.0, low=0.0,
                   high=5.0 * clip_number(n.load_torque_nominal, 1000.0))
    p_amb = b.input("ambient_pressure", "Pa", "ambient pressure",
                    nominal=n.ambient_pressure_nominal, scale=1e5, display="kPa",
                    low=5e4, high=1.1e5)
    t_amb = b.input("ambient_temperature", "K", "ambient temperature",
                    nominal=n.ambient_temperature_nominal, scale=100.0,
                    low=230.0, high=330.0)
    return load, p_amb, t_amb


def load_demand_input(b: ModelBuilder):
    """Declare ``load_demand`` [-], the vehicle drivetrain's demand 0..1.2 (nominal 0: the
    constant ``load_torque`` alone, the dynamometer of the calibration)."""
    return b.input("load_demand", "", "drivetrain load demand (1: the drivetrain "
                   "characteristic, which absorbs rated power at rated output speed)",
                   nominal=0.0, scale=1.0, low=0.0, high=1.2)


def engine_equations(b: ModelBuilder, fuel_flow, igv_angle, pts_angle, load_torque,
                     ambient_pressure, ambient_temperature, load_demand=0.0) -> dict:
    """Declare the engine's 21 states, right-hand sides and outputs on builder ``b``.

    The arguments are expressions: the stand-alone plant passes its inputs, the coupled
    turboshaft the EHSA vane angles. ``fuel_flow`` may also be a callable that receives
    the engine's own signals (``{"combustor_pressure", "hp_speed", ...}``) and returns
    the fuel flow expression: the coupled plant's fuel nozzles deliver against the
    combustor pressure, a state declared here. Returns the named
    expressions other subsystems use: ``hp_speed`` (drives the FCU pump through the AGB),
    ``combustor_pressure`` (the FCU's downstream pressure), ``pt_speed``,
    ``output_speed``, ``tit``, ``shaft_power``.

    The physics is in the component functions it calls, from intake to exhaust; each
    sets the right-hand sides of its own states and returns its named quantities.
    """
    p = b.p
    n = b.params
    pa0 = n.ambient_pressure_nominal
    rpm = math.pi / 30.0

    # ----------------------------------------------------------------- states
    w_lp = b.state("lp_speed", "rad/s", "LP spool speed (LPC-LPT)", scale=3000.0,
                   nominal=33000 * rpm, display=RPM, low=0.0)
    w_hp = b.state("hp_speed", "rad/s", "HP spool speed (HPC-HPT)", scale=4000.0,
                   nominal=44500 * rpm, display=RPM, low=0.0)
    w_pt = b.state("pt_speed", "rad/s", "power turbine speed", scale=2000.0,
                   nominal=22500 * rpm, display=RPM, low=0.0)
    m_lpc = b.state("lpc_flow", "kg/s", "air flow through the LPC duct", scale=4.0,
                    nominal=3.70)
    m_hpc = b.state("hpc_flow", "kg/s", "air flow through the HPC duct", scale=4.0,
                    nominal=3.70)
    p_x = b.state("lpc_delivery_pressure", "Pa", "LPC exit plenum pressure (station x)",
                  scale=3e5, nominal=_GUESS["px"] * pa0, display="bar", low=0.0)
    p_3 = b.state("combustor_inlet_pressure", "Pa", "recuperator cold exit pressure "
                  "(station 3)", scale=1e6, nominal=_GUESS["p3"] * pa0, display="bar",
                  low=0.0)
    p_4 = b.state("combustor_pressure", "Pa", "combustor gas pressure (station 4)",
                  scale=1e6, nominal=_GUESS["p4"] * pa0, display="bar", low=0.0)
    t_4 = b.state("turbine_inlet_temperature", "K", "combustor gas temperature = TIT "
                  "(station 4)", scale=1000.0, nominal=_GUESS["T4"], low=0.0)
    p_5 = b.state("hpt_exit_pressure", "Pa", "HPT-LPT plenum pressure (station 5)",
                  scale=5e5, nominal=_GUESS["p5"] * pa0, display="bar", low=0.0)
    p_6 = b.state("lpt_exit_pressure", "Pa", "LPT-PT plenum pressure (stations 6-7)",
                  scale=3e5, nominal=_GUESS["p6"] * pa0, display="bar", low=0.0)
    p_8 = b.state("pt_exit_pressure", "Pa", "PT exit plenum pressure (station 8)",
                  scale=1e5, nominal=_GUESS["p8"] * pa0, display="bar", low=0.0)
    # the volumes' energy and composition (volume.gas_volume_rates): the gas temperature
    # of each plenum and the products' fuel-air ratio from the combustor to the exhaust
    t_x = b.state("lpc_delivery_temperature", "K", "LPC exit plenum gas temperature "
                  "(station x)", scale=500.0, nominal=_GUESS["Tx"], low=0.0)
    t_3 = b.state("combustor_inlet_temperature", "K", "station-3 plenum gas temperature "
                  "(recuperator cold exit, combustor inlet)", scale=1000.0,
                  nominal=_GUESS["T3"], low=0.0)
    f_4 = b.state("combustor_products_fuel_air_ratio", "", "fuel-air ratio of the "
                  "combustor gas (station 4)", scale=0.02, nominal=_GUESS["far"])
    t_5 = b.state("hpt_exit_temperature", "K", "HPT-LPT plenum gas temperature "
                  "(station 5)", scale=1000.0, nominal=_GUESS["T5"], low=0.0)
    f_5 = b.state("hpt_exit_fuel_air_ratio", "", "fuel-air ratio of the HPT-LPT plenum "
                  "gas (station 5)", scale=0.02, nominal=_GUESS["far"])
    t_6 = b.state("lpt_exit_temperature", "K", "LPT-PT plenum gas temperature "
                  "(stations 6-7)", scale=1000.0, nominal=_GUESS["T6"], low=0.0)
    f_6 = b.state("lpt_exit_fuel_air_ratio", "", "fuel-air ratio of the LPT-PT plenum gas "
                  "(stations 6-7)", scale=0.02, nominal=_GUESS["far"])
    t_8 = b.state("pt_exit_temperature", "K", "PT exit plenum gas temperature "
                  "(station 8)", scale=1000.0, nominal=_GUESS["T8"], low=0.0)
    f_8 = b.state("pt_exit_fuel_air_ratio", "", "fuel-air ratio of the PT exit plenum gas "
                  "(station 8)", scale=0.02, nominal=_GUESS["far"])
    b.domain("lp_speed", "hp_speed", "pt_speed", low=0.0,
             reason="a spool does not turn backwards")
    b.domain(*_ABSOLUTE_PRESSURES, low=0.0, reason="absolute pressure")
    b.domain(*_ABSOLUTE_TEMPERATURES, low=0.0, reason="absolute temperature")
    b.domain("turbine_inlet_temperature", high=3000.0, reason="above the stoichiometric "
             "flame temperature of kerosene in air (about 2,400 K): no combustion reaches it")

    if callable(fuel_flow):
        fuel_flow = fuel_flow({"combustor_pressure": p_4, "hp_speed": w_hp,
                               "lp_speed": w_lp, "pt_speed": w_pt})

    gas = gas_properties(f_4, f_5, f_6, f_8)
    px_, p3_, p4_, p5_, p6_, p8_ = (guarded_pressure(v)
                                    for v in (p_x, p_3, p_4, p_5, p_6, p_8))
    t4_ = guarded_temperature(t_4)
    volumes = {"x": (p_x, t_x, None), "3": (p_3, t_3, None), "5": (p_5, t_5, f_5),
               "6": (p_6, t_6, f_6), "8": (p_8, t_8, f_8)}

    # components from intake to exhaust; each returns its named downstream quantities;
    # each takes its inlet gas at the state of the volume upstream
    inlet = inlet_and_igv(p, igv_angle, ambient_pressure, ambient_temperature)
    lpc = low_pressure_compressor(b, gas, inlet, w_lp, m_lpc, p_x)
    hpc = high_pressure_compressor(b, gas, guarded_temperature(t_x), w_hp, m_hpc, px_, p_3)
    hpt = high_pressure_turbine(p, gas.combustor, w_hp, p4_, t4_, p5_)
    lpt = low_pressure_turbine(p, gas.hpt_exit, w_lp, p5_, guarded_temperature(t_5), p6_)
    pt = power_turbine_and_stator(p, gas.lpt_exit, w_pt, p6_, guarded_temperature(t_6), p8_,
                                  pts_angle)
    rec = recuperator_and_exhaust(p, gas, m_hpc, hpc["T_2"], guarded_temperature(t_8), p8_,
                                  inlet["p_ambient"])
    comb = combustor(b, gas, fuel_flow, p3_, t_3, p4_, t4_, f_4, hpt["flow"])
    gear = gearbox_and_load(p, w_pt, load_torque, load_demand)
    spools(b, w_lp, w_hp, w_pt, lpc, hpc, hpt, lpt, pt, gear)
    plenums(b, gas, volumes, m_lpc, m_hpc, lpc, rec, comb, hpt, lpt, pt)

    stations = {"p_x": p_x, "p_3": p_3, "p_4": p_4, "p_5": p_5, "p_6": p_6, "p_8": p_8,
                "T_4": t_4}
    power = shaft_power(gear["output_torque"], gear["output_speed"])
    declare_outputs(b, engine_output_rows(p, gas, (w_lp, w_hp, w_pt), (m_lpc, m_hpc),
                                          stations, fuel_flow, power, inlet, lpc, hpc, hpt,
                                          lpt, pt, rec, comb, gear))
    declare_outputs(b, corrected_output_rows(inlet, w_lp, w_hp, w_pt, m_lpc, fuel_flow, power, t_4))
    declare_rated_values(b, n, rpm)
    return {"hp_speed": w_hp, "lp_speed": w_lp, "pt_speed": w_pt,
            "output_speed": gear["output_speed"], "combustor_pressure": p_4, "tit": t_4,
            "shaft_power": power, "air_flow": m_lpc}


def declare_rated_values(b: ModelBuilder, n, rpm) -> None:
    """The rated values (ISA sea level, the calibration's design point) of the spool
    speeds, the output speed, shaft power and fuel flow: ``shaft_power=70 %`` on the
    command line is 70 % of 1118.5 kW. ``n`` are the numeric parameters."""
    rated_output_speed = 22500 * rpm / n.gear_ratio
    for name, value in (("lp_speed", 33000 * rpm), ("hp_speed", 44500 * rpm),
                        ("pt_speed", 22500 * rpm), ("output_speed", rated_output_speed),
                        ("shaft_power", n.load_torque_nominal * rated_output_speed),
                        ("fuel_flow", n.fuel_flow_nominal)):
        b.set_rated(name, value)


# ------------------------------------------------------------------------ components
@dataclass(frozen=True)
class GasProperties:
    """The gases of the engine (:class:`~plants.engine.thermo.SemiPerfectGas`): dry
    ``air`` (intake to combustor inlet) and the combustion products in the combustor
    (``combustor``, also ``products``) and in the volumes at stations 5 (``hpt_exit``), 6
    (``lpt_exit``) and 8 (``pt_exit``), each at its fuel-air ratio state (``fars``, the
    same order); ``R`` the gas constant of air [J/(kg K)]."""

    air: object
    combustor: object
    hpt_exit: object
    lpt_exit: object
    pt_exit: object
    fars: tuple

    @property
    def R(self):
        return self.air.R

    @property
    def products(self):
        return self.combustor

    @property
    def far(self):
        return self.fars[0]


def gas_properties(*fars) -> GasProperties:
    """Air and the combustion products at the fuel-air ratios ``fars`` of the combustor
    and the volumes at 5, 6 and 8 (symbolic or numeric)."""
    return GasProperties(AIR, *(SemiPerfectGas(f) for f in fars), tuple(fars))


def guarded_pressure(v):
    """``v`` [Pa] floored smoothly at 1 kPa (width 100 Pa): the copy of a pressure that
    enters powers, roots and divisions (exact inside the modelled range)."""
    return smooth_floor(v, 1000.0, 100.0)


def guarded_temperature(v):
    """``v`` [K] floored smoothly at 100 K (width 1 K) by
    :func:`~plants.engine.thermo.softplus_floor`: exact to machine precision above
    140 K, so the guard adds no energy to a steady state (the ``smooth_floor`` form's
    ``eps^2 / (4 (T - 100 K))``, 1e-3 K at 340 K, left the first law at ground idle
    2e-5 of the fuel heat off)."""
    return softplus_floor(v, 100.0, 1.0)


def inlet_and_igv(p, igv_angle, ambient_pressure, ambient_temperature) -> dict:
    """Intake and IGV: the LPC inlet total state (station 1) and the flow angle.

    ``p_1 = sigma_in p_amb``, ``T_1 = T_amb``; the IGV swirl ``theta`` (from axial) sets
    the flow angle from tangential ``alpha_1 = pi/2 - theta`` (seed sec. 5.1). The first
    two LPC stator rows are on the IGV's unison ring (variable stators, as the IGV and
    first two stator rows of the T700 turboshaft): each turns by its gang ratio times
    ``theta - theta_nominal`` (``stator_stagger``; zero at the design IGV angle).

    Returns
    -------
    dict
        ``p_1`` [Pa], ``T_1`` [K], ``alpha_1`` [rad], ``p_ambient`` (guarded) [Pa],
        ``stator_stagger`` (the two ganged rows' stagger changes) [rad].
    """
    pamb_ = guarded_pressure(ambient_pressure)
    return {"p_1": p.intake_pressure_recovery * pamb_,
            "T_1": guarded_temperature(ambient_temperature),
            "alpha_1": ca.pi / 2 - igv_angle, "p_ambient": pamb_,
            "stator_stagger": (p.lpc_stator1_gang_ratio * (igv_angle - p.igv_angle_nominal),
                               p.lpc_stator2_gang_ratio * (igv_angle - p.igv_angle_nominal))}


def low_pressure_compressor(b: ModelBuilder, gas: GasProperties, inlet: dict, lp_speed,
                            lpc_flow, lpc_delivery_pressure) -> dict:
    """The LPC: ``LPC_STAGES`` stacked axial stages (seed eqs 1-9) and its duct
    momentum (sets ``d lpc_flow/dt``); also eq 71, the flow of zero first-rotor incidence.

    Returns
    -------
    dict
        The :func:`~plants.engine.compressor.axial_compressor` result plus ``T_x``
        (the guarded exit temperature, station x), ``zero_incidence_flow`` [kg/s] and
        ``at_flow`` (``m -> `` the same characteristic at flow ``m``, same speed and inlet
        state: for the surge line).
    """
    p = b.p

    def at_flow(flow):
        return axial_compressor(
            flow, lp_speed, inlet["p_1"], inlet["T_1"], inlet["alpha_1"], stages=LPC_STAGES,
            mean_radius=p.lpc_mean_radius,
            first_area=p.lpc_inlet_area, contraction=p.lpc_area_contraction,
            rotor_inlet_angle=p.lpc_rotor_inlet_angle,
            rotor_outlet_angle=p.lpc_rotor_outlet_angle,
            stator_inlet_angle=p.lpc_stator_inlet_angle,
            stator_outlet_angle=p.lpc_stator_outlet_angle,
            work_done_factor=p.lpc_work_done_factor, stage_efficiency=p.lpc_stage_efficiency,
            friction_group=p.lpc_friction_group, gas=gas.air,
            stator_stagger=inlet["stator_stagger"])

    lpc = at_flow(lpc_flow)
    zero_incidence_flow = intake_air_flow(
        lp_speed, p.lpc_mean_radius, stagnation_density(inlet["p_1"], inlet["T_1"], gas.R),
        p.lpc_inlet_area, inlet["alpha_1"], p.lpc_rotor_inlet_angle)
    b.set_rhs("lpc_flow", duct_flow_rate(p.lpc_duct_area_over_length, lpc["p_out"],
                                         lpc_delivery_pressure, lpc_flow,
                                         p.reverse_flow_cutoff))
    return dict(lpc, T_x=guarded_temperature(lpc["T_out"]),
                zero_incidence_flow=zero_incidence_flow, at_flow=at_flow)


def high_pressure_compressor(b: ModelBuilder, gas: GasProperties, T_x, hp_speed, hpc_flow,
                             lpc_delivery_pressure, combustor_inlet_pressure) -> dict:
    """The HPC: ``HPC_AXIAL_STAGES`` axial stages and the radial stage (seed eqs 10-15),
    and the momentum of its duct, which runs through the recuperator cold side (loss of
    eq 18) to station 3 (sets ``d hpc_flow/dt``).

    ``lpc_delivery_pressure`` is the guarded station-x pressure.

    Returns
    -------
    dict
        ``axial``, ``radial`` (the stage-group results), ``p_2`` [Pa], ``T_2`` (guarded)
        [K], ``pressure_ratio`` (``p_2 / p_x``), ``torque`` [N m], ``efficiency``
        (eqs 12, 14, :func:`~plants.engine.thermo.isentropic_efficiency`),
        ``incidences`` (axial rotors and the radial inducer, front to rear) [rad] and
        ``at_flow`` (``m -> `` the characteristic at flow ``m``: ``pressure_ratio``,
        ``incidences``; for the surge line).
    """
    p = b.p

    def at_flow(flow):
        hpca = axial_compressor(
            flow, hp_speed, lpc_delivery_pressure, T_x, p.hpc_stator_outlet_angle,
            stages=HPC_AXIAL_STAGES,
            mean_radius=p.hpc_mean_radius, first_area=p.hpc_inlet_area,
            contraction=p.hpc_area_contraction, rotor_inlet_angle=p.hpc_rotor_inlet_angle,
            rotor_outlet_angle=p.hpc_rotor_outlet_angle,
            stator_inlet_angle=p.hpc_stator_inlet_angle,
            stator_outlet_angle=p.hpc_stator_outlet_angle,
            work_done_factor=p.hpc_work_done_factor, stage_efficiency=p.hpc_stage_efficiency,
            friction_group=p.hpc_friction_group, gas=gas.air)
        rad = centrifugal_stage(
            flow, hp_speed, hpca["p_out"], guarded_temperature(hpca["T_out"]),
            p.hpc_stator_outlet_angle,
            inlet_radius=p.radial_inlet_radius, tip_radius=p.radial_tip_radius,
            inlet_area=p.radial_inlet_area, diffuser_area=p.radial_diffuser_area,
            inducer_angle=p.radial_inducer_angle, diffuser_angle=p.radial_diffuser_angle,
            slip_factor=p.radial_slip_factor, stage_efficiency=p.radial_stage_efficiency,
            friction_group=p.radial_friction_group, gas=gas.air)
        return {"axial": hpca, "radial": rad,
                "pressure_ratio": rad["p_out"] / lpc_delivery_pressure,
                "incidences": hpca["incidences"] + [rad["incidence"]]}

    char = at_flow(hpc_flow)
    hpca, rad = char["axial"], char["radial"]
    p_2, t_2 = rad["p_out"], guarded_temperature(rad["T_out"])
    pressure_ratio = char["pressure_ratio"]
    dp_cold = quadratic_pressure_loss(p.recuperator_cold_loss_factor, hpc_flow,
                                      stagnation_density(p_2, t_2, gas.R), p.flow_smoothing)
    b.set_rhs("hpc_flow", duct_flow_rate(p.hpc_duct_area_over_length, p_2 - dp_cold,
                                         combustor_inlet_pressure, hpc_flow,
                                         p.reverse_flow_cutoff))
    return {"axial": hpca, "radial": rad, "p_2": p_2, "T_2": t_2,
            "pressure_ratio": pressure_ratio, "torque": hpca["torque"] + rad["torque"],
            "incidences": char["incidences"], "at_flow": at_flow,
            "efficiency": isentropic_efficiency(gas.air, T_x, pressure_ratio,
                                                hpca["work"] + rad["work"])}


def high_pressure_turbine(p, gas, hp_speed, p_4, T_4, p_5) -> dict:
    """The HPT (one stage) between the combustor (station 4) and station 5 (guarded
    pressures and temperature), on the combustor's ``gas``. Returns the
    :func:`~plants.engine.turbine.turbine` result plus ``T_exit``, its guarded exit
    temperature ``T_5``, and ``h_exit``, the exit gas's sensible enthalpy [J/kg]."""
    hpt = turbine(p.hpt_flow_capacity, hp_speed, p_4, T_4, p_5, mean_radius=p.hpt_mean_radius,
                  peak_efficiency=p.hpt_peak_efficiency,
                  design_velocity_ratio=p.hpt_design_velocity_ratio, stages=1.0,
                  gas=gas, smoothing=p.turbine_flow_smoothing)
    return dict(hpt, T_exit=guarded_temperature(hpt["T_out"]), h_exit=gas.enthalpy(hpt["T_out"]))


def low_pressure_turbine(p, gas, lp_speed, p_5, T_5, p_6) -> dict:
    """The LPT (one stage) between stations 5 and 6 on the station-5 ``gas``, as
    :func:`high_pressure_turbine`; ``T_exit`` is ``T_6 = T_7`` (no temperature drop
    across the PTS, seed sec. 3.6)."""
    lpt = turbine(p.lpt_flow_capacity, lp_speed, p_5, T_5, p_6, mean_radius=p.lpt_mean_radius,
                  peak_efficiency=p.lpt_peak_efficiency,
                  design_velocity_ratio=p.lpt_design_velocity_ratio, stages=1.0,
                  gas=gas, smoothing=p.turbine_flow_smoothing)
    return dict(lpt, T_exit=guarded_temperature(lpt["T_out"]), h_exit=gas.enthalpy(lpt["T_out"]))


def power_turbine_and_stator(p, gas, pt_speed, p_6, T_6, p_8, pts_angle) -> dict:
    """The power turbine (``pt_stages`` stages) behind the variable PTS, on the
    station-6 ``gas``: the stagger change scales the flow capacity
    (:func:`~plants.engine.turbine.stator_area_factor`) and costs efficiency
    quadratically. Returns the turbine result plus ``T_exit`` (guarded ``T_8``) and
    ``h_exit`` [J/kg]."""
    pts_factor = stator_area_factor(p.pts_exit_angle, pts_angle)
    pt_eta = p.pt_peak_efficiency * (1.0 - p.pts_efficiency_penalty * pts_angle**2)
    pt = turbine(p.pt_flow_capacity * pts_factor, pt_speed, p_6, T_6, p_8,
                 mean_radius=p.pt_mean_radius, peak_efficiency=pt_eta,
                 design_velocity_ratio=p.pt_design_velocity_ratio, stages=p.pt_stages,
                 gas=gas, smoothing=p.turbine_flow_smoothing)
    return dict(pt, T_exit=guarded_temperature(pt["T_out"]), h_exit=gas.enthalpy(pt["T_out"]))


def recuperator_and_exhaust(p, gas: GasProperties, hpc_flow, T_2, T_8, p_8,
                            ambient_pressure) -> dict:
    """Recuperator (seed eqs 34-35) and the exhaust flow through its hot side (eq 30).

    ``T_2``, ``T_8``, ``p_8`` and ``ambient_pressure`` are the guarded values; the hot
    side's gas is that of the station-8 volume (``gas.pt_exit``).

    Returns
    -------
    dict
        ``T_3`` (cold exit) [K] and ``h_3``, the air's sensible enthalpy there [J/kg],
        ``heat_flow`` [W], ``exhaust_flow`` [kg/s], ``T_9`` (exhaust) [K].
    """
    t_3 = recuperator_cold_outlet_temperature(p.recuperator_effectiveness, gas.air, T_2, T_8)
    q_rc = recuperator_heat_flow(p.recuperator_effectiveness, hpc_flow, gas.air, T_2, T_8)
    m_exh = resistance_flow(p.exhaust_area, stagnation_density(p_8, T_8, gas.pt_exit.R), p_8,
                            ambient_pressure, p.flow_transition_pressure)
    t_9 = recuperator_hot_outlet_temperature(T_8, q_rc, smooth_floor(m_exh, 0.05, 0.01),
                                             gas.pt_exit)
    return {"T_3": t_3, "h_3": gas.air.enthalpy(t_3), "heat_flow": q_rc,
            "exhaust_flow": m_exh, "T_9": t_9}


def combustor(b: ModelBuilder, gas: GasProperties, fuel_flow, p_3, T_3, p_4, T_4, far_4,
              hpt_flow) -> dict:
    """The combustor (seed eqs 16-19): air through the liner, heat release and the gas
    state (sets the rates of ``combustor_pressure``, ``turbine_inlet_temperature`` and
    ``combustor_products_fuel_air_ratio``). ``p_3``, ``p_4``, ``T_4`` are the guarded
    values; ``T_3``, the station-3 volume's gas temperature (the liner air's), is guarded
    only where it sets the liner's inlet density; ``far_4`` the composition state.

    Returns
    -------
    dict
        ``liner_flow`` [kg/s], ``heat_release`` [W], ``burning`` (the flame's
        :func:`~plants.engine.combustor.burning_fraction`).
    """
    p = b.p
    m_liner = resistance_flow(p.combustor_liner_area,
                              stagnation_density(p_3, guarded_temperature(T_3), gas.R),
                              p_3, p_4, p.flow_transition_pressure)
    burnt = burnt_fuel_flow(fuel_flow, m_liner, p.stoichiometric_air_fuel_ratio)
    # lean flameout: below the extinction mixture the flame goes out (liner flow floored,
    # it divides; a collapsed air flow is the rich side, capped by burnt_fuel_flow)
    burning = burning_fraction(fuel_flow, smooth_floor(m_liner, 0.05, 0.01),
                               p.flameout_fuel_air_ratio, p.flameout_band)
    # dissociation at the gas state: the composition's equivalence ratio (>= 0, capped
    # at stoichiometric by the gas model)
    held_back = dissociation_fraction(T_4, gas.combustor.far / STOICHIOMETRIC_FUEL_AIR_RATIO,
                                      p_4)
    heat = burning * (1.0 - held_back) * heat_release(burnt, p.fuel_heating_value,
                                                      p.combustion_efficiency)
    # the unburnt fuel of a flamed-out combustor joins the gas as air (products
    # fraction = the burning fraction): the unfired gas is air again
    dp4, dt4, df4 = combustor_rates(p_4, T_4, p.combustor_volume, gas.combustor, m_liner,
                                    gas.air.enthalpy(T_3), fuel_flow, heat, hpt_flow,
                                    far=far_4, products_fraction=burning)
    b.set_rhs("combustor_pressure", dp4)
    b.set_rhs("turbine_inlet_temperature", dt4)
    b.set_rhs("combustor_products_fuel_air_ratio", df4)
    return {"liner_flow": m_liner, "heat_release": heat, "burning": burning}


def gearbox_and_load(p, pt_speed, load_torque, load_demand=0.0) -> dict:
    """Reduction gearbox and the driven load: output speed and torque, the load torque
    the PT sees and the inertia at PT speed.

    Returns
    -------
    dict
        ``output_speed`` [rad/s], ``output_torque`` [N m]
        (:func:`~plants.engine.load.driven_load_torque`: ``load_torque``, its
        speed-proportional part and ``load_demand`` times the drivetrain
        characteristic, one-way), ``pt_load_torque`` [N m], ``pt_inertia`` [kg m^2].
    """
    w_out = output_speed(pt_speed, p.gear_ratio)
    out_torque = driven_load_torque(
        w_out, load_torque, p.load_speed_coefficient, load_demand,
        (p.drivetrain_torque_constant, p.drivetrain_torque_linear,
         p.drivetrain_torque_quadratic), p.load_standstill_speed)
    return {"output_speed": w_out, "output_torque": out_torque,
            "pt_load_torque": turbine_side_torque(out_torque, p.gear_ratio,
                                                  p.gearbox_efficiency),
            "pt_inertia": p.pt_inertia + p.load_inertia / p.gear_ratio**2}


def spools(b: ModelBuilder, lp_speed, hp_speed, pt_speed, lpc, hpc, hpt, lpt, pt,
           gear) -> None:
    """The three spools (seed eqs 26, 28): turbine torque against compressor (or load)
    torque and bearing friction; sets ``d lp_speed/dt``, ``d hp_speed/dt``,
    ``d pt_speed/dt``."""
    p = b.p
    b.set_rhs("lp_speed", spool_acceleration(p.lp_inertia, lpt["torque"], lpc["torque"],
                                             p.lp_friction, lp_speed))
    b.set_rhs("hp_speed", spool_acceleration(p.hp_inertia, hpt["torque"], hpc["torque"],
                                             p.hp_friction, hp_speed))
    b.set_rhs("pt_speed", spool_acceleration(gear["pt_inertia"], pt["torque"],
                                             gear["pt_load_torque"], p.pt_friction, pt_speed))


def plenums(b: ModelBuilder, gas: GasProperties, volumes: dict, lpc_flow, hpc_flow, lpc,
            rec, comb, hpt, lpt, pt) -> None:
    """The plenum volumes between the components, each a well-stirred gas volume
    (:func:`~plants.engine.volume.gas_volume_rates`: mass, energy and, for the
    products, composition), fed by the component upstream at its exit state and emptied
    at the volume's own state into the component downstream; sets the rates of the
    pressures, temperatures and fuel-air ratios at stations x, 3, 5, 6 and 8.
    ``volumes`` maps the station to its ``(p, T, far)`` states (``far`` None: air)."""
    p = b.p
    y = {k: burnt_mass_fraction(f) for k, f in zip("4568", gas.fars)}
    feeds = {  # station: (volume, gas, inflow (mdot, h, y), outflow)
        "x": (p.interstage_volume, gas.air,
              (lpc_flow, gas.air.enthalpy(lpc["T_out"]), 0.0), hpc_flow),
        "3": (p.recuperator_cold_volume, gas.air, (hpc_flow, rec["h_3"], 0.0),
              comb["liner_flow"]),
        "5": (p.hpt_exit_volume, gas.hpt_exit, (hpt["flow"], hpt["h_exit"], y["4"]),
              lpt["flow"]),
        "6": (p.lpt_exit_volume, gas.lpt_exit, (lpt["flow"], lpt["h_exit"], y["5"]),
              pt["flow"]),
        "8": (p.exhaust_volume, gas.pt_exit, (pt["flow"], pt["h_exit"], y["6"]),
              rec["exhaust_flow"]),
    }
    names = {"x": ("lpc_delivery_pressure", "lpc_delivery_temperature", None),
             "3": ("combustor_inlet_pressure", "combustor_inlet_temperature", None),
             "5": ("hpt_exit_pressure", "hpt_exit_temperature", "hpt_exit_fuel_air_ratio"),
             "6": ("lpt_exit_pressure", "lpt_exit_temperature", "lpt_exit_fuel_air_ratio"),
             "8": ("pt_exit_pressure", "pt_exit_temperature", "pt_exit_fuel_air_ratio")}
    for station, (volume, gas_v, inflow, outflow) in feeds.items():
        pressure, temperature, far = volumes[station]
        dp, dT, df = gas_volume_rates(guarded_pressure(pressure), temperature, volume, gas_v,
                                      [inflow], outflow, far=far)
        p_name, t_name, f_name = names[station]
        b.set_rhs(p_name, dp)
        b.set_rhs(t_name, dT)
        if f_name is not None:
            b.set_rhs(f_name, df)


def range_flag(margin, width):
    """0 inside the range, 1 outside: a smooth step of ``-margin`` (never NaN)."""
    return 0.5 * (1.0 + ca.tanh(-margin / width))


def compressor_surge_margin(compressor, flow, stall_incidence):
    """Surge margin ``pi_surge / pi_op - 1`` of a compressor and its surge flow [kg/s].

    The surge line is that of the stage stacking: at the operating point's speed and inlet
    state (so the same corrected speed) the flow is lowered until the worst stage reaches
    ``stall_incidence`` (:func:`~plants.engine.compressor.stall_flow`), and ``pi_surge``
    is the characteristic's pressure ratio there. ``compressor`` is the dict of
    :func:`low_pressure_compressor` or :func:`high_pressure_compressor` (its ``at_flow``),
    ``flow`` its flow state symbol.
    """
    m_surge = stall_flow(flow, lambda m: largest_incidence(compressor["at_flow"](m)["incidences"]),
                         stall_incidence)
    pr_surge = compressor["at_flow"](m_surge)["pressure_ratio"]
    return surge_margin_ratio(pr_surge, compressor["pressure_ratio"], flow, m_surge), m_surge


def characteristic_slope(pressure_ratio, flow):
    """``-(d pi / d mdot) |mdot| / pi``: the compressor characteristic's slope (Greitzer
    stability: ``d pi / d mdot < 0`` on the stable side), < 0 on the surge side.
    ``flow`` must be the symbol the ratio is differentiated by."""
    return -ca.jacobian(pressure_ratio, flow) * smooth_abs(flow, 0.01) / pressure_ratio


def engine_output_rows(p, gas: GasProperties, speeds, flows, stations: dict, fuel_flow,
                       power, inlet, lpc, hpc, hpt, lpt, pt, rec, comb, gear) -> list:
    """The engine's outputs as rows ``(name, unit, description, display, scale, expr)``
    (for :func:`plants.output_table.declare_outputs`), from the components' quantities.

    ``speeds`` is ``(lp, hp, pt)`` [rad/s], ``flows`` ``(lpc, hpc)`` [kg/s] (the states),
    ``stations`` the state pressures ``p_x`` ... ``p_8`` and ``T_4``.
    """
    w_lp, w_hp, w_pt = speeds
    m_lpc, m_hpc = flows
    w_out, out_torque = gear["output_speed"], gear["output_torque"]
    t_4 = stations["T_4"]
    heat_added = fuel_flow * p.fuel_heating_value
    lpc_pr, hpc_pr = lpc["pressure_ratio"], hpc["pressure_ratio"]
    lpc_slope = characteristic_slope(lpc_pr, m_lpc)
    hpc_slope = characteristic_slope(hpc_pr, m_hpc)
    lpc_surge, lpc_surge_flow = compressor_surge_margin(lpc, m_lpc, p.stall_incidence)
    hpc_surge, hpc_surge_flow = compressor_surge_margin(hpc, m_hpc, p.stall_incidence)
    inc_lpc = lpc["first_stage"]["incidence"]
    inc_hpc = hpc["axial"]["first_stage"]["incidence"]
    inc_worst = ca.fmax(ca.fabs(inc_lpc), ca.fabs(inc_hpc))
    mech_loss = (friction_torque(p.lp_friction, w_lp) * w_lp
                 + friction_torque(p.hp_friction, w_hp) * w_hp
                 + friction_torque(p.pt_friction, w_pt) * w_pt
                 + gearbox_loss(out_torque, w_pt, p.gear_ratio, p.gearbox_efficiency))
    exhaust_rise = (rec["exhaust_flow"] * gas.pt_exit.enthalpy(rec["T_9"])
                    - m_lpc * gas.air.enthalpy(inlet["T_1"]))
    collapse = 4.0 * p.reverse_flow_cutoff
    kw = "kW"
    rows = [
        ("lp_speed", "rad/s", "LP spool speed", RPM, 3000.0, w_lp),
        ("hp_speed", "rad/s", "HP spool speed", RPM, 4000.0, w_hp),
        ("pt_speed", "rad/s", "power turbine speed", RPM, 2000.0, w_pt),
        ("output_speed", "rad/s", "output shaft speed (after RGB)", RPM, 300.0, w_out),
        ("tit", "K", "turbine inlet temperature T_4", None, 1000.0, t_4),
        ("air_flow", "kg/s", "engine intake air flow (LPC duct flow)", None, 4.0, m_lpc),
        ("zero_incidence_flow", "kg/s", "eq 71: flow at zero LPC incidence", None, 4.0,
         lpc["zero_incidence_flow"]),
        ("gas_flow", "kg/s", "HPT gas flow", None, 4.0, hpt["flow"]),
        ("exhaust_flow", "kg/s", "exhaust gas flow", None, 4.0, rec["exhaust_flow"]),
        ("fuel_flow", "kg/s", "fuel flow", "kg/h", 0.05, fuel_flow),
        ("air_fuel_ratio", "", "air-fuel ratio (Figs 2-3)", None, 50.0,
         air_fuel_ratio(m_lpc, fuel_flow)),
        ("shaft_power", "W", "output shaft power (eq 36)", kw, 1e6, power),
        ("pt_power", "W", "power turbine power", kw, 1e6, pt["torque"] * w_pt),
        ("sfc", "kg/J", "specific fuel consumption", "kg/(kW*h)", 1e-7,
         specific_fuel_consumption(fuel_flow, power)),
        ("thermal_efficiency", "", "thermal efficiency (eq 37)", None, 0.3,
         thermal_efficiency(power, heat_added)),
        ("heat_added", "W", "fuel heat mdot_f H_u (eq 16)", kw, 1e6, heat_added),
        ("overall_pressure_ratio", "", "p_2 / p_1", None, 10.0, hpc["p_2"] / inlet["p_1"]),
        ("lpc_pressure_ratio", "", "LPC pressure ratio (eq 7)", None, 3.0, lpc_pr),
        ("hpc_pressure_ratio", "", "HPC pressure ratio p_2 / p_x (eqs 10-11, Fig 2)", None,
         3.0, hpc_pr),
        ("lpc_efficiency", "", "LPC isentropic efficiency (eq 8)", None, 1.0,
         lpc["efficiency"]),
        ("hpc_efficiency", "", "HPC isentropic efficiency (eqs 12, 14)", None, 1.0,
         hpc["efficiency"]),
        ("hpt_efficiency", "", "HPT isentropic efficiency", None, 1.0, hpt["efficiency"]),
        ("lpt_efficiency", "", "LPT isentropic efficiency", None, 1.0, lpt["efficiency"]),
        ("pt_efficiency", "", "PT isentropic efficiency", None, 1.0, pt["efficiency"]),
    ]
    rows += [(name, "Pa", f"total pressure, {desc}", "bar", scale, val)
             for name, desc, val, scale in (
                 ("p1", "LPC inlet", inlet["p_1"], 1e5), ("px", "LPC exit", stations["p_x"], 3e5),
                 ("p2", "HPC exit", hpc["p_2"], 1e6),
                 ("p3", "combustor inlet", stations["p_3"], 1e6),
                 ("p4", "combustor exit", stations["p_4"], 1e6),
                 ("p5", "HPT exit", stations["p_5"], 5e5),
                 ("p6", "LPT exit / PT inlet", stations["p_6"], 3e5),
                 ("p8", "PT exit", stations["p_8"], 1e5))]
    rows += [(name, "K", f"total temperature, {desc}", None, 1000.0, val)
             for name, desc, val in (
                 ("T1", "LPC inlet", inlet["T_1"]), ("Tx", "LPC exit", lpc["T_out"]),
                 ("T2", "HPC exit", hpc["radial"]["T_out"]), ("T3", "combustor inlet", rec["T_3"]),
                 ("T5", "HPT exit", hpt["T_out"]), ("T6", "LPT exit / PT inlet", lpt["T_out"]),
                 ("T8", "PT exit", pt["T_out"]), ("T9", "exhaust", rec["T_9"]))]
    rows += [
        ("recuperator_heat", "W", "heat recovered in the recuperator", kw, 1e6,
         rec["heat_flow"]),
        ("exhaust_enthalpy_rise", "W", "mdot_9 h_g(T_9) - mdot_1 h_a(T_1) (sensible "
         "enthalpies from 298.15 K)", kw, 1e6, exhaust_rise),
        ("mechanical_losses", "W", "bearing and gearbox losses", kw, 1e4, mech_loss),
        ("combustion_loss", "W", "fuel heat not released: (1 - eta_cc) mdot_f H_u, the "
         "heat held back by dissociation, and unburnt fuel when the mixture is richer "
         "than stoichiometric", kw, 1e4,
         heat_added - comb["heat_release"]),
        ("lpc_incidence", "rad", "LPC first-rotor incidence", DEG, 0.1, inc_lpc),
        ("hpc_incidence", "rad", "HPC first-rotor incidence", DEG, 0.1, inc_hpc),
        ("lpc_surge_margin", "", "LPC surge margin pi_surge/pi - 1 at the same corrected "
         "speed (stall-incidence surge line; < 0: beyond it)", None, 0.1, lpc_surge),
        ("hpc_surge_margin", "", "HPC surge margin pi_surge/pi - 1 at the same corrected "
         "speed (stall-incidence surge line; < 0: beyond it)", None, 0.1, hpc_surge),
        ("lpc_surge_flow", "kg/s", "LPC flow on the surge line at the same speed", None, 4.0,
         lpc_surge_flow),
        ("hpc_surge_flow", "kg/s", "HPC flow on the surge line at the same speed", None, 4.0,
         hpc_surge_flow),
        ("lpc_characteristic_slope", "", "-(d pi/d mdot) |mdot|/pi of the LPC (< 0: "
         "positive slope, Greitzer-unstable)", None, 0.1, lpc_slope),
        ("hpc_characteristic_slope", "", "-(d pi/d mdot) |mdot|/pi of the HPC (< 0: "
         "positive slope, Greitzer-unstable)", None, 0.1, hpc_slope),
        ("tit_margin", "", "(TIT limit - TIT) / limit (< 0: over limit)", None, 0.1,
         (p.tit_limit - t_4) / p.tit_limit),
        ("tit_over_limit", "", "1 when TIT exceeds its limit (smooth 0..1 flag)", None, 1.0,
         range_flag(p.tit_limit - t_4, 5.0)),
        ("incidence_out_of_range", "", "1 when a first-rotor |incidence| exceeds the loss "
         "model's range (smooth 0..1 flag)", None, 1.0,
         range_flag(p.incidence_limit - inc_worst, 0.01)),
        ("surge_flag", "", "1 beyond either compressor's surge line (surge margin < 0), "
         "on a positive characteristic slope, or when a compressor flow has collapsed "
         "(smooth 0..1 flag)", None, 1.0,
         ca.fmax(range_flag(ca.fmin(ca.fmin(lpc_surge, hpc_surge),
                                    ca.fmin(lpc_slope, hpc_slope)), 0.01),
                 range_flag(ca.fmin(m_lpc, m_hpc) - collapse, 0.25 * collapse))),
        ("hp_overspeed_margin", "", "1 - HP speed / limit (< 0: overspeed)", None, 0.1,
         1.0 - w_hp / p.hp_speed_limit),
        ("pt_overspeed_margin", "", "1 - PT speed / limit (< 0: overspeed)", None, 0.1,
         1.0 - w_pt / p.pt_speed_limit),
        ("hp_overspeed", "", "1 above the HP overspeed limit (0..1 flag, 0.1 % wide)",
         None, 1.0, range_flag(p.hp_speed_limit - w_hp, 1e-3 * p.hp_speed_limit)),
        ("pt_overspeed", "", "1 above the PT overspeed limit (0..1 flag, 0.1 % wide)",
         None, 1.0, range_flag(p.pt_speed_limit - w_pt, 1e-3 * p.pt_speed_limit)),
        ("fuel_air_ratio", "", "combustor fuel-air ratio mdot_f / mdot_3 (liner air)", None,
         0.02, fuel_flow / smooth_floor(comb["liner_flow"], 0.05, 0.01)),
        ("products_fuel_air_ratio", "", "fuel-air ratio of the combustion products (the "
         "gas composition, combustor to exhaust)", None, 0.02, gas.far),
        ("flameout", "", "1 when the flame is out (lean extinction; smooth 0..1 flag)",
         None, 1.0, 1.0 - comb["burning"]),
    ]
    return rows


def corrected_output_rows(inlet, lp_speed, hp_speed, pt_speed, air_flow, fuel_flow, power,
                          tit) -> list:
    """The corrected parameters (:mod:`plants.engine.corrected`) as output rows, appended
    after :func:`engine_output_rows`: spool speeds ``N / sqrt(theta)``, air flow
    ``W sqrt(theta) / delta``, fuel flow and shaft power ``/ (delta sqrt(theta))`` and
    TIT ``T_4 / theta``, with ``theta = T_1 / 288.15 K``, ``delta = p_1 / 101,325 Pa`` at
    the engine face (``inlet`` of :func:`inlet_and_igv`); speeds [rad/s], flows [kg/s],
    power [W], TIT [K]."""
    from . import corrected as c  # here, so that declaring these rows is one line above

    theta, delta = c.temperature_ratio(inlet["T_1"]), c.pressure_ratio(inlet["p_1"])
    ref = "theta = T1/288.15 K, delta = p1/101325 Pa"
    rows = [(f"{name}_speed_corrected", "rad/s", f"corrected {name.upper()} speed "
             f"N/sqrt(theta) ({ref})", RPM, scale, c.corrected_speed(w, theta))
            for name, w, scale in zip(("lp", "hp", "pt"), (lp_speed, hp_speed, pt_speed),
                                      (3000.0, 4000.0, 2000.0))]
    return rows + [
        ("air_flow_corrected", "kg/s", f"corrected air flow W sqrt(theta)/delta ({ref})",
         None, 4.0, c.corrected_flow(air_flow, theta, delta)),
        ("fuel_flow_corrected", "kg/s", f"corrected fuel flow Wf/(delta sqrt(theta)) "
         f"({ref})", "kg/h", 0.05, c.corrected_fuel_flow(fuel_flow, theta, delta)),
        ("shaft_power_corrected", "W", f"corrected shaft power P/(delta sqrt(theta)) "
         f"({ref})", "kW", 1e6, c.corrected_power(power, theta, delta)),
        ("tit_corrected", "K", f"corrected TIT T4/theta ({ref})", None, 1000.0,
         c.corrected_temperature(tit, theta)),
    ]
