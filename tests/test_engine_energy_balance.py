"""The engine's first law, at steady state and integrated over a transient.

Steady state: fuel heat = shaft power + exhaust enthalpy rise + mechanical losses +
combustion loss, to 1e-5 of the fuel heat. Transient: over a window [0, T] after a fuel
step,

    int (Q_fuel - P_shaft - dH_exhaust - P_mech - Q_unburnt) dt = E(T) - E(0)

with the energy stored in the model's states: the spools' kinetic energy (the PT with the
load inertia referred to it) and the gas in the combustor and the plenums, ``m e(T, f)``
each at its pressure, temperature and fuel-air ratio states with the NASA-polynomial gas
model (``e = h - R T``, sensible enthalpy from 298.15 K). The residual, relative to the
fuel energy over the window: below 1e-5 in steady state and in transients. The
stored-energy formula is written here from the parameters, independently of the plant's
equations.
"""

import math

import numpy as np
import pytest

import plants
from linearize import trim
from plants.engine import thermo

RPM = math.pi / 30.0


@pytest.fixture(scope="module")
def engine():
    return plants.load("engine")


@pytest.fixture(scope="module")
def design(engine):
    return trim(engine)


def net_power(engine, y):
    """Fuel heat minus every energy flow leaving the engine [W] (rows of outputs)."""
    col = lambda n: y[..., engine.output_index(n)]  # noqa: E731
    return (col("heat_added") - col("shaft_power") - col("exhaust_enthalpy_rise")
            - col("mechanical_losses") - col("combustion_loss"))


def gas_energy(gas, p, T, volume):
    """Internal energy ``m e(T)`` [J] of a volume of ``gas`` at ``p``, ``T``: ``m = p V /
    (R T)``, ``e = h - R T`` (sensible enthalpy from 298.15 K, the reference of the
    engine's enthalpy flows)."""
    R = float(gas.R)
    return p * volume / (R * T) * (float(gas.enthalpy(T)) - R * T)


#: the engine's gas volumes: (volume parameter, pressure, temperature, fuel-air ratio
#: state or None for air)
VOLUMES = (
    ("interstage_volume", "lpc_delivery_pressure", "lpc_delivery_temperature", None),
    ("recuperator_cold_volume", "combustor_inlet_pressure", "combustor_inlet_temperature",
     None),
    ("combustor_volume", "combustor_pressure", "turbine_inlet_temperature",
     "combustor_products_fuel_air_ratio"),
    ("hpt_exit_volume", "hpt_exit_pressure", "hpt_exit_temperature",
     "hpt_exit_fuel_air_ratio"),
    ("lpt_exit_volume", "lpt_exit_pressure", "lpt_exit_temperature",
     "lpt_exit_fuel_air_ratio"),
    ("exhaust_volume", "pt_exit_pressure", "pt_exit_temperature", "pt_exit_fuel_air_ratio"),
)


def stored_energy(engine, x):
    """Kinetic energy of the spools and internal energy of the gas volumes [J]: air in
    the station-x and station-3 plenums, the products in the combustor and the plenums
    at 5, 6 and 8, each at its pressure, temperature and fuel-air ratio states."""
    p = engine.params
    s = lambda n: float(x[engine.state_index(n)])  # noqa: E731
    pt_inertia = p.pt_inertia + p.load_inertia / p.gear_ratio**2
    kinetic = 0.5 * (p.lp_inertia * s("lp_speed")**2 + p.hp_inertia * s("hp_speed")**2
                     + pt_inertia * s("pt_speed")**2)
    gas = sum(gas_energy(thermo.AIR if far is None else thermo.SemiPerfectGas(s(far)),
                         s(pressure), s(temperature), getattr(p, volume))
              for volume, pressure, temperature, far in VOLUMES)
    return kinetic + gas


def test_steady_state_closes_to_1e5(engine, design):
    op = design
    for fraction in (None, 0.8, 0.6):
        if fraction is not None:
            op = trim(engine, fix={"pt_speed": 22500 * RPM,
                                   "shaft_power": fraction * 1118.5e3},
                      free=["fuel_flow", "load_torque"], initial=op)
        y = engine.output(op.states, op.inputs)
        assert abs(net_power(engine, y)) < 1e-5 * y[engine.output_index("heat_added")]


@pytest.mark.parametrize("factor", [1.1, 0.85])
def test_transient_first_law_closes_to_1e5(engine, design, factor):
    # dense where the combustor and plenums move (ms), coarser over the spools (s)
    t = np.unique(np.concatenate([np.linspace(0.0, 0.05, 2001),
                                  np.linspace(0.05, 3.0, 5901)]))
    r = engine.simulate(t, inputs={"fuel_flow": factor * design.input("fuel_flow")},
                        x0=design, rtol=1e-10, atol=1e-10)
    x, y = np.asarray(r.states), np.asarray(r.outputs)
    x = x if x.shape[0] == t.size else x.T
    y = y if y.shape[0] == t.size else y.T
    flow_in = np.trapezoid(net_power(engine, y), t)
    stored = stored_energy(engine, x[-1]) - stored_energy(engine, x[0])
    fuel_energy = np.trapezoid(y[:, engine.output_index("heat_added")], t)
    # the window is a real transient: the stored energy changes by far more than the bound
    assert abs(stored) > 1e-3 * fuel_energy
    # Every gas volume carries its energy (temperature state) and the products their
    # composition (fuel-air ratio states), so the stored energy m e(T, f) is exactly what
    # the flows deliver: measured -3.1e-6 (fuel +10 %) and -3.7e-6 (-15 %), the steady
    # smoothing bias of the neighbouring operating points (-3.3e-6 at design, -3.7e-6 at
    # 80 %), not the transient (docs/plants/engine.md, Energy balance in transients).
    # With pressure-only plenums and a quasi-static composition it was -6.4e-5 and 1.1e-4.
    assert abs(flow_in - stored) < 1e-5 * fuel_energy
