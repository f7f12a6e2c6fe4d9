"""Each law once: the plants use the one element function, checked against an independent
form of the same law (so a second, diverging copy cannot pass)."""

import math

import casadi as ca
import numpy as np
import pytest

import plants
from plants.elements import orifice_flow, smooth_signed_sqrt
from plants.engine.compressor_stage import axial_stage, radial_stage
from plants.engine.duct import resistance_flow
from plants.engine.turbine import (
    turbine,
    turbine_flow,
    turbine_stage_work,
    turbine_stage_work_per_blade_speed,
)


@pytest.fixture(scope="module")
def engine():
    return plants.load("engine")


def _engine_points(engine):
    """The nominal steady state and three states around it (off design, 1 %: larger
    random offsets can leave the compressors' working range)."""
    x0 = engine.nominal_state()
    rng = np.random.default_rng(3)
    return [x0] + [x0 * (1.0 + 0.01 * rng.standard_normal(x0.size)) for _ in range(3)]


def test_hpc_efficiency_output_is_eq8_of_the_hpc_temperatures_and_pressure_ratio(engine):
    # eq 8 solved for eta from the outputs alone, with variable c_p:
    # eta = (h(T_is) - h(T_x)) / (h(T_2) - h(T_x)) (W = h(T_2) - h(T_x), stage stacking);
    # the HPC draws its air from the station-x volume, so T_x is that volume's gas
    # temperature (a state; the output Tx is the LPC exit, equal at steady state); the
    # guarded temperatures in the plant differ from these by < 1e-3 K, hence rel=1e-4.
    for x in _engine_points(engine):
        y = engine.output(x)
        val = {k: y[engine.output_index(k)] for k in
               ("T2", "hpc_pressure_ratio", "hpc_efficiency")}
        val["Tx"] = x[engine.state_index("lpc_delivery_temperature")]
        expected = isentropic_efficiency_from_stations(val["Tx"], val["T2"],
                                                       val["hpc_pressure_ratio"])
        assert 0.0 < expected < 1.0
        assert val["hpc_efficiency"] == pytest.approx(expected, rel=1e-4)



def isentropic_efficiency_from_stations(t_in, t_out, pressure_ratio):
    """Eq 8 solved for ``eta`` with variable ``c_p``: ``(h(T_is) - h(T_in)) / (h(T_out) -
    h(T_in))``, ``T_is`` the root of ``phi(T) = phi(T_in) + R ln(pi)`` found here by
    bisection (brentq), from the gas model's ``h`` and ``phi`` of air (NASA polynomials,
    tests/test_gas_properties.py), not the compressor code or its Newton inversions."""
    from scipy.optimize import brentq

    from plants.engine.thermo import AIR
    target = float(AIR.entropy_function(t_in)) + AIR.R * math.log(pressure_ratio)
    t_is = brentq(lambda T: float(AIR.entropy_function(T)) - target, 0.5 * t_in, 3.0 * t_in,
                  xtol=1e-12)
    h = lambda T: float(AIR.enthalpy(T))  # noqa: E731
    return (h(t_is) - h(t_in)) / (h(t_out) - h(t_in))


def test_turbine_torque_is_flow_times_work_over_speed_for_any_speed():
    # W = G omega / mdot, the turbine's torque and work being one law; finite at standstill
    kw = dict(mean_radius=0.15, peak_efficiency=0.88, design_velocity_ratio=0.6, stages=2.0,
              cp=1150.0, gamma=1.33, smoothing=0.02)
    for omega in (50.0, 1500.0, 2356.0, 6000.0):
        res = turbine(1e-5, omega, 6e5, 1200.0, 3e5, **kw)
        assert res["torque"] * omega == pytest.approx(res["flow"] * res["work"], rel=1e-12)
    stand = turbine(1e-5, 0.0, 6e5, 1200.0, 3e5, **kw)
    assert float(stand["work"]) == 0.0 and float(stand["torque"]) > 0.0
    # the stage work is the classical parabola eta_max (nu/nu_d)(2 - nu/nu_d) Delta h_is
    u, c0, eta, nud = 200.0, 500.0, 0.88, 0.6
    nu = u / c0
    parabola = eta * (nu / nud) * (2.0 - nu / nud) * c0**2 / 2.0
    assert turbine_stage_work(u, c0, eta, nud) == pytest.approx(parabola, rel=1e-12)
    assert u * turbine_stage_work_per_blade_speed(u, c0, eta, nud) == pytest.approx(
        parabola, rel=1e-12)


