"""Gas properties and isentropic relations of the engine (seed sec. 3).

Perfect gases with constant specific heats, as the seed uses them (``c_p``, ``gamma`` for
air; ``c_pg``, ``gamma_g`` for the combustion gas). Constant ``c_p`` keeps the enthalpy
book-keeping exact: every component conserves ``sum(mdot * c_p * T)`` plus work and heat,
so the steady energy balance of the whole engine closes to round-off.

The temperature- and fuel-air-ratio-dependent properties below (``mixture_*``: NASA
7-coefficient polynomials of N2, O2, Ar, CO2, H2O mixed for dry air and for the products
of ``CH_1.9``) are the gas model for variable specific heats: ``c_p(T, f)``, ``R(f)``,
``gamma(T, f)``, and the sensible enthalpy and entropy function written as exact
integrals of the same ``c_p``.

Every function works on CasADi symbols and plain floats alike. Powers and roots of
quantities that a transient could drive negative go through :func:`smooth_floor`, so the
graph never produces a NaN and stays differentiable.
"""

import casadi as ca
import numpy as np

from ..elements.smooth import smooth_positive

__all__ = [
    "gas_constant",
    "stagnation_density",
    "smooth_floor",
    "softplus_floor",
    "smooth_ceiling",
    "pressure_ratio_from_isentropic_work",
    "isentropic_work_from_pressure_ratio",
    "isentropic_expansion_work",
    "expansion_ratio_from_isentropic_work",
    "compressor_efficiency",
    "nasa7_specific_heat",
    "mixture_specific_heat",
    "mixture_gas_constant",
    "mixture_heat_capacity_ratio",
    "mixture_sensible_enthalpy",
    "mixture_entropy_function",
    "AIR_MASS_FRACTIONS",
    "PRODUCT_MASS_CHANGE",
    "STOICHIOMETRIC_FUEL_AIR_RATIO",
    "FUEL_HYDROGEN_CARBON_RATIO",
    "REFERENCE_TEMPERATURE",
    "GAS_MODEL_RANGE",
    "temperature_from_enthalpy",
    "isentropic_pressure_ratio",
    "complete_combustion_temperature",
    "internal_energy_composition_slopes",
    "burnt_mass_fraction",
]


def gas_constant(cp, gamma):
    """Specific gas constant ``R = c_p (gamma - 1) / gamma`` [J/(kg K)]."""
    return cp * (gamma - 1.0) / gamma


def stagnation_density(p, T, R):
    """Stagnation density ``rho_o = p_o / (R T_o)`` [kg/m^3] (the ``rho_o1`` of eqs 4-5).

    Parameters
    ----------
    p : float or SX
        Total pressure [Pa].
    T : float or SX
        Total temperature [K].
    R : float or SX
        Gas constant [J/(kg K)].
    """
    return p / (R * T)


def smooth_floor(x, floor, eps):
    """A smooth ``max(x, floor)``: ``floor + smooth_positive(x - floor, eps)``.

    Used to keep bases of fractional powers and arguments of square roots positive when a
    transient leaves the modelled range; exact (to ``eps``) inside the range.
    """
    return floor + smooth_positive(x - floor, eps)


def softplus_floor(x, floor, eps):
    """A smooth ``max(x, floor)`` that is exact far from the floor:
    ``floor + eps ln(1 + exp((x - floor) / eps))``.

    Notes
    -----
    Evaluated as ``floor + eps [max(z, 0) + ln(1 + exp(-|z|))]``, ``z = (x - floor) /
    eps`` (no overflow). Unlike :func:`smooth_floor`, whose error above the floor decays
    only as ``eps^2 / (4 (x - floor))``, the error here is ``eps exp(-z)``: below 1e-15
    of ``x`` once ``x - floor > 40 eps``. Used where a guard must not move an operating
    state (a temperature guard's 1e-3 K at 300 K is an energy leak of 1e-5 of the fuel
    heat at ground idle).
    """
    z = (x - floor) / eps
    return floor + eps * (ca.fmax(z, 0.0) + ca.log1p(ca.exp(-ca.fabs(z))))


def smooth_ceiling(x, ceiling, eps):
    """A smooth ``min(x, ceiling)``: ``ceiling - smooth_positive(ceiling - x, eps)``."""
    return ceiling - smooth_positive(ceiling - x, eps)


