"""The coupled turboshaft (engine + FCU + IGV/PTS EHSAs as one graph)."""

import math

import numpy as np
import pytest

import plants
from linearize import trim
from plants.errors import ParameterError

T = np.concatenate([np.linspace(0.0, 0.1, 101), np.linspace(0.12, 2.0, 95)])


@pytest.fixture(scope="module")
def ts():
    return plants.load("turboshaft")


@pytest.fixture(scope="module")
def x0(ts):
    return ts.nominal_state()


def y(ts, r, name):
    return r.outputs[ts.output_index(name)]


def test_one_graph_with_prefixed_parts(ts):
    assert ts.nstates == 21 + 15 + 10 + 10 + 1  # engine, FCU, IGV and PTS EHSAs, manifold
    assert ts.input_names == ["fuel_current", "igv_current", "pts_current", "load_torque",
                              "ambient_pressure", "ambient_temperature", "load_demand"]
    for name in ("engine_hp_speed", "fcu_metering_valve_position", "igv_piston_position",
                 "pts_piston_position", "manifold_pressure"):
        ts.state_index(name)
    assert set(ts.held_states) == {"igv_piston_position", "pts_piston_position"}


def test_nominal_state_is_the_engine_design_point_fed_by_the_fcu(ts, x0):
    out = ts.output(x0)

    def o(name):
        return out[ts.output_index(name)]

    engine = plants.load("engine")
    design = engine.output(engine.nominal_state())
    assert o("engine_shaft_power") == pytest.approx(
        design[engine.output_index("shaft_power")], rel=1e-3)
    assert o("engine_tit") == pytest.approx(design[engine.output_index("tit")], abs=1.0)
    # mass balance of the fuel path: FCU delivery = nozzle flow = combustor fuel
    assert o("fuel_mass_flow") == pytest.approx(o("fcu_delivered_mass_flow"), rel=1e-9)
    assert o("engine_fuel_flow") == pytest.approx(o("fuel_mass_flow"), rel=1e-12)
    # pump on the AGB
    assert o("pump_speed") == pytest.approx(
        ts.params.coupling.agb_ratio * o("engine_hp_speed"), rel=1e-12)
    # vanes from the strokes through the linkages (mid-stroke = mid angles)
    assert o("igv_vane_angle") == pytest.approx(ts.params.igv.vane_angle_mid, abs=1e-9)
    assert o("pts_vane_angle") == pytest.approx(ts.params.pts.vane_angle_mid, abs=1e-9)
    # steady apart from the integrating pistons, which are held
    rates = ts.rhs(x0) / ts.state_scales()
    free = [i for i, n in enumerate(ts.state_names) if n not in ts.held_states
            and not n.endswith("piston_velocity")]
    assert np.abs(rates[free]).max() < 1e-6


def test_fuel_current_step_raises_fuel_tit_and_speed(ts, x0):
    u0 = ts.nominal_inputs()
    r = ts.simulate(T, inputs={"fuel_current": u0[0] + 0.03}, x0=x0)
    fuel = y(ts, r, "fuel_mass_flow")
    k50 = np.searchsorted(T, 0.05)
    assert fuel[k50] > fuel[0] * 1.02                # FCU answers within 50 ms
    assert y(ts, r, "engine_tit")[-1] > y(ts, r, "engine_tit")[0] + 5.0
    assert y(ts, r, "engine_hp_speed")[-1] > y(ts, r, "engine_hp_speed")[0]
    assert y(ts, r, "engine_shaft_power")[-1] > y(ts, r, "engine_shaft_power")[0]
    # the speed-up of the HP spool drives the pump faster: more pump flow
    assert y(ts, r, "fcu_pump_flow")[-1] > y(ts, r, "fcu_pump_flow")[0]


def test_igv_current_below_null_closes_the_igv_and_cuts_air_flow(ts, x0):
    # below the null current the piston extends: more IGV swirl, less LPC work and flow
    step = np.where(T < 0.4, 0.2, ts.params.igv.null_current)
    r = ts.simulate(T, inputs={"igv_current": step}, x0=x0)
    angle = y(ts, r, "igv_vane_angle")
    assert angle[np.searchsorted(T, 0.4)] > angle[0] + math.radians(2)
    air = y(ts, r, "engine_air_flow")
    assert air[np.searchsorted(T, 0.2)] < air[0]
    assert np.all(np.isfinite(r.outputs))


def test_pts_current_below_null_opens_the_pts(ts, x0):
    step = np.where(T < 0.3, 0.25, ts.params.pts.null_current)
    r = ts.simulate(T, inputs={"pts_current": step}, x0=x0)
    angle = y(ts, r, "pts_vane_angle")
    assert angle[-1] > angle[0] + math.radians(1)
    assert y(ts, r, "engine_p6")[-1] < y(ts, r, "engine_p6")[0]
    assert y(ts, r, "engine_lp_speed")[-1] > y(ts, r, "engine_lp_speed")[0]


def test_trim_finds_the_fcu_current_of_a_fuel_flow(ts):
    op = trim(ts, fix={"fuel_mass_flow": 0.075}, free=["fuel_current"], hold=True)
    assert op.output("fuel_mass_flow") == pytest.approx(0.075, rel=1e-6)
    assert op.input("fuel_current") < ts.params.coupling.fuel_current_nominal
    assert op.output("engine_shaft_power") < 1118.5e3


def test_composite_parameters_address_parts():
    plant = plants.load("turboshaft", {"coupling.agb_ratio": 0.12})
    assert plant.params.coupling.agb_ratio == pytest.approx(0.12)
    with pytest.raises(ParameterError, match="part.name"):
        plants.load("turboshaft", {"agb_ratio": 0.12})
