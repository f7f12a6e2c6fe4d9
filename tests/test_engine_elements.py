"""Engine elements (plants/engine/*) against hand-computed reference values."""

import math

import casadi as ca
import numpy as np
import pytest

from plants.engine.combustor import combustor_rates, heat_release
from plants.engine.compressor import axial_compressor, duct_flow_rate, stage_inlet_area
from plants.engine.compressor_stage import axial_stage, radial_stage
from plants.engine.duct import quadratic_pressure_loss, resistance_flow
from plants.engine.gearbox import gearbox_loss, output_speed, turbine_side_torque
from plants.engine.recuperator import (
    recuperator_cold_outlet_temperature,
    recuperator_heat_flow,
    recuperator_hot_outlet_temperature,
)
from plants.engine.shaft import spool_acceleration
from plants.engine.thermo import (
    AIR,
    PerfectGas,
    SemiPerfectGas,
    gas_constant,
    isentropic_expansion_work,
    pressure_ratio_from_isentropic_work,
    smooth_floor,
)
from plants.engine.turbine import stator_area_factor, turbine, turbine_flow
from plants.engine.volume import gas_volume_rates
from plants.vanes import intake_air_flow

CP, GAMMA = 1005.0, 1.4
AXIAL = dict(mean_radius=0.1, area=0.02, rotor_inlet_angle=math.radians(30),
             rotor_outlet_angle=math.radians(45), stator_inlet_angle=math.radians(50),
             work_done_factor=0.95, stage_efficiency=0.9, friction_group=0.02, cp=CP,
             gamma=GAMMA)
RADIAL = dict(inlet_radius=0.05, tip_radius=0.09, inlet_area=0.01, diffuser_area=0.008,
              inducer_angle=math.radians(40), diffuser_angle=math.radians(20),
              slip_factor=0.9, stage_efficiency=0.88, friction_group=0.01, cp=CP,
              gamma=GAMMA)


def cot(angle):
    return 1.0 / math.tan(angle)


def test_axial_stage_matches_the_hand_computed_velocity_triangle():
    # mdot 2 kg/s, 3000 rad/s, 1 bar, 300 K, 15 deg swirl; the velocity triangle written
    # out from seed eqs 1-7 (docs/plants/engine.md), independently of the implementation
    mdot, omega, p0, t0, alpha1 = 2.0, 3000.0, 1e5, 300.0, math.radians(75)
    a = AXIAL
    rho = p0 / (CP * (GAMMA - 1) / GAMMA * t0)                 # R = cp (gamma - 1)/gamma
    cx = mdot / (rho * a["area"])
    u = omega * a["mean_radius"]
    cu1 = cx * cot(alpha1)
    cu2 = u - cx * cot(a["rotor_outlet_angle"])
    euler = u * (cu2 - cu1)                                                   # eq 1
    incidence = (0.5 * (u - cu1 - cx * cot(a["rotor_inlet_angle"]))**2        # eqs 3-4
                 + 0.5 * (cu2 - cx * cot(a["stator_inlet_angle"]))**2)
    friction = a["friction_group"] * (cx / math.sin(a["rotor_inlet_angle"]))**2  # eq 5
    lam, eta_s = a["work_done_factor"], a["stage_efficiency"]
    w_is = lam * (euler - incidence - friction - (1 - eta_s) * abs(euler))   # eqs 6-7
    st = axial_stage(mdot, omega, p0, t0, alpha1, **AXIAL)
    assert cx == pytest.approx(86.143, rel=1e-5) and euler == pytest.approx(57232.6, rel=1e-5)
    assert st["axial_velocity"] == pytest.approx(cx, rel=1e-12)
    assert st["work"] == pytest.approx(lam * euler, rel=1e-12)                 # eq 9
    assert st["losses"] == pytest.approx(incidence + friction, rel=1e-12)
    # |dh_E| is a smooth abs (10 J/kg wide): 3e-9 of the work here
    assert st["isentropic_work"] == pytest.approx(w_is, rel=1e-8)
    assert st["pressure_ratio"] == pytest.approx(
        (1 + w_is / (CP * t0)) ** (GAMMA / (GAMMA - 1)), rel=1e-6)           # eq 7
    assert st["T_out"] == pytest.approx(t0 + lam * euler / CP, rel=1e-12)
    assert st["torque"] == pytest.approx(mdot * lam * a["mean_radius"] * (cu2 - cu1),
                                         rel=1e-12)
    assert st["incidence"] == pytest.approx(
        a["rotor_inlet_angle"] - math.atan2(cx, u - cu1), rel=1e-12)
    # Euler: torque * omega = mdot * absorbed work
    assert st["torque"] * omega == pytest.approx(mdot * st["work"], rel=1e-12)