def pressure_ratio_from_isentropic_work(w_is, cp, T_in, gamma, floor=0.05, ceiling=3.0):
    """Compressor (stage) total-pressure ratio from its isentropic work (seed eqs 7, 10, 11).

    Notes
    -----
    .. math:: \\pi = \\left[1 + \\frac{\\Delta h_{is}}{c_p T_{o1}}\\right]^{\\gamma/(\\gamma-1)}

    The seed writes it for ``N`` similar stages with ``Delta h_is = N eta_s lambda
    Delta h_os``; here it is applied stage by stage (stage stacking). The bracket is
    floored smoothly at ``floor`` (a stage whose losses exceed its work throttles, it does
    not produce a NaN) and capped smoothly at ``ceiling`` (a stage pressure ratio of at
    most ``3^3.5 = 47``; design stages are near 1.3), so that no state, however far out of
    range, overflows.

    Parameters
    ----------
    w_is : float or SX
        Isentropic enthalpy rise [J/kg].
    cp : float
        [J/(kg K)].
    T_in : float or SX
        Inlet total temperature [K].
    gamma : float
    """
    base = smooth_ceiling(smooth_floor(1.0 + w_is / (cp * T_in), floor, 1e-3), ceiling, 1e-3)
    return base ** (gamma / (gamma - 1.0))


def isentropic_work_from_pressure_ratio(cp, T_in, pr, gamma):
    """Isentropic compression work ``c_p T_in (pi^((gamma-1)/gamma) - 1)`` [J/kg] (eq 8
    without the efficiency)."""
    return cp * T_in * (pr ** ((gamma - 1.0) / gamma) - 1.0)


def isentropic_expansion_work(cp, T_in, pr, gamma):
    """Isentropic expansion work [J/kg] over a turbine of expansion ratio ``pr`` (> 1).

    Notes
    -----
    .. math:: \\Delta h_{is} = c_{pg} T_{in} \\left(1 - \\pi^{-(\\gamma_g-1)/\\gamma_g}\\right)

    the inverse of seed eqs 24-25 (``pi_t`` there is the outlet/inlet ratio, below one)
    and the bracket of eq 33.
    """
    return cp * T_in * (1.0 - pr ** (-(gamma - 1.0) / gamma))


def expansion_ratio_from_isentropic_work(cp, T_in, work, gamma):
    """Turbine expansion ratio ``p_in / p_out`` (> 1) of an isentropic enthalpy drop
    ``work`` [J/kg]: the inverse of :func:`isentropic_expansion_work`.

    Notes
    -----
    .. math:: \\pi = \\left(1 - \\frac{\\Delta h_{is}}{c_{pg} T_{in}}
              \\right)^{-\\gamma_g/(\\gamma_g-1)}

    (seed eqs 24-25 solved for the pressure ratio). For floats in the design-point
    sizing; ``work`` must stay below ``c_p T_in``.
    """
    return (1.0 - work / (cp * T_in)) ** (-gamma / (gamma - 1.0))


def compressor_efficiency(cp, T_in, pr, gamma, work):
    """Isentropic efficiency ``c_p T_in (pi^((gamma-1)/gamma) - 1) / W`` (eq 8 solved for
    ``eta``). ``work`` [J/kg] is floored smoothly at 1 J/kg."""
    return isentropic_work_from_pressure_ratio(cp, T_in, pr, gamma) / smooth_floor(
        work, 1.0, 0.1)


