"""The working-fluid parameters every hydraulic plant declares (oil in the EHSA, fuel in
the FCU): declared once here, inherited by each plant's parameter set."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .parameters import ParameterSet, parameter

__all__ = ["HydraulicFluidParameters", "VACUUM_GAUGE_PRESSURE", "walther_viscosity_ratio",
           "bulk_modulus_temperature_ratio", "effective_bulk_modulus"]

#: gauge pressure of absolute vacuum [Pa] (standard atmosphere, 1.01325 bar): the hydraulic
#: pressures are gauge, and none can fall below it (the lower bound of their physical domain)
VACUUM_GAUGE_PRESSURE = -101325.0


@dataclass(frozen=True, kw_only=True)
class HydraulicFluidParameters(ParameterSet):
    """Fluid properties and the orifice constants of the element library."""

    density: float = parameter("kg/m**3", "fluid density", positive=True)
    bulk_modulus: float = parameter("Pa", "effective bulk modulus (fluid, lines, entrained "
                                    "air)", display="bar", positive=True)
    dynamic_viscosity: float = parameter("Pa*s", "fluid dynamic viscosity", display="mPa*s",
                                         positive=True)
    discharge_coefficient: float = parameter("", "orifice discharge coefficient C_d",
                                             low=0.0, low_open=True, high=1.0)
    critical_reynolds: float = parameter("", "orifice laminar/turbulent transition Re",
                                         positive=True)


# -------------------------------------- fluid property laws (the uncertainty drivers)
def walther_viscosity_ratio(temperature: float, reference: float, t1: float, nu1: float,
                            t2: float, nu2: float) -> float:
    """Kinematic viscosity at ``temperature`` over that at ``reference``, by the Walther
    relation of ASTM D341 through two measured points ``(t1, nu1)``, ``(t2, nu2)``:

    ``log10(log10(nu + 0.7)) = A - B log10(T)``, ``nu`` in mm^2/s (cSt), ``T`` in K.

    Parameters
    ----------
    temperature, reference, t1, t2 : float
        Temperatures [K].
    nu1, nu2 : float
        Kinematic viscosities at ``t1``, ``t2`` [m^2/s].
    """
    def loglog(nu):
        return math.log10(math.log10(nu * 1e6 + 0.7))

    b = (loglog(nu1) - loglog(nu2)) / (math.log10(t2) - math.log10(t1))
    a = loglog(nu1) + b * math.log10(t1)

    def nu(t):
        return 10.0 ** (10.0 ** (a - b * math.log10(t))) - 0.7

    return nu(temperature) / nu(reference)


def bulk_modulus_temperature_ratio(temperature: float, reference: float,
                                   coefficient: float) -> float:
    """Liquid bulk modulus at ``temperature`` over that at ``reference``:
    ``K(T) = K(T_ref) exp(-c (T - T_ref))`` (the isothermal secant modulus of mineral oils
    and kerosene falls by about 0.4-0.6 %/K; Totten, *Handbook of Hydraulic Fluid
    Technology*, ch. 3). Temperatures in K, ``coefficient`` in 1/K."""
    return math.exp(-coefficient * (temperature - reference))


def effective_bulk_modulus(liquid: float, air_fraction: float, pressure: float,
                           polytropic_index: float) -> float:
    """Effective bulk modulus of a liquid carrying entrained air (volume fraction
    ``air_fraction`` at ``pressure``), the two in series (Merritt, *Hydraulic Control
    Systems*, eq 2-21): ``1/K_eff = (1 - x)/K_liquid + x/(n p)``.

    Parameters
    ----------
    liquid : float
        Bulk modulus of the air-free liquid (with the line compliance) [Pa].
    air_fraction : float
        Air volume fraction [-].
    pressure : float
        Absolute pressure of the air [Pa].
    polytropic_index : float
        ``n``: 1 isothermal, 1.4 adiabatic [-].
    """
    return 1.0 / ((1.0 - air_fraction) / liquid + air_fraction / (polytropic_index * pressure))