def test_radial_stage_matches_hand_computation():
    # radial-bladed impeller with slip, no inlet swirl (eqs 1, 4-6, 11), written out
    mdot, omega, p0, t0 = 2.0, 3000.0, 1e5, 300.0
    r = RADIAL
    rho = p0 / (CP * (GAMMA - 1) / GAMMA * t0)
    u1, u2 = omega * r["inlet_radius"], omega * r["tip_radius"]
    cx, cr2 = mdot / (rho * r["inlet_area"]), mdot / (rho * r["diffuser_area"])
    sigma = r["slip_factor"]
    losses = (0.5 * (u1 - cx * cot(r["inducer_angle"]))**2                   # inducer
              + 0.5 * (sigma * u2 - cr2 * cot(r["diffuser_angle"]))**2        # diffuser
              + r["friction_group"] * (cx / math.sin(r["inducer_angle"]))**2)   # friction
    euler = sigma * u2**2
    w_is = euler - losses - (1 - r["stage_efficiency"]) * abs(euler)
    st = radial_stage(mdot, omega, p0, t0, math.pi / 2, **RADIAL)
    assert st["work"] == pytest.approx(euler, rel=1e-12) and euler == pytest.approx(65610.0)
    assert st["losses"] == pytest.approx(losses, rel=1e-12)
    assert st["pressure_ratio"] == pytest.approx(
        (1 + w_is / (CP * t0)) ** (GAMMA / (GAMMA - 1)), rel=1e-6)
    assert st["pressure_ratio"] < 1.0          # these losses exceed the work: a drop
    assert st["torque"] == pytest.approx(mdot * sigma * r["tip_radius"] * u2, rel=1e-12)


def test_eq71_flow_is_the_flow_of_zero_rotor_incidence():
    omega, r, area, beta1 = 3000.0, 0.1, 0.02, math.radians(30)
    alpha1 = math.radians(75)
    rho = 1e5 / (gas_constant(CP, GAMMA) * 300.0)
    mdot0 = intake_air_flow(omega, r, rho, area, alpha1, beta1)
    st = axial_stage(mdot0, omega, 1e5, 300.0, alpha1, **dict(AXIAL, area=area,
                                                           rotor_inlet_angle=beta1))
    assert abs(st["incidence"]) < 1e-12
    # less flow -> positive incidence (toward stall), more flow -> negative
    assert axial_stage(0.8 * mdot0, omega, 1e5, 300.0, alpha1, **AXIAL)["incidence"] > 0
    assert axial_stage(1.2 * mdot0, omega, 1e5, 300.0, alpha1, **AXIAL)["incidence"] < 0


def test_a_windmilling_stage_extracts_less_work_than_its_isentropic_drop():
    # far above design flow the Euler work is negative: the stage acts as a turbine and
    # must lose pressure by more than the work it gives up (efficiency below one)
    st = axial_stage(12.0, 3000.0, 1e5, 300.0, math.radians(75), **AXIAL)
    assert st["work"] < 0
    assert st["isentropic_work"] < st["work"]


def test_more_igv_swirl_lowers_stage_work():
    base = axial_stage(2.0, 3000.0, 1e5, 300.0, math.radians(75), **AXIAL)
    swirl = axial_stage(2.0, 3000.0, 1e5, 300.0, math.radians(65), **AXIAL)
    assert swirl["work"] < base["work"]