# ------------------------------------------------------- temperature-dependent gas model
# NASA 7-coefficient polynomials c_p/R_u = a1 + a2 T + a3 T^2 + a4 T^3 + a5 T^4 (the format
# of McBride, Gordon & Reno, NASA TM-4513, 1993; the NASA Glenn successor tables are
# McBride, Zehe & Gordon, NASA/TP-2002-211556), the coefficients as in the GRI-Mech 3.0
# thermodynamic data: (high range 1000-3500 K, low range 200-1000 K, molar mass kg/kmol).
_UNIVERSAL_GAS_CONSTANT = 8314.46261815324  # J/(kmol K)
_NASA7 = {
    "N2": ((2.92664, 1.4879768e-03, -5.68476e-07, 1.0097038e-10, -6.753351e-15),
           (3.298677, 1.4082404e-03, -3.963222e-06, 5.641515e-09, -2.444854e-12), 28.014),
    "O2": ((3.28253784, 1.48308754e-03, -7.57966669e-07, 2.09470555e-10, -2.16717794e-14),
           (3.78245636, -2.99673416e-03, 9.84730201e-06, -9.68129509e-09, 3.24372837e-12),
           31.998),
    "Ar": ((2.5, 0.0, 0.0, 0.0, 0.0), (2.5, 0.0, 0.0, 0.0, 0.0), 39.95),
    "CO2": ((3.85746029, 4.41437026e-03, -2.21481404e-06, 5.23490188e-10, -4.72084164e-14),
            (2.35677352, 8.98459677e-03, -7.12356269e-06, 2.45919022e-09, -1.43699548e-13),
            44.009),
    "H2O": ((3.03399249, 2.17691804e-03, -1.64072518e-07, -9.7041987e-11, 1.68200992e-14),
            (4.19864056, -2.0364341e-03, 6.52040211e-06, -5.48797062e-09, 1.77197817e-12),
            18.015),
}
#: Dry air by mass (N2, O2, Ar, CO2), standard composition.
AIR_MASS_FRACTIONS = {"N2": 0.7552, "O2": 0.2314, "Ar": 0.0129, "CO2": 0.0005}
#: Hydrogen-carbon ratio ``y`` of the fuel ``CH_y`` (kerosene / JP-8 / diesel, about
#: C12H23: ``y = 1.9``).
FUEL_HYDROGEN_CARBON_RATIO = 1.9
_FUEL_MOLAR_MASS = 12.011 + FUEL_HYDROGEN_CARBON_RATIO * 1.008
#: Change of the species masses per kg of fuel burnt completely, ``CH_y + (1 + y/4) O2 ->
#: CO2 + y/2 H2O`` [kg/kg fuel] (sums to one).
PRODUCT_MASS_CHANGE = {
    "CO2": 44.009 / _FUEL_MOLAR_MASS,
    "H2O": 0.5 * FUEL_HYDROGEN_CARBON_RATIO * 18.015 / _FUEL_MOLAR_MASS,
    "O2": -(1.0 + 0.25 * FUEL_HYDROGEN_CARBON_RATIO) * 31.998 / _FUEL_MOLAR_MASS,
}
#: Stoichiometric fuel-air ratio of ``CH_y`` in dry air (0.0683 for ``y = 1.9``).
STOICHIOMETRIC_FUEL_AIR_RATIO = AIR_MASS_FRACTIONS["O2"] / -PRODUCT_MASS_CHANGE["O2"]
#: Reference temperature of the sensible enthalpy [K].
REFERENCE_TEMPERATURE = 298.15
#: Temperature range of the fitted mixture polynomials [K].
GAS_MODEL_RANGE = (200.0, 3000.0)
_FIT_DEGREE = 5
_TAU = 1000.0  # K, the polynomials are in T / 1000 K for conditioning


def nasa7_specific_heat(species, T):
    """``c_p`` [J/(kg K)] of one species from its two-range NASA 7-coefficient polynomial
    (floats or arrays; the reference data the mixture fits are made from)."""
    high, low, molar_mass = _NASA7[species]
    T = np.asarray(T, dtype=float)
    poly = np.where(T >= 1000.0, np.polyval(high[::-1], T), np.polyval(low[::-1], T))
    return _UNIVERSAL_GAS_CONSTANT / molar_mass * poly


def _fit_mixture(mass_fractions):
    """Least-squares polynomial in ``T/1000`` (degree ``_FIT_DEGREE``, over
    ``GAS_MODEL_RANGE``) of ``sum_i Y_i c_p,i(T)`` [J/(kg K)]; one smooth polynomial
    instead of the two NASA ranges, so that ``c_p`` is differentiable at 1000 K."""
    T = np.linspace(*GAS_MODEL_RANGE, 600)
    cp = sum(y * nasa7_specific_heat(s, T) for s, y in mass_fractions.items())
    return np.polynomial.polynomial.polyfit(T / _TAU, cp, _FIT_DEGREE)