def test_compressor_stage_torque_is_flow_times_work_over_speed_and_finite_at_standstill():
    # Euler: W = G omega / mdot for both stage types, from the one angular-momentum term
    axial = dict(mean_radius=0.1, area=0.02, rotor_inlet_angle=math.radians(30),
                 rotor_outlet_angle=math.radians(45), stator_inlet_angle=math.radians(50),
                 work_done_factor=0.95, stage_efficiency=0.9, friction_group=0.02,
                 cp=1005.0, gamma=1.4)
    radial = dict(inlet_radius=0.05, tip_radius=0.09, inlet_area=0.01, diffuser_area=0.008,
                  inducer_angle=math.radians(40), diffuser_angle=math.radians(20),
                  slip_factor=0.9, stage_efficiency=0.88, friction_group=0.01, cp=1005.0,
                  gamma=1.4)
    for omega in (300.0, 3000.0, 4660.0):
        for st in (axial_stage(2.0, omega, 1e5, 300.0, math.radians(75), **axial),
                   radial_stage(2.0, omega, 1e5, 300.0, math.radians(70), **radial)):
            assert st["torque"] * omega == pytest.approx(2.0 * st["work"], rel=1e-12)
    # at standstill the swirl of the inlet flow still acts on the blades: finite torque
    for st in (axial_stage(2.0, 0.0, 1e5, 300.0, math.radians(75), **axial),
               radial_stage(2.0, 0.0, 1e5, 300.0, math.radians(70), **radial)):
        assert float(st["work"]) == 0.0 and math.isfinite(float(st["torque"]))
        assert float(st["torque"]) != 0.0


def test_smooth_signed_sqrt_is_the_signed_root_away_from_zero_and_linear_near_it():
    for x in (1e3, 1e6, -4e6):
        assert float(smooth_signed_sqrt(x, 1.0)) == pytest.approx(
            math.copysign(math.sqrt(abs(x)), x), rel=1e-6)
    s = ca.SX.sym("s")
    slope = ca.Function("d", [s], [ca.jacobian(smooth_signed_sqrt(s, 4.0), s)])
    assert float(slope(0.0)) == pytest.approx(1.0 / math.sqrt(4.0), rel=1e-12)
    assert float(smooth_signed_sqrt(-2.5, 4.0)) == -float(smooth_signed_sqrt(2.5, 4.0))


@pytest.mark.parametrize("dp", [-3e5, -10.0, 0.0, 50.0, 2e6])
def test_orifice_resistance_and_turbine_flows_share_the_signed_root(dp):
    # each restriction is its coefficient times the one smooth root of its driving term
    root = float(smooth_signed_sqrt(dp, 2000.0))
    assert float(orifice_flow(0.65, 3e-6, dp, 800.0, 2000.0)) == pytest.approx(
        0.65 * 3e-6 * math.sqrt(2.0 / 800.0) * root, rel=1e-14, abs=1e-300)
    assert float(resistance_flow(0.01, 5.0, 1e6 + dp, 1e6, 2000.0)) == pytest.approx(
        0.01 * math.sqrt(2.0 * 5.0) * root, rel=1e-14, abs=1e-300)
    pr = 1.0 + dp / 3e6
    s = 1.0 - pr**-2
    assert float(turbine_flow(1e-5, 6e5, 1200.0, pr, 0.02)) == pytest.approx(
        1e-5 * 6e5 / math.sqrt(1200.0) * float(smooth_signed_sqrt(s, 0.02)), rel=1e-14,
        abs=1e-300)


@pytest.mark.parametrize("name", ["igv", "pts"])
def test_ehsa_chamber_pressure_rates_are_the_bulk_modulus_times_the_flow_outputs(name):
    # continuity dp/dt = B/V (Q_in - Q_out), with the flows read from the outputs
    plant = plants.load(name)
    prm = plant.params
    area_a = math.pi / 4 * prm.piston_diameter**2
    area_b = math.pi / 4 * (prm.piston_diameter**2 - prm.rod_diameter**2)
    x0 = plant.nominal_state()
    rng = np.random.default_rng(7)
    for _ in range(4):
        x = x0 + 0.3 * plant.state_scales() * rng.standard_normal(x0.size)
        x[plant.state_index("piston_position")] = prm.stroke * rng.uniform(0.2, 0.8)
        f, y = plant.rhs(x), plant.output(x)
        pos = x[plant.state_index("piston_position")]
        q = {k: y[plant.output_index(k)] for k in ("chamber_a_inflow", "chamber_a_outflow",
                                                   "chamber_b_inflow", "chamber_b_outflow")}
        rate_a = prm.bulk_modulus / (prm.dead_volume_a + area_a * pos) * (
            q["chamber_a_inflow"] - q["chamber_a_outflow"])
        rate_b = prm.bulk_modulus / (prm.dead_volume_b + area_b * (prm.stroke - pos)) * (
            q["chamber_b_inflow"] - q["chamber_b_outflow"])
        scale = prm.bulk_modulus / prm.dead_volume_a * 1e-4  # B/V x the flow scale
        assert f[plant.state_index("pressure_a")] == pytest.approx(rate_a, abs=1e-12 * scale)
        assert f[plant.state_index("pressure_b")] == pytest.approx(rate_b, abs=1e-12 * scale)