def test_stacking_one_stage_equals_the_stage_and_stages_multiply():
    one = axial_compressor(2.0, 3000.0, 1e5, 300.0, math.radians(75), stages=1,
                           first_area=0.02, contraction=0.9,
                           stator_outlet_angle=math.radians(75),
                           **{k: v for k, v in AXIAL.items() if k != "area"})
    st = axial_stage(2.0, 3000.0, 1e5, 300.0, math.radians(75), **AXIAL)
    assert one["pressure_ratio"] == pytest.approx(st["pressure_ratio"], rel=1e-14)
    three = axial_compressor(2.0, 3000.0, 1e5, 300.0, math.radians(75), stages=3,
                             first_area=0.02, contraction=0.9,
                             stator_outlet_angle=math.radians(75),
                             **{k: v for k, v in AXIAL.items() if k != "area"})
    # hand stacking: stage k takes stage k-1's exit state and area 0.02 * 0.9^k
    p, T, a = 1e5, 300.0, math.radians(75)
    for k in range(3):
        s = axial_stage(2.0, 3000.0, p, T, a, **dict(AXIAL, area=0.02 * 0.9**k))
        p, T, a = s["p_out"], s["T_out"], math.radians(75)
    assert three["p_out"] == pytest.approx(p, rel=1e-14)
    assert three["T_out"] == pytest.approx(T, rel=1e-14)
    assert stage_inlet_area(0.02, 0.9, 2) == pytest.approx(0.0162)
    # eq 8 solved for eta
    eta = CP * 300.0 * (three["pressure_ratio"] ** (0.4 / 1.4) - 1) / three["work"]
    assert three["efficiency"] == pytest.approx(eta, rel=1e-12)


def test_pressure_ratio_is_floored_not_nan_when_losses_exceed_work():
    pr = pressure_ratio_from_isentropic_work(-5e6, CP, 300.0, GAMMA)
    assert np.isfinite(pr) and 0 < pr < 1e-3
    assert smooth_floor(-10.0, 1.0, 0.1) == pytest.approx(1.0, abs=1e-3)
    assert smooth_floor(10.0, 1.0, 0.1) == pytest.approx(10.0, abs=1e-3)


def test_turbine_peaks_at_design_velocity_ratio():
    cp, g = 1150.0, 4.0 / 3.0
    dh = isentropic_expansion_work(cp, 1400.0, 2.0, g)
    assert dh == pytest.approx(1150 * 1400 * (1 - 2 ** -0.25), rel=1e-12)
    c0 = math.sqrt(2 * dh)
    omega = 0.55 * c0 / 0.1
    res = turbine(1e-5, omega, 1e6, 1400.0, 5e5, mean_radius=0.1, peak_efficiency=0.88,
                  design_velocity_ratio=0.55, stages=1.0, cp=cp, gamma=g, smoothing=0.02)
    assert res["efficiency"] == pytest.approx(0.88, rel=1e-6)
    assert res["torque"] * omega == pytest.approx(res["flow"] * res["work"], rel=1e-12)
    slow = turbine(1e-5, 0.5 * omega, 1e6, 1400.0, 5e5, mean_radius=0.1,
                   peak_efficiency=0.88, design_velocity_ratio=0.55, stages=1.0, cp=cp,
                   gamma=g, smoothing=0.02)
    # eta = eta_max nu/nu_d (2 - nu/nu_d) = 0.88 * 0.75 at half speed; more torque
    assert slow["efficiency"] == pytest.approx(0.66, rel=1e-6)
    assert slow["torque"] > res["torque"]


def test_turbine_flow_is_the_ellipse_law_and_smooth_at_zero_expansion():
    K, p, T = 2e-5, 1e6, 1400.0
    assert turbine_flow(K, p, T, 2.0, 0.02) == pytest.approx(
        K * p / math.sqrt(T) * math.sqrt(0.75), rel=1e-3)
    assert turbine_flow(K, p, T, 1.0, 0.02) == 0.0
    x = ca.SX.sym("x")
    d = ca.Function("d", [x], [ca.jacobian(turbine_flow(K, p, T, x, 0.02), x)])
    assert np.isfinite(float(d(1.0))) and float(d(1.0)) > 0