# Mixture = (1 kg air + f kg fuel burnt): c_p = (A(T) + f B(T)) / (1 + f), the same for
# R and h (mass fractions are linear in f); A, B precomputed once here, so the symbolic
# graph is two short polynomials, no loop over species.
_AIR_CP_COEFFS = _fit_mixture(AIR_MASS_FRACTIONS)
_PRODUCT_CP_COEFFS = _fit_mixture(PRODUCT_MASS_CHANGE)
_AIR_R = _UNIVERSAL_GAS_CONSTANT * sum(y / _NASA7[s][2] for s, y in AIR_MASS_FRACTIONS.items())
_PRODUCT_R = _UNIVERSAL_GAS_CONSTANT * sum(y / _NASA7[s][2]
                                           for s, y in PRODUCT_MASS_CHANGE.items())


def _horner(coeffs, x):
    """``sum_k c_k x^k`` by Horner's rule (floats or SX; coefficients floats or SX)."""
    acc = 0.0 * x + coeffs[-1]
    for c in coeffs[-2::-1]:
        acc = acc * x + c
    return acc


def _burnt_fraction(far):
    """The fuel-air ratio that sets the composition: ``far`` capped smoothly at
    stoichiometric (fuel beyond it is not burnt) and floored at zero."""
    return smooth_ceiling(smooth_floor(far, 0.0, 1e-6), STOICHIOMETRIC_FUEL_AIR_RATIO, 1e-6)


def _enthalpy_coeffs(coeffs):
    """Coefficients (in ``x = T/1000``) of ``h = int_298.15^T c_p dT`` [J/kg]."""
    ic = np.concatenate([[0.0], coeffs / np.arange(1, len(coeffs) + 1)]) * _TAU
    ic[0] = -np.polynomial.polynomial.polyval(REFERENCE_TEMPERATURE / _TAU, ic)
    return ic


def _entropy_coeffs(coeffs):
    """``(c_0, rest)`` of ``phi = c_0 ln(T/298.15) + rest(x)`` [J/(kg K)] (``rest`` zero
    at 298.15 K), the integral ``int c_p / T dT`` of the polynomial ``c_p``."""
    rest = np.concatenate([[0.0], coeffs[1:] / np.arange(1, len(coeffs))])
    rest[0] = -np.polynomial.polynomial.polyval(REFERENCE_TEMPERATURE / _TAU, rest)
    return float(coeffs[0]), rest


_AIR_DCP_COEFFS = np.polynomial.polynomial.polyder(_AIR_CP_COEFFS) / _TAU
_PRODUCT_DCP_COEFFS = np.polynomial.polynomial.polyder(_PRODUCT_CP_COEFFS) / _TAU
_AIR_H_COEFFS = _enthalpy_coeffs(_AIR_CP_COEFFS)
_PRODUCT_H_COEFFS = _enthalpy_coeffs(_PRODUCT_CP_COEFFS)
_AIR_PHI = _entropy_coeffs(_AIR_CP_COEFFS)
_PRODUCT_PHI = _entropy_coeffs(_PRODUCT_CP_COEFFS)


def _clamped(T):
    """``T`` clamped to ``GAS_MODEL_RANGE``, where the polynomials are evaluated."""
    return ca.fmin(ca.fmax(T, GAS_MODEL_RANGE[0]), GAS_MODEL_RANGE[1])


def _newton_step(T, residual, slope):
    """One Newton step ``T - r / (dr/dT)``, the relative step limited smoothly to 1/2
    (``T (1 - tanh(2 r / (T dr/dT)) / 2)``, Newton's step to second order), so the
    iterate stays positive and finite for any input."""
    return T * (1.0 - 0.5 * ca.tanh(2.0 * residual / (T * slope)))


def _newton_log_step(T, residual, slope):
    """One Newton step on ``ln T``: ``T exp(-r / (dr/dlnT))``, the step limited smoothly
    to a factor ``e`` (``tanh``), so the iterate stays positive and finite."""
    return T * ca.exp(ca.tanh(-residual / slope))


class SemiPerfectGas:
    """Thermally perfect gas of fixed composition: air (``far = 0``) or the products of
    ``CH_1.9`` burnt at fuel-air ratio ``far`` in dry air (NASA 7-coefficient species
    data, :func:`mixture_specific_heat`).

    Properties (``T`` [K], floats or SX): :meth:`specific_heat`, :meth:`enthalpy`
    (sensible, from 298.15 K, the exact integral of ``c_p``), :meth:`entropy_function`,
    and their inverses by a fixed number of Newton steps. The mixture coefficients
    ``(a_k + f b_k)/(1 + f)`` are formed once per gas, so every property is one Horner
    polynomial. Outside ``GAS_MODEL_RANGE`` (200-3000 K) ``c_p`` is held at its edge
    value and ``h``, ``phi`` continue as its exact integrals (no NaN, ``dh/dT = c_p``
    everywhere; smooth inside the range).
    """

    def __init__(self, far=0.0):
        if isinstance(far, (int, float)) and far == 0.0:
            f, w = 0.0, 1.0
            mix = lambda a, b: [float(x) for x in a]  # noqa: E731
        else:
            f = _burnt_fraction(far)
            w = 1.0 / (1.0 + f)
            mix = lambda a, b: [(float(x) + f * float(y)) * w for x, y in zip(a, b)]  # noqa: E731
        self.far = f
        self.R = (_AIR_R + f * _PRODUCT_R) * w
        self._cp = mix(_AIR_CP_COEFFS, _PRODUCT_CP_COEFFS)
        self._dcp = mix(_AIR_DCP_COEFFS, _PRODUCT_DCP_COEFFS)
        self._h = mix(_AIR_H_COEFFS, _PRODUCT_H_COEFFS)
        self._phi0 = mix([_AIR_PHI[0]], [_PRODUCT_PHI[0]])[0]
        self._phi = mix(_AIR_PHI[1], _PRODUCT_PHI[1])
        lo, hi = GAS_MODEL_RANGE
        self._cp_lo = _horner(self._cp, lo / _TAU)
        self._cp_hi = _horner(self._cp, hi / _TAU)

    def specific_heat(self, T):
        """``c_p(T)`` [J/(kg K)]."""
        return _horner(self._cp, _clamped(T) / _TAU)

    def specific_heat_slope(self, T):
        """``dc_p/dT`` [J/(kg K^2)] inside the range (the polynomial's derivative), for
        the second-order guesses of the inversions."""
        return _horner(self._dcp, _clamped(T) / _TAU)

    def heat_capacity_ratio(self, T):
        """``gamma = c_p / (c_p - R)``."""
        cp = self.specific_heat(T)
        return cp / (cp - self.R)

    def enthalpy(self, T):
        """Sensible enthalpy ``h(T) = int_298.15^T c_p dT`` [J/kg]."""
        lo, hi = GAS_MODEL_RANGE
        return (_horner(self._h, _clamped(T) / _TAU) + self._cp_hi * ca.fmax(T - hi, 0.0)
                + self._cp_lo * ca.fmin(T - lo, 0.0))

    def entropy_function(self, T):
        """``phi(T) = int_298.15^T c_p / T dT`` [J/(kg K)] (``T > 0``)."""
        lo, hi = GAS_MODEL_RANGE
        tc = _clamped(T)
        return (self._phi0 * ca.log(tc / REFERENCE_TEMPERATURE) + _horner(self._phi, tc / _TAU)
                + self._cp_hi * ca.log(ca.fmax(T, hi) / hi)
                + self._cp_lo * ca.log(ca.fmin(T, lo) / lo))

    def temperature_from_enthalpy(self, h, guess, steps=3):
        """``T`` with ``h(T) = h``: ``steps`` Newton steps (:func:`_newton_step`) from
        ``guess`` (floored at 50 K). Quadratic with ``|c_p'| / (2 c_p) < 2e-4 1/K``: a
        guess 10 K off is within 2e-10 K after two steps, 1e-12 after three."""
        T = smooth_floor(guess, 50.0, 1.0)
        for _ in range(steps):
            T = _newton_step(T, self.enthalpy(T) - h, self.specific_heat(T))
        return T

    def temperature_from_entropy_function(self, phi, guess, steps=3):
        """``T`` with ``phi(T) = phi``: ``steps`` Newton steps on ``ln T`` (``dphi/dlnT =
        c_p``) from ``guess`` (floored at 50 K)."""
        T = smooth_floor(guess, 50.0, 1.0)
        for _ in range(steps):
            T = _newton_log_step(T, self.entropy_function(T) - phi, self.specific_heat(T))
        return T