def test_stator_area_factor():
    assert stator_area_factor(math.radians(30), 0.0) == pytest.approx(1.0)
    assert stator_area_factor(math.radians(30), math.radians(10)) == pytest.approx(
        math.sin(math.radians(40)) / 0.5)


def test_combustor_steady_state_is_eq17():
    # constant c_p (PerfectGas, h = c_p (T - 298.15 K)): eq 17 written out by hand, the
    # fuel entering at the enthalpy reference
    cp, cpg, gg, H, eta = 1005.0, 1150.0, 4.0 / 3.0, 43e6, 0.99
    ma, mf, T3, t0 = 3.7, 0.08, 800.0, 298.15
    T4 = t0 + (ma * cp * (T3 - t0) + eta * mf * H) / ((ma + mf) * cpg)
    gas = PerfectGas(cpg, gg)
    dp, dT, _ = combustor_rates(1.35e6, T4, 0.012, gas, ma, cp * (T3 - t0), mf,
                                heat_release(mf, H, eta), ma + mf)
    assert abs(dp) < 1e-6 and abs(dT) < 1e-9
    # more fuel heats the gas
    _, dT2, _ = combustor_rates(1.35e6, T4, 0.012, gas, ma, cp * (T3 - t0), 1.1 * mf,
                                heat_release(1.1 * mf, H, eta), ma + mf)
    assert dT2 > 0


def test_combustor_conserves_mass_and_energy_with_variable_cp():
    # d(m e)/dt from the rates (finite difference of m e(T) along p, T) equals the
    # enthalpy flows, and d(m)/dt the mass flows; e = h - R T of the NASA products
    gas = SemiPerfectGas(0.021)
    V, p, T = 0.012, 1.35e6, 1400.0
    ma, h3, mf, q, mout = 3.7, float(AIR.enthalpy(800.0)), 0.08, 3.3e6, 3.6
    dp, dT, _ = (float(v) for v in combustor_rates(p, T, V, gas, ma, h3, mf, q, mout))
    R = float(gas.R)

    def mass(p_, T_):
        return p_ * V / (R * T_)

    def energy(p_, T_):
        return mass(p_, T_) * (float(gas.enthalpy(T_)) - R * T_)

    dt = 1e-7
    dm_num = (mass(p + dp * dt, T + dT * dt) - mass(p - dp * dt, T - dT * dt)) / (2 * dt)
    de_num = (energy(p + dp * dt, T + dT * dt) - energy(p - dp * dt, T - dT * dt)) / (2 * dt)
    assert dm_num == pytest.approx(ma + mf - mout, rel=1e-6)
    assert de_num == pytest.approx(ma * h3 + q - mout * float(gas.enthalpy(T)), rel=1e-6)


def test_recuperator_conserves_energy():
    air, gas = PerfectGas(1005.0, 1.4), PerfectGas(1150.0, 4.0 / 3.0)
    q = recuperator_heat_flow(0.7, 3.7, air, 705.0, 840.0)
    assert recuperator_cold_outlet_temperature(0.7, air, 705.0, 840.0) == pytest.approx(799.5)
    assert q == pytest.approx(3.7 * 1005 * 94.5)
    t9 = recuperator_hot_outlet_temperature(840.0, q, 3.78, gas)
    assert 3.78 * 1150 * (840 - t9) == pytest.approx(q)
    # variable c_p: the effectiveness acts on the enthalpies, both sides balance
    q = float(recuperator_heat_flow(0.7, 3.7, AIR, 705.0, 840.0))
    t3 = float(recuperator_cold_outlet_temperature(0.7, AIR, 705.0, 840.0))
    products = SemiPerfectGas(0.02)
    t9 = float(recuperator_hot_outlet_temperature(840.0, q, 3.78, products))
    assert 3.7 * float(AIR.enthalpy(t3) - AIR.enthalpy(705.0)) == pytest.approx(q, rel=1e-10)
    assert 3.78 * float(products.enthalpy(840.0) - products.enthalpy(t9)) == pytest.approx(
        q, rel=1e-10)