class PerfectGas:
    """Calorically perfect gas (constant ``c_p``, ``gamma``), with the interface of
    :class:`SemiPerfectGas` in closed form: ``h = c_p (T - 298.15)``, ``phi = c_p
    ln(T / 298.15)`` and their exact inverses. The seed's gas model; kept for the element
    tests and hand calculations."""

    def __init__(self, cp, gamma):
        self.cp, self.gamma = cp, gamma
        self.R = gas_constant(cp, gamma)
        self.far = 0.0

    def specific_heat(self, T):
        return self.cp + 0.0 * T

    def specific_heat_slope(self, T):
        return 0.0 * T

    def heat_capacity_ratio(self, T):
        return self.gamma + 0.0 * T

    def enthalpy(self, T):
        return self.cp * (T - REFERENCE_TEMPERATURE)

    def entropy_function(self, T):
        return self.cp * ca.log(T / REFERENCE_TEMPERATURE)

    def temperature_from_enthalpy(self, h, guess=None, steps=0):
        return REFERENCE_TEMPERATURE + h / self.cp

    def temperature_from_entropy_function(self, phi, guess=None, steps=0):
        return REFERENCE_TEMPERATURE * ca.exp(phi / self.cp)


#: Dry air, the gas of the intake and compressors.
AIR = SemiPerfectGas(0.0)


def burnt_mass_fraction(far):
    """Mass fraction of the burnt fuel in a gas of fuel-air ratio ``far``, ``y = f / (1 +
    f)`` [-]: the conserved quantity of the composition (mixing is linear in ``y``, and so
    are ``c_p``, ``R``, ``h`` of :class:`SemiPerfectGas`)."""
    return far / (1.0 + far)


_COMPOSITION_SLOPES = []


def internal_energy_composition_slopes(T, far):
    """``(de/df, dR/df)`` of :class:`SemiPerfectGas` ``(far)`` at fixed ``T``: the change
    of the specific internal energy ``e = h - R T`` [J/kg] and of the gas constant
    [J/(kg K)] with the fuel-air ratio (per unit ``f``, through the composition's smooth
    floor and stoichiometric cap).

    Notes
    -----
    With ``c_p = (A + f B)/(1 + f)`` (Walsh & Fletcher form), ``de/df = (e_B - e_A) / (1 +
    f)^2`` inside the range of the cap; written here as the exact derivative of the same
    expressions (one CasADi function, evaluated on floats or inlined on SX), so a volume's
    energy balance (:func:`plants.engine.volume.gas_volume_rates`) differentiates exactly
    the ``e(T, f)`` it stores.
    """
    if not _COMPOSITION_SLOPES:
        Ts, fs = ca.SX.sym("T"), ca.SX.sym("f")
        gas = SemiPerfectGas(fs)
        e = gas.enthalpy(Ts) - gas.R * Ts
        _COMPOSITION_SLOPES.append(ca.Function(
            "internal_energy_composition_slopes", [Ts, fs],
            [ca.jacobian(e, fs), ca.jacobian(gas.R, fs)]))
    de_df, dR_df = _COMPOSITION_SLOPES[0](T, far)
    if isinstance(T, (int, float)) and isinstance(far, (int, float)):
        return float(de_df), float(dR_df)
    return de_df, dR_df


def gas_model(gas=None, cp=None, gamma=None):
    """The gas an element uses: ``gas`` if given, else a :class:`PerfectGas` of ``cp``,
    ``gamma`` if given, else :data:`AIR`."""
    if gas is not None:
        return gas
    if cp is not None:
        return PerfectGas(cp, gamma)
    return AIR


def exit_temperature_from_work(gas, T_in, work, steps=2, h_in=None, cp_in=None):
    """Exit total temperature [K] of a flow that receives the specific work ``work``
    [J/kg] (< 0: gives it): the steady first law ``h(T_out) = h(T_in) + W`` (seed eq 9
    for compressors, eqs 22-23 for turbines, with ``h`` instead of ``c_p T``).

    Notes
    -----
    ``steps`` Newton steps from the second-order guess ``T_in + W/c_p - c_p' W^2 / (2
    c_p^3)`` (at ``T_in``; its error is of third order in ``W``: 1e-3 K for a stage's
    40 K, 0.1 K for a turbine's 200 K): one step is exact to 1e-10 K for a compressor
    stage, two to 1e-12 K for a turbine. ``h_in``, ``cp_in``: ``h(T_in)``, ``c_p(T_in)``
    if the caller has them (shared, a leaner graph).
    """
    h_in = gas.enthalpy(T_in) if h_in is None else h_in
    cp_in = gas.specific_heat(T_in) if cp_in is None else cp_in
    rise = work / cp_in
    guess = T_in + rise * (1.0 - 0.5 * gas.specific_heat_slope(T_in) * rise / cp_in)
    return gas.temperature_from_enthalpy(h_in + work, guess, steps)


def isentropic_temperature(gas, T_in, pressure_ratio, steps=2, phi_in=None, cp_in=None):
    """Temperature [K] after an isentropic change of total-pressure ratio ``p_out/p_in``:
    ``phi(T_is) = phi(T_in) + R ln(pi)``, by ``steps`` Newton steps on ``ln T`` from the
    second-order guess ``ln(T/T_in) = s/c_p - T c_p' s^2 / (2 c_p^3)``, ``s = R ln(pi)``
    (exact to 1e-9 K after two steps for a turbine's expansion)."""
    phi_in = gas.entropy_function(T_in) if phi_in is None else phi_in
    cp_in = gas.specific_heat(T_in) if cp_in is None else cp_in
    y = gas.R * ca.log(pressure_ratio) / cp_in
    y = y * (1.0 - 0.5 * T_in * gas.specific_heat_slope(T_in) * y / cp_in)
    return gas.temperature_from_entropy_function(phi_in + gas.R * ca.log(pressure_ratio),
                                                 T_in * ca.exp(y), steps)


def isentropic_enthalpy_change(gas, T_in, pressure_ratio, steps=2, h_in=None):
    """Isentropic enthalpy change ``h(T_is) - h(T_in)`` [J/kg] for the pressure ratio
    ``p_out / p_in`` (> 1: compression work, eq 8 without the efficiency; < 1: minus the
    expansion work of eqs 24-25, 33)."""
    h_in = gas.enthalpy(T_in) if h_in is None else h_in
    return gas.enthalpy(isentropic_temperature(gas, T_in, pressure_ratio, steps)) - h_in


def pressure_ratio_of_isentropic_work(gas, T_in, w_is, floor=0.05, ceiling=3.0, steps=1,
                                      h_in=None, cp_in=None):
    """Compressor (stage) total-pressure ratio from its isentropic work (seed eqs 7, 10,
    11 with variable ``c_p``).

    Notes
    -----
    ``T_is = T(h(T_o1) + Delta h_is)``, ``pi = exp((phi(T_is) - phi(T_o1)) / R)``; with
    constant ``c_p`` this is ``(1 + Delta h_is/(c_p T_o1))^(gamma/(gamma-1))``. The
    temperature ratio ``T_is / T_o1`` is floored smoothly at ``floor`` (a stage whose
    losses exceed its work throttles, it does not produce a NaN) and capped at
    ``ceiling`` (design stages are near 1.1), so that no state overflows. ``T_is`` by
    :func:`exit_temperature_from_work` (``steps`` Newton steps; one is exact to 1e-10 K
    for a stage).
    """
    T_is = exit_temperature_from_work(gas, T_in, w_is, steps, h_in, cp_in)
    ratio = smooth_ceiling(smooth_floor(T_is / T_in, floor, 1e-3), ceiling, 1e-3)
    return ca.exp((gas.entropy_function(ratio * T_in) - gas.entropy_function(T_in)) / gas.R)


def isentropic_efficiency(gas, T_in, pressure_ratio, work, steps=2):
    """Compressor isentropic efficiency ``(h(T_is) - h(T_in)) / W`` (eq 8 solved for
    ``eta``, variable ``c_p``); ``work`` [J/kg] floored smoothly at 1 J/kg."""
    return isentropic_enthalpy_change(gas, T_in, pressure_ratio, steps) / smooth_floor(
        work, 1.0, 0.1)


def mixture_specific_heat(T, far):
    """Specific heat ``c_p(T, f)`` [J/(kg K)] of air (``f = 0``) or of the products of
    ``CH_1.9`` burnt at fuel-air ratio ``f`` in air.

    Notes
    -----
    .. math:: c_p(T, f) = \\frac{A(T) + f\\,B(T)}{1 + f}

    ``A`` is the mass-weighted NASA 7-coefficient ``c_p`` of dry air, ``B`` the change per
    kg of fuel (``CO2``, ``H2O`` formed, ``O2`` consumed), each fitted by one degree-5
    polynomial in ``T/1000`` over 200-3000 K (within 0.5 % of the two-range tables; the
    form of Walsh & Fletcher, Gas Turbine Performance, 2nd ed., ch. 3). ``f`` above
    stoichiometric counts as stoichiometric; no dissociation.

    Parameters
    ----------
    T : float or SX
        Temperature [K].
    far : float or SX
        Fuel-air ratio (0 for air).
    """
    return SemiPerfectGas(far).specific_heat(T)