def test_losses_volume_shaft_gearbox():
    assert duct_flow_rate(0.1, 2e5, 1.9e5) == pytest.approx(1e3)
    m = resistance_flow(0.01, 5.0, 1.1e6, 1e6, 200.0)
    assert m == pytest.approx(0.01 * math.sqrt(2 * 5.0 * 1e5), rel=1e-5)
    assert quadratic_pressure_loss(1e3, 2.0, 5.0, 1e-6) == pytest.approx(800.0)
    assert spool_acceleration(0.02, 100.0, 90.0, 1e-3, 1000.0) == pytest.approx(450.0)
    assert output_speed(2356.0, 7.5) == pytest.approx(2356 / 7.5)
    assert turbine_side_torque(3560.0, 7.5, 0.98) == pytest.approx(3560 / 7.35)
    assert gearbox_loss(3560.0, 2356.0, 7.5, 0.98) == pytest.approx(
        3560 * 2356 / 7.5 * (1 / 0.98 - 1))


# --- the gas volume's energy and composition balance (plants.engine.volume) -------------
def test_gas_volume_conserves_mass_energy_and_burnt_fuel():
    # d(m), d(m y), d(m e) from the rates (central differences of the stored quantities
    # along p, T, f, each written here from the gas model) equal the flows: two inflows
    # of other compositions and temperatures, heat, one outflow at the volume's state
    from plants.engine.thermo import burnt_mass_fraction
    V, p, T, f = 0.006, 3.1e5, 1050.0, 0.018
    inflows = [(4.4, float(SemiPerfectGas(0.021).enthalpy(1120.0)), burnt_mass_fraction(0.021)),
               (0.3, float(AIR.enthalpy(500.0)), 0.0)]
    mout, q = 4.5, 2e4
    dp, dT, df = (float(v) for v in gas_volume_rates(p, T, V, SemiPerfectGas(f), inflows,
                                                     mout, heat=q, far=f))

    def stored(p_, T_, f_):
        g = SemiPerfectGas(f_)
        R = float(g.R)
        m = p_ * V / (R * T_)
        return m, m * burnt_mass_fraction(f_), m * (float(g.enthalpy(T_)) - R * T_)

    dt = 1e-7
    hi = stored(p + dp * dt, T + dT * dt, f + df * dt)
    lo = stored(p - dp * dt, T - dT * dt, f - df * dt)
    dm, dmy, dU = ((a - b) / (2 * dt) for a, b in zip(hi, lo))
    assert dm == pytest.approx(4.7 - mout, rel=1e-6)
    assert dmy == pytest.approx(4.4 * burnt_mass_fraction(0.021)
                                - mout * burnt_mass_fraction(f), rel=1e-6)
    assert dU == pytest.approx(sum(m * h for m, h, _ in inflows) + q
                               - mout * float(SemiPerfectGas(f).enthalpy(T)), rel=1e-6)


def test_gas_volume_rests_at_the_state_of_its_inflow():
    # one inflow, in = out: the gas at the inflow's temperature and composition is at
    # rest (air: fixed composition, no composition rate)
    from plants.engine.thermo import burnt_mass_fraction
    g = SemiPerfectGas(0.02)
    rates = gas_volume_rates(5.5e5, 1230.0, 0.004, g, [(4.4, float(g.enthalpy(1230.0)),
                                                        burnt_mass_fraction(0.02))], 4.4,
                             far=0.02)
    assert all(abs(float(r)) < 1e-6 for r in rates)
    dp, dT, df = gas_volume_rates(3.6e5, 450.0, 0.005, AIR,
                                  [(4.3, float(AIR.enthalpy(460.0)), 0.0)], 4.3)
    assert float(dT) > 0 and float(dp) > 0 and df == 0.0