def mixture_gas_constant(far):
    """Gas constant ``R(f) = (R_A + f R_B) / (1 + f)`` [J/(kg K)] of air or the products
    at fuel-air ratio ``f`` (``R_u sum Y_i / M_i``; 287.05 J/(kg K) for air)."""
    return SemiPerfectGas(far).R


def mixture_heat_capacity_ratio(T, far):
    """``gamma(T, f) = c_p / (c_p - R)`` of air or the products (see
    :func:`mixture_specific_heat`)."""
    return SemiPerfectGas(far).heat_capacity_ratio(T)


def mixture_sensible_enthalpy(T, far):
    """Sensible enthalpy ``h(T, f) = int_{298.15 K}^T c_p(T', f) dT'`` [J/kg], exactly the
    integral of :func:`mixture_specific_heat` (so that ``dh/dT = c_p`` and every energy
    balance written with ``h`` closes with the same ``c_p``)."""
    return SemiPerfectGas(far).enthalpy(T)


def mixture_entropy_function(T, far):
    """Entropy function ``phi(T, f) = int_{298.15 K}^T c_p / T' dT'`` [J/(kg K)]: an
    isentropic change from ``T_1`` to ``T_2`` has ``ln(p_2/p_1) = (phi_2 - phi_1) / R``.

    Notes
    -----
    With ``c_p = sum_k c_k x^k`` (``x = T/1000``): ``phi = c_0 ln(x) + sum_{k>=1} c_k x^k
    / k`` (minus its value at 298.15 K); ``T`` must be positive (the engine's guarded
    temperatures are).
    """
    return SemiPerfectGas(far).entropy_function(T)


def temperature_from_enthalpy(h, far, T_guess, iterations=3):
    """Temperature [K] of sensible enthalpy ``h`` [J/kg] at fuel-air ratio ``f``: the inverse
    of :func:`mixture_sensible_enthalpy` by ``iterations`` Newton steps (on ``ln T``) from
    ``T_guess`` (:meth:`SemiPerfectGas.temperature_from_enthalpy`)."""
    return SemiPerfectGas(far).temperature_from_enthalpy(h, T_guess, iterations)


def isentropic_pressure_ratio(T_in, T_out, far):
    """Pressure ratio ``p_out / p_in`` of an isentropic change from ``T_in`` to ``T_out``
    with variable ``c_p``: ``exp((phi(T_out) - phi(T_in)) / R)`` (see
    :func:`mixture_entropy_function`)."""
    gas = SemiPerfectGas(far)
    return ca.exp((gas.entropy_function(T_out) - gas.entropy_function(T_in)) / gas.R)


def complete_combustion_temperature(T_air, far, heating_value, efficiency=1.0):
    """Adiabatic temperature [K] of the products of complete combustion (no dissociation)
    of ``CH_1.9`` at fuel-air ratio ``f`` with air at ``T_air`` [K].

    Notes
    -----
    The steady first law of the combustor with the sensible enthalpies of
    :func:`mixture_sensible_enthalpy` (the fuel's sensible heat neglected, the lower
    heating value ``H_u`` [J/kg] released at 298.15 K)::

        (1 + f) h(T_4, f) = h(T_air, 0) + eta f_b H_u        f_b = min(f, f_st)

    Above stoichiometric only ``f_st`` burns. Without dissociation this is an upper
    bound of the equilibrium flame temperature; the gap is a few kelvin lean and about
    100-200 K near stoichiometric.
    """
    f_b = smooth_ceiling(smooth_floor(far, 0.0, 1e-6), STOICHIOMETRIC_FUEL_AIR_RATIO, 1e-6)
    h4 = (mixture_sensible_enthalpy(T_air, 0.0) + efficiency * f_b * heating_value) / (1.0 + far)
    guess = T_air + efficiency * f_b * heating_value / ((1.0 + far) * 1250.0)
    return temperature_from_enthalpy(h4, far, guess, iterations=5)
