"""Engine outer loop: PT speed governor through the FCU loop, limiters, vane schedules.

- :func:`governor_loop`: a :class:`~design.loops.FeedbackLoop` from fuel demand to PT
  (output-shaft) speed: a linear engine model (``fuel_flow`` and ``load_torque`` ->
  ``pt_speed``) behind the closed FCU loop, modelled as a fuel actuator
  (:func:`fuel_actuator`: a first-order lag at the FCU loop's achieved bandwidth). The
  governor is tuned with :func:`design.tuning.tune` like the position loops (default
  spec: BW ~2 rad/s, PM >= 60 deg; NASA TTECTrA tunes its PI loops the same way).
- :func:`governor_schedule`: governor gains over power (the engine trimmed at fuel
  fractions with the PT speed held, then linearized exactly).
- :func:`corrected_governor_schedule`: governor gains over corrected HP speed
  ``N_HP / sqrt(theta)`` (TTECTrA-style), tuned on the ISA day; the gains act on the
  corrected PT-speed error (:func:`corrected_gain_factor`), so one table serves every day
  (:func:`validate_corrected_schedule` checks it at any ambient).
- :class:`LimiterSelection`: governor, TIT, HP-speed and PT-speed limiter PIs combined by
  min selection, bounded by the acceleration and deceleration schedules
  (:mod:`design.protection`) and the fuel limits, the AGTF30 arrangement, behind the
  limiters' sensors (:data:`SENSOR_TIME_CONSTANTS`); each
  non-selected integrator tracks the selected demand (back-calculation), so switching is
  bumpless. CasADi graph + ``control.NonlinearIOSystem``.
- :class:`VaneSchedule`: IGV and PTS angle against corrected gas-generator speed
  ``N_HP / sqrt(T_1 / 288.15 K)``, interpolated and clamped (numbers assumed; see
  ``docs/design.md``).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import casadi as ca
import control
import numpy as np

import plants
from linearize import linearize, nominal_operating_point, trim
from plants.engine.corrected import REFERENCE_TEMPERATURE
from plants.errors import TurboctlError

from .analysis import loop_metrics
from .controllers import Controller
from .ecu import Ecu, Lvdt
from .engine_schedules import corrected_speed
from .errors import DesignError
from .loops import FeedbackLoop, select_channels
from .registry import default_spec
from .scheduling import schedule_from_models
from .selection import GovernorGainSchedule, selection_graph
from .selection import corrected_gain_factor as _corrected_gain_factor
from .specs import LoopSpec
from .tuning import Design, spec_table, tune

__all__ = ["STANDARD_TEMPERATURE", "coupled_available", "coupled_governor_loop",
           "corrected_gain_factor", "corrected_governor_loop", "corrected_operating_point",
           "corrected_governor_schedule",
           "corrected_schedule_controller", "validate_corrected_schedule",
           "CORRECTED_SPEED_GRID", "VALIDATION_SPEEDS",
           "coupled_governor_schedule", "default_vane_schedules", "engine_linearization",
           "engine_outer_loop", "fuel_actuator", "SENSOR_TIME_CONSTANTS",
           "PT_SPEED_LIMITER_FRACTION", "PT_SPEED_LIMITER_BAND", "SENSOR_COMPENSATION",
           "governor_loop", "governor_loop_default",
           "governor_loop_from_plant", "governor_schedule", "limiter_loop", "LimiterSelection",
           "VaneSchedule", "GovernorGainSchedule", "shipped_governor_schedule",
           "GOVERNOR_SCHEDULE_ARTIFACT"]

STANDARD_TEMPERATURE = REFERENCE_TEMPERATURE


def fuel_actuator(bandwidth: float = 2 * math.pi * 20.0,
                  fcu_design: Design | None = None) -> control.StateSpace:
    """The closed FCU loop seen by the governor: ``fuel_demand`` -> ``fuel_flow``, unit
    DC gain, first-order lag at ``bandwidth`` [rad/s] (or at the achieved bandwidth of
    ``fcu_design``, when given and stable)."""
    if fcu_design is not None and fcu_design.metrics.get("stable"):
        bandwidth = 2 * math.pi * float(fcu_design.metrics["bandwidth_hz"])
    if not bandwidth > 0:
        raise DesignError(f"fuel actuator bandwidth={bandwidth}: must be > 0")
    return control.ss([[-bandwidth]], [[bandwidth]], [[1.0]], [[0.0]],
                      inputs=["fuel_demand"], outputs=["fuel_flow"],
                      states=["fcu_loop_lag"], name="fuel_actuator")


def _series_actuator(engine: control.StateSpace, actuator: control.StateSpace,
                     fuel: str, other_inputs: list[str], output: str) -> control.StateSpace:
    g = select_channels(engine, [fuel] + other_inputs, [output])
    na, ng = actuator.nstates, g.nstates
    a = np.zeros((na + ng, na + ng))
    a[:na, :na] = actuator.A
    a[na:, :na] = g.B[:, :1] @ actuator.C
    a[na:, na:] = g.A
    b = np.zeros((na + ng, 1 + len(other_inputs)))
    b[:na, :1] = actuator.B
    b[na:, :1] = g.B[:, :1] @ actuator.D
    b[na:, 1:] = g.B[:, 1:]
    c = np.hstack([g.D[:, :1] @ actuator.C, g.C])
    d = np.hstack([g.D[:, :1] @ actuator.D, g.D[:, 1:]])
    return control.ss(a, b, c, d, inputs=["fuel_demand"] + other_inputs, outputs=[output],
                      states=list(actuator.state_labels) + list(g.state_labels),
                      name="engine_with_fcu")


def governor_loop(engine: control.StateSpace, *, actuator: control.StateSpace | None = None,
                  output: str = "pt_speed", fuel: str = "fuel_flow",
                  disturbance: str | None = "load_torque", ecu: Ecu | None = None,
                  bias: float = 0.0, fuel_limits: tuple[float, float] = (0.0, 1.0),
                  operating_point: Mapping | None = None, name: str = "governor",
                  ) -> FeedbackLoop:
    """The governor loop: fuel demand -> (FCU loop) -> engine -> ``output``.

    Parameters
    ----------
    engine : control.StateSpace
        Linear engine, inputs include ``fuel`` (and ``disturbance``), output ``output``.
    actuator : control.StateSpace, optional
        ``fuel_demand -> fuel_flow``; default :func:`fuel_actuator`.
    bias : float
        Fuel flow at the operating point [kg/s].
    fuel_limits : (float, float)
        Fuel demand limits [kg/s] (the ECU's actuator limits for this loop).
    """
    actuator = actuator or fuel_actuator()
    others = [disturbance] if disturbance and disturbance in engine.input_labels else []
    plant = _series_actuator(engine, actuator, fuel, others, output)
    ecu = dataclasses.replace(ecu or Ecu(), current_low=fuel_limits[0],
                              current_high=fuel_limits[1])
    return FeedbackLoop(name, plant, actuator="fuel_demand", output=output,
                        disturbance=others[0] if others else None, ecu=ecu, bias=bias,
                        operating_point=dict(operating_point or {}), output_unit="rad/s",
                        actuator_unit="kg/s", disturbance_unit="N*m")


def engine_linearization(fuel_fraction: float = 1.0, *, plant=None, initial=None,
                         outputs: Sequence[str] = ("pt_speed", "hp_speed", "tit")):
    """Trim the engine at ``fuel_fraction`` of its nominal fuel flow with the PT speed
    held at nominal (the load torque balances it) and linearize exactly.

    Uses the coupled plant ``turboshaft`` when it is registered and has the engine's
    signals, else ``engine``. Returns ``(sys, op, plant)``; ``sys`` has inputs
    ``fuel_flow``, ``load_torque`` and the given outputs.
    """
    if plant is None:
        plant = plants.load("engine")
    nominal = nominal_operating_point(plant)
    pt = float(nominal.state("pt_speed"))
    wf0 = float(nominal.input("fuel_flow"))
    if not 0.1 <= fuel_fraction <= 1.2:
        raise DesignError(f"fuel_fraction={fuel_fraction}: use 0.1 .. 1.2 of nominal")
    op = trim(plant, fix={"pt_speed": pt, "fuel_flow": fuel_fraction * wf0},
              free=["load_torque"], initial=initial or nominal)
    sys = linearize(plant, op, inputs=["fuel_flow", "load_torque"], outputs=list(outputs))
    return sys, op, plant


def governor_loop_from_plant(point: Mapping | None = None, *, plant=None,
                             actuator: control.StateSpace | None = None,
                             ecu: Ecu | None = None, initial=None) -> FeedbackLoop:
    """The governor loop at ``point = {"fuel_fraction": f}`` (default 1: rated power),
    on the exact linearization of the engine plant; ``initial`` (an operating point of
    the engine) is where its trim starts (default the nominal point)."""
    point = dict(point or {})
    unknown = set(point) - {"fuel_fraction"}
    if unknown:
        raise DesignError(f"loop governor: unknown scheduling variable(s) "
                          f"{', '.join(sorted(unknown))}; use fuel_fraction")
    frac = float(point.get("fuel_fraction", 1.0))
    sys, op, plant = engine_linearization(frac, plant=plant, initial=initial)
    wf = float(op.input("fuel_flow"))
    sig = plant.signal("fuel_flow")
    high = sig.high if sig.high is not None else 2.0 * wf / max(frac, 1e-3)
    info = {"fuel_fraction": frac, "fuel_flow": wf,
            "power": float(op.output("shaft_power")),
            "pt_speed": float(op.state("pt_speed")),
            "load_torque": float(op.input("load_torque"))}
    return governor_loop(select_channels(sys, ["fuel_flow", "load_torque"], ["pt_speed"]),
                         actuator=actuator, ecu=ecu, bias=wf,
                         fuel_limits=(sig.low or 0.0, high), operating_point=info)


def coupled_governor_schedule(fuel_currents: Sequence[float] = (0.45, 0.55, 0.6473),
                              spec: LoopSpec | None = None, structure: str = "pi"):
    """Governor gains over power on the coupled plant (inner loops closed at each
    point), scheduled against the trimmed shaft power [W]."""
    spec = spec or default_spec("governor")
    loops, op = {}, None
    for fc in sorted(fuel_currents, reverse=True):  # continuation from rated power
        r = coupled_governor_loop(fc, initial=op)
        op = r["operating_point"]
        loops[(r["loop"].operating_point["power"],)] = r["loop"]
    return schedule_from_models(loops, {"power": sorted(k[0] for k in loops)}, spec,
                                structure, "governor")


def governor_schedule(fuel_fractions: Sequence[float] = (0.5, 0.75, 1.0),
                      spec: LoopSpec | None = None, structure: str = "pi", *, plant=None,
                      actuator: control.StateSpace | None = None):
    """Governor gains scheduled over power on the engine plant (FCU loop as a lag): trim
    and linearize at each fuel fraction, tune, and schedule against the trimmed shaft
    power [W]."""
    plant = plant or plants.load("engine")
    spec = spec or default_spec("governor")
    loops, op = {}, None
    for frac in sorted(fuel_fractions, reverse=True):  # continuation from rated power
        sys, op, _ = engine_linearization(frac, plant=plant, initial=op)
        wf = float(op.input("fuel_flow"))
        sig = plant.signal("fuel_flow")
        power = float(op.output("shaft_power"))
        loop = governor_loop(select_channels(sys, ["fuel_flow", "load_torque"],
                                             ["pt_speed"]),
                             actuator=actuator, bias=wf,
                             fuel_limits=(sig.low or 0.0, sig.high or 3.0 * wf),
                             operating_point={"power": power, "fuel_fraction": frac})
        loops[(power,)] = loop
    grid = {"power": sorted(k[0] for k in loops)}
    return schedule_from_models(loops, grid, spec, structure, "governor")


def limiter_loop(engine: control.StateSpace, output: str, *, actuator=None, bias=0.0,
                 fuel_limits=(0.0, 1.0), name: str | None = None,
                 sensor_time_constant: float = 0.0) -> FeedbackLoop:
    """A limiter loop (``output`` = ``tit``, ``hp_speed`` or ``pt_speed``) on the same
    fuel path; ``sensor_time_constant`` [s] > 0 puts the signal's first-order sensor in
    the loop (what the limiter sees)."""
    if sensor_time_constant > 0:
        engine = _with_sensor(engine, output, sensor_time_constant)
    return governor_loop(engine, actuator=actuator, output=output, disturbance=None,
                         bias=bias, fuel_limits=fuel_limits, name=name or f"{output}_limiter")


def _with_sensor(engine: control.StateSpace, output: str, tau: float) -> control.StateSpace:
    """``engine`` (one output) followed by the lag ``1 / (tau s + 1)``, same labels."""
    g = engine
    n = g.nstates
    a = np.zeros((n + 1, n + 1))
    a[:n, :n] = g.A
    a[n, :n] = g.C[0] / tau
    a[n, n] = -1.0 / tau
    b = np.vstack([g.B, g.D[:1] / tau])
    c = np.zeros((1, n + 1))
    c[0, n] = 1.0
    return control.ss(a, b, c, np.zeros((1, g.ninputs)), inputs=list(g.input_labels),
                      outputs=[output], states=list(g.state_labels) + [f"{output}_sensor"],
                      name=f"{g.name}_sensed")


#: sensors the limiters see, first-order time constants [s] (assumed figures, see
#: docs/design.md): sheathed TIT thermocouple rake 0.5 s (0.3-1 s typical); speed pickups
#: (magnetic, frequency counted, filtered) 10 ms; P3 transducer and line 20 ms; T1 none
#: (the inlet temperature moves with the ambient only)
SENSOR_TIME_CONSTANTS = {"tit": 0.5, "pt_speed": 0.01, "hp_speed": 0.01, "p3": 0.02}
#: sensor lag compensation in the ECU: signal -> compensated time constant [s] (the
#: thermocouple's lead-lag (0.5 s s + 1) / (0.05 s s + 1): the limiter sees the TIT
#: through a 50 ms lag; assumes the thermocouple's time constant is known)
SENSOR_COMPENSATION = {"tit": 0.05}
#: the PT top-speed limiter's proportional band: the fuel cut from the rated fuel flow
#: to zero over this fraction of rated PT speed above its limit (the overspeed fuel cut;
#: the deceleration schedule stops it above flameout)
PT_SPEED_LIMITER_BAND = 0.02
#: the PT top-speed limiter's limit, fraction of rated PT speed (the engine's overspeed
#: flag is at 110 %: ``pt_speed_limit``); 102 %: on a load dump it cuts the fuel about
#: 30 ms sooner than at 103 % (the cold-day dump: PT peak 109.3 % instead of 110.0 %)
PT_SPEED_LIMITER_FRACTION = 1.02
#: the TIT limiter's limit [K]: 50 K under the 1700 K transient (material) TIT limit
#: (design.protection.ACCEL_TIT_LIMIT), the room the sensor lag's overshoot needs (a fuel
#: step passes a lowered limit by 11-30 K before the compensated thermocouple sees it);
#: the plant's ``tit_limit`` (the seed's 2200 K) is the engine's absolute limit, its flag
TIT_LIMITER_LIMIT = 1650.0


class LimiterSelection:
    """Governor + limiters + schedules by min/max selection, as a CasADi graph and an
    ``nlsys``.

    Parameters
    ----------
    loops : mapping
        ``name -> (kp, ki, sense)``: PI gains [kg/s per unit, per unit-second] acting on
        ``limit - signal`` (``sense = +1``, the usual: the demand falls when the signal
        rises) for each limiter, and on ``reference - signal`` for the governor (name
        ``"governor"``, first). A fourth entry ``"max"`` makes a minimum loop
        (max-selected, :meth:`loop_kind`: the ground-idle governor).
    fuel_min, fuel_max : float
        Demand limits [kg/s].
    bias : float
        Fuel flow at the operating point the gains were designed at [kg/s].
    tracking_time : float
        Back-calculation time constant of the non-selected integrators [s].
    signals : mapping, optional
        Loop name -> the engine output it measures (default: ``pt_speed`` for the
        governor, the name without ``_limiter`` for the others).
    schedules : design.engine_schedules.EngineSchedules, optional
        Acceleration / deceleration ``Wf/P3`` schedules (they add the inputs ``p3``,
        ``T1`` and ``hp_speed``).
    sensors : mapping, optional
        Signal -> first-order sensor time constant [s] (absent or 0: the raw signal).
    compensation : mapping, optional
        Signal -> compensated time constant [s]: the ECU's lead-lag on that sensor
        (:func:`design.selection.compensated_sensor`).
    governor_schedule : design.selection.GovernorGainSchedule, optional
        The governor's gains scheduled on the sensed corrected HP speed, acting on the
        corrected PT-speed error (adds the inputs ``hp_speed`` and ``T1``); None: the
        fixed ``loops["governor"]`` gains (which then only document the rated design).

    Notes
    -----
    Inputs (:attr:`input_names`): ``pt_speed_reference``, then every measured signal once
    (engine output names, in the loops' order, then ``p3``, ``T1`` for the schedules),
    then each limiter's limit (``<name>_limit``). States: the loops' integrals
    (``<name>_integral``), the sensors (``<signal>_sensor``), the compensators
    (``<signal>_compensator``). Outputs:
    ``fuel_demand`` and ``selected`` (index of the active loop; ``len(loops)`` the
    acceleration schedule, ``len(loops) + 1`` the deceleration schedule). The law:
    :mod:`design.selection` (:func:`~design.selection.selection_graph`), written once,
    the discrete ECU law uses it too.
    """

    def __init__(self, loops: Mapping[str, tuple], *, fuel_min: float, fuel_max: float,
                 bias: float, tracking_time: float = 0.2,
                 signals: Mapping[str, str] | None = None, schedules=None,
                 sensors: Mapping[str, float] | None = None,
                 compensation: Mapping[str, float] | None = None,
                 governor_schedule: GovernorGainSchedule | None = None):
        if "governor" not in loops:
            raise DesignError("LimiterSelection needs a 'governor' loop")
        if not fuel_max > fuel_min:
            raise DesignError("LimiterSelection: fuel_max must exceed fuel_min")
        names = ["governor"] + [n for n in loops if n != "governor"]
        signals = dict(signals or {})
        loop_signals = {n: signals.get(n, "pt_speed" if n == "governor" else n.replace(
            "_limiter", "")) for n in names}
        sig_names = list(dict.fromkeys(loop_signals[n] for n in names))
        if schedules is not None:
            sig_names += [s for s in ("hp_speed", "p3", "T1") if s not in sig_names]
        if governor_schedule is not None:
            if not isinstance(governor_schedule, GovernorGainSchedule):
                raise DesignError("LimiterSelection: governor_schedule must be a "
                                  "design.selection.GovernorGainSchedule")
            sig_names += [s for s in ("hp_speed", "T1") if s not in sig_names]
        self.governor_schedule = governor_schedule
        sensors = {s: float(v) for s, v in dict(sensors or {}).items() if v}
        unknown = [s for s in sensors if s not in sig_names]
        if unknown:
            raise DesignError(f"LimiterSelection: sensor for {unknown[0]!r}, which no loop "
                              f"measures ({', '.join(sig_names)})")
        compensation = {s: float(v) for s, v in dict(compensation or {}).items() if v}
        if any(not (math.isfinite(v) and v > 0) for v in [*sensors.values(),
                                                           *compensation.values()]):
            raise DesignError("LimiterSelection: sensor time constants must be > 0 s")
        if any(s not in sensors for s in compensation):
            raise DesignError("LimiterSelection: a compensated signal needs its sensor")
        self.names = names
        # what the discrete law (design.ecu_law.LimiterSelectionLaw) is built from
        self.loops = {n: tuple(loops[n]) for n in names}
        self.loop_signals = loop_signals
        self.fuel_limits = (float(fuel_min), float(fuel_max))
        self.bias, self.tracking_time = float(bias), float(tracking_time)
        self.schedules = schedules
        self.signal_names = sig_names
        self.sensors = {s: sensors[s] for s in sig_names if s in sensors}
        self.compensation = {s: compensation[s] for s in self.sensors if s in compensation}
        self.input_names = ["pt_speed_reference"] + sig_names + [f"{n}_limit"
                                                                for n in names[1:]]
        self.output_names = ["fuel_demand", "selected"]
        self.state_names = [f"{n}_integral" for n in names] + [
            f"{s}_sensor" for s in self.sensors] + [f"{s}_compensator"
                                                    for s in self.compensation]
        self.x = ca.SX.sym("x", len(self.state_names))
        self.u = ca.vertcat(*[ca.SX.sym(n) for n in self.input_names])
        rhs, w_out, index = selection_graph(self, self.x, self.u)
        self.f, self.h = rhs, ca.vertcat(w_out, index)
        self._fun = ca.Function("limiter_selection", [self.x, self.u], [self.f, self.h],
                                ["x", "u"], ["dx", "y"])

    def loop_kind(self, name: str) -> str:
        """``"min"`` (min-selected: may only take fuel away; the governor and the
        limiters) or ``"max"`` (a minimum loop, max-selected: may only add fuel, the
        ground-idle governor): the optional fourth entry of the loop's gains."""
        gains = self.loops[name]
        kind = gains[3] if len(gains) > 3 else "min"
        if kind not in ("min", "max"):
            raise DesignError(f"LimiterSelection: loop {name!r} kind {kind!r} (min or max)")
        return kind

    def replaced(self, loops: Mapping[str, tuple] | None = None, *,
                 bias: float | None = None,
                 governor_schedule: GovernorGainSchedule | None | str = "keep"
                 ) -> LimiterSelection:
        """The same selection (schedules, sensors, compensation, fuel limits, tracking)
        with some loops' ``(kp, ki, sense)`` replaced and/or another bias: e.g. the
        governor's gains read from a schedule at an operating point;
        ``governor_schedule``: ``"keep"`` this one's, None the fixed gains, or a
        :class:`~design.selection.GovernorGainSchedule`."""
        new = dict(self.loops)
        for name, gains in dict(loops or {}).items():
            if name not in new:
                raise DesignError(f"LimiterSelection.replaced: no loop {name!r} "
                                  f"({', '.join(self.names)})")
            new[name] = tuple(gains)
        gov = (self.governor_schedule if isinstance(governor_schedule, str)
               and governor_schedule == "keep" else governor_schedule)
        # a sensor only on what the new selection still measures (dropping the table
        # drops the corrected speed's inputs when nothing else reads them)
        measured = set(self.loop_signals.values())
        measured |= {"hp_speed", "p3", "T1"} if self.schedules is not None else set()
        measured |= {"hp_speed", "T1"} if gov is not None else set()
        sensors = {k: v for k, v in self.sensors.items() if k in measured}
        return LimiterSelection(
            new, fuel_min=self.fuel_limits[0], fuel_max=self.fuel_limits[1],
            bias=self.bias if bias is None else float(bias),
            tracking_time=self.tracking_time, signals=self.loop_signals,
            schedules=self.schedules, sensors=sensors,
            compensation={k: v for k, v in self.compensation.items() if k in sensors},
            governor_schedule=gov)

    @property
    def nintegrals(self) -> int:
        return len(self.names)

    def initial_state(self, demand: float | None = None,
                      measurements: Mapping[str, float] | None = None) -> np.ndarray:
        """At rest: every integral at ``demand - w_0`` (default zero: the demand is the
        bias), every sensor at its measured value (required when there are sensors)."""
        q0 = 0.0 if demand is None else float(demand) - self.bias
        if self.sensors and measurements is None:
            raise DesignError("LimiterSelection: the sensors' initial values need the "
                              f"measurements of {', '.join(self.sensors)}")
        sens = [float(measurements[s]) for s in self.sensors]
        comp = [float(measurements[s]) for s in self.compensation]
        return np.concatenate([np.full(len(self.names), q0), sens, comp])

    def function(self) -> ca.Function:
        return self._fun

    def nlsys(self) -> control.NonlinearIOSystem:
        fun = self._fun
        return control.nlsys(lambda t, x, u, params=None: np.asarray(fun(x, u)[0]).ravel(),
                             lambda t, x, u, params=None: np.asarray(fun(x, u)[1]).ravel(),
                             inputs=self.input_names, outputs=self.output_names,
                             states=self.state_names, name="limiter_selection")


@dataclass(frozen=True)
class VaneSchedule:
    """A vane angle scheduled against corrected gas-generator speed.

    Attributes
    ----------
    name : str
        ``"igv"`` or ``"pts"``.
    corrected_speed : tuple of float
        Increasing corrected HP speed breakpoints [rad/s].
    angle : tuple of float
        Vane angle at each breakpoint [rad]. Outside: clamped (a flag says so).
    """

    name: str
    corrected_speed: tuple
    angle: tuple

    def __post_init__(self):
        n = np.asarray(self.corrected_speed, dtype=float)
        if n.size != len(self.angle) or n.size < 2 or np.any(np.diff(n) <= 0):
            raise DesignError(f"vane schedule {self.name}: needs >= 2 increasing speed "
                              f"breakpoints, one angle each")

    @staticmethod
    def corrected(speed: float, inlet_temperature: float) -> float:
        """``N / sqrt(T_1 / 288.15 K)`` [rad/s]
        (:func:`design.engine_schedules.corrected_speed`)."""
        return float(corrected_speed(speed, inlet_temperature))

    def __call__(self, corrected_speed: float, warn: bool = True) -> tuple[float, bool]:
        """Angle [rad] at a corrected speed and whether it was clamped."""
        n = np.asarray(self.corrected_speed, dtype=float)
        clamped = not (n[0] <= corrected_speed <= n[-1])
        if clamped and warn:
            warnings.warn(f"vane schedule {self.name}: corrected speed {corrected_speed:.4g} "
                          f"rad/s outside [{n[0]:.4g}, {n[-1]:.4g}]; angle clamped",
                          stacklevel=2)
        return float(np.interp(corrected_speed, n, self.angle)), clamped

    def casadi(self, corrected_speed):
        """The schedule as a CasADi expression (clamped, linear)."""
        n = [float(v) for v in self.corrected_speed]
        f = ca.interpolant(f"{self.name}_schedule", "linear", [n],
                           [float(a) for a in self.angle])
        return f(ca.fmin(ca.fmax(corrected_speed, n[0]), n[-1]))


def default_vane_schedules(design_corrected_speed: float) -> dict[str, VaneSchedule]:
    """Assumed schedules (no public data for this engine): IGV from 35 deg (closed,
    high swirl) at 70 % to the 15 deg design setting at 95 % corrected speed and above;
    PTS from +20 deg (opened, the EHSA's stop) at 70 % through +8 deg at 85 % to 0 deg
    (design) at 95 % and above: it shifts work to the gas generator at part speed, which
    then runs faster on a line with more surge margin for both compressors (ISA idle at
    72 % corrected instead of 68 % with +10 deg; docs/plants/engine.md, Low-speed
    matching). ``design_corrected_speed`` [rad/s] is 100 %."""
    pct = np.array([0.5, 0.7, 0.85, 0.95, 1.1]) * design_corrected_speed
    deg = math.radians
    return {"igv": VaneSchedule("igv", tuple(pct), tuple(deg(a) for a in
                                                          (35, 35, 24, 15, 15))),
            "pts": VaneSchedule("pts", tuple(pct), tuple(deg(a) for a in
                                                          (20, 20, 8, 0, 0)))}


def engine_outer_loop(fuel_fraction: float = 1.0, *, plant=None, spec: LoopSpec | None = None,
                      limiter_spec: LoopSpec | None = None, actuator=None,
                      tracking_time: float = 0.2, schedules="shipped",
                      sensors: Mapping[str, float] | None = None,
                      compensation: Mapping[str, float] | None = None) -> dict:
    """Governor, TIT / HP-speed / PT-speed limiters tuned on one engine linearization,
    with the acceleration and deceleration schedules, combined by min/max selection.

    The governor is tuned to ``spec`` (default :func:`design.registry.default_spec`
    ``("governor")``), each limiter to ``limiter_spec`` (default: PM >= 60 deg,
    GM >= 10 dB, BW >= 1 rad/s, steady error <= 0.1 %: a limiter must hold its limit
    without overshooting it much, so it is not faster than the governor) on the engine
    seen through its sensor (``sensors``, default :data:`SENSOR_TIME_CONSTANTS`). Limits:
    the plant's ``tit_limit`` and ``hp_speed_limit`` parameters and
    :data:`PT_SPEED_LIMITER_FRACTION` of the rated PT speed. ``schedules``: the
    :class:`design.engine_schedules.EngineSchedules` (default the shipped
    ``design/data/engine_schedules.toml``; None: no schedules).

    Returns
    -------
    dict
        ``designs`` (name -> Design), ``selection`` (:class:`LimiterSelection`),
        ``limits`` (name -> value), ``operating_point``, ``sensors``, ``schedules``.
    """
    from .engine_schedules import load_schedules
    if isinstance(schedules, str) and schedules == "shipped":
        schedules = load_schedules()
    sensors = dict(SENSOR_TIME_CONSTANTS if sensors is None else sensors)
    compensation = dict(SENSOR_COMPENSATION if compensation is None else compensation)
    seen = {s: compensation.get(s, sensors.get(s, 0.0)) for s in sensors}
    sys, op, plant = engine_linearization(fuel_fraction, plant=plant,
                                          outputs=("pt_speed", "hp_speed", "tit"))
    wf = float(op.input("fuel_flow"))
    sig = plant.signal("fuel_flow")
    limits_fuel = (sig.low or 0.0, sig.high or 3.0 * wf)
    spec = spec or default_spec("governor")
    limiter_spec = limiter_spec or LoopSpec(bandwidth=1.0, phase_margin_deg=60.0,
                                            gain_margin_db=10.0, steady_state_error=1e-3)
    designs = {"governor": tune(governor_loop_from_plant({"fuel_fraction": fuel_fraction},
                                                         plant=plant, actuator=actuator),
                                spec, "pi")}
    for out in ("tit", "hp_speed", "pt_speed"):
        loop = limiter_loop(select_channels(sys, ["fuel_flow"], [out]), out,
                            actuator=actuator, bias=wf, fuel_limits=limits_fuel,
                            sensor_time_constant=seen.get(out, 0.0))
        designs[f"{out}_limiter"] = tune(loop, limiter_spec, "pi")
    gains = {k: (d.controller.gains["kp"], d.controller.gains["ki"], 1)
             for k, d in designs.items()}
    # the PT top-speed limiter is the overspeed fuel cut: its proportional gain takes
    # the rated fuel away over PT_SPEED_LIMITER_BAND (a load dump must be stopped within
    # a few per cent), its integral the tuned one's
    kp_cut = wf / (PT_SPEED_LIMITER_BAND * float(op.state("pt_speed")))
    gains["pt_speed_limiter"] = (max(kp_cut, gains["pt_speed_limiter"][0]),
                                 gains["pt_speed_limiter"][1], 1)
    # the ground-idle governor: the HP-speed loop again (same channel, same gains), as a
    # minimum loop, so that no deceleration takes the gas generator below its idle speed
    gains["hp_speed_minimum"] = (*gains["hp_speed_limiter"][:3], "max")
    limits = {"tit_limiter": min(float(plant.params.tit_limit), TIT_LIMITER_LIMIT),
              "hp_speed_limiter": float(plant.params.hp_speed_limit),
              "pt_speed_limiter": PT_SPEED_LIMITER_FRACTION * float(op.state("pt_speed")),
              "hp_speed_minimum": float(plant.params.hp_speed_idle)}
    selection = LimiterSelection(gains, fuel_min=limits_fuel[0],
                                 fuel_max=limits_fuel[1], bias=wf,
                                 tracking_time=tracking_time,
                                 signals={"governor": "pt_speed", "tit_limiter": "tit",
                                          "hp_speed_limiter": "hp_speed",
                                          "pt_speed_limiter": "pt_speed",
                                          "hp_speed_minimum": "hp_speed"},
                                 schedules=schedules, sensors=sensors,
                                 compensation=compensation)
    return {"designs": designs, "selection": selection, "limits": limits,
            "operating_point": op, "sensors": dict(selection.sensors),
            "compensation": dict(selection.compensation),
            "schedules": schedules}


def _inner_loop_blocks(design, actuator: str, output: str, tag: str) -> tuple[list, str]:
    """Continuous blocks of a tuned inner loop on a MIMO plant: sensor, error sum,
    controller, delay (Pade); returns the blocks and the reference input's name."""
    loop = design.loop
    ref = f"{tag}_reference"
    k = 1.0 if loop.unity_sensor else loop.sensor.gain
    h = loop.sensor_model()
    sensor = control.ss(h.A, h.B, h.C, h.D, inputs=[output], outputs=[f"{tag}_measurement"],
                        name=f"{tag}_sensor")
    err = control.summing_junction(inputs=[f"{tag}_reference_signal",
                                           f"-{tag}_measurement"],
                                   outputs=f"{tag}_error", name=f"{tag}_sum")
    gain = control.ss([], [], [], [[k]], inputs=[ref], outputs=[f"{tag}_reference_signal"],
                      name=f"{tag}_ref_gain")
    c = design.controller.continuous()
    ctrl = control.ss(c.A, c.B, c.C, c.D, inputs=[f"{tag}_error"],
                      outputs=[f"{tag}_command"], name=f"{tag}_controller")
    dl = loop.ecu.delay_model()
    delay = control.ss(dl.A, dl.B, dl.C, dl.D, inputs=[f"{tag}_command"], outputs=[actuator],
                       name=f"{tag}_delay")
    return [sensor, err, gain, ctrl, delay], ref


def coupled_governor_loop(fuel_current: float | None = None, *, plant=None,
                          fcu_spec: LoopSpec | None = None,
                          ehsa_spec: LoopSpec | None = None, initial=None) -> dict:
    """The governor loop on the coupled ``turboshaft`` plant, through the FCU loop.

    1. Trim the coupled plant with the IGV and PTS pistons held at their nominal strokes
       (their currents free) and the PT speed at nominal (the load torque free) at
       ``fuel_current`` (default nominal) and linearize it exactly (57 states): inputs
       FCU, IGV and PTS currents and the load torque.
    2. Tune the FCU metering-valve loop and both EHSA loops on their channels of the
       coupled model (default specs; the EHSAs' load-force spec is dropped, the coupled
       plant has no load-force input).
    3. Close the three inner loops (continuous: Pade delay + ZOH) and scale the FCU
       reference by the metering characteristic's local slope, so the governor's input
       is a fuel-flow demand [kg/s]: the governor loop is ``fuel_demand`` and
       ``load_torque`` -> ``pt_speed``.

    Returns
    -------
    dict
        ``loop`` (FeedbackLoop for :func:`design.tuning.tune`), ``inner`` (name ->
        Design), ``operating_point``, ``fuel_per_valve_position`` [kg/(s m)].
    """
    plant = plant or plants.load("turboshaft")
    fix = dict(plant.held_states)
    nominal = nominal_operating_point(plant) if initial is None else initial
    fix["engine_pt_speed"] = float(nominal.state("engine_pt_speed"))
    if fuel_current is not None:
        if not 0.0 < fuel_current <= 1.0:
            raise DesignError(f"fuel_current={fuel_current}: must lie in (0, 1] A")
        fix["fuel_current"] = float(fuel_current)
    op = trim(plant, fix=fix, free=["igv_current", "pts_current", "load_torque"],
              initial=initial)
    outputs = ["fcu_metering_valve_position", "engine_pt_speed", "fuel_mass_flow",
               "igv_piston_position", "pts_piston_position"]
    acts = ["fuel_current", "igv_current", "pts_current"]
    sys = linearize(plant, op, inputs=acts + ["load_torque"], outputs=outputs)
    prm = plant.params
    fcu_spec = fcu_spec or default_spec("fcu")
    ehsa_spec = ehsa_spec or default_spec("igv").replace(load_error=None)

    def sensor_of(part):
        sub = getattr(prm, part) if hasattr(prm, part) else None
        if sub is None:
            sub = plants.default_parameters(part)

        return Lvdt(gain=sub.lvdt_gain, null_position=sub.lvdt_null_position)

    specs = {"fcu": ("fuel_current", "fcu_metering_valve_position", fcu_spec),
             "igv": ("igv_current", "igv_piston_position", ehsa_spec),
             "pts": ("pts_current", "pts_piston_position", ehsa_spec)}
    inner, blocks, refs = {}, [], {}
    for tag, (act, out, spec) in specs.items():
        loop = FeedbackLoop(tag, sys, actuator=act, output=out, sensor=sensor_of(tag),
                            bias=float(op.input(act)))
        inner[tag] = tune(loop, spec)
        b, refs[tag] = _inner_loop_blocks(inner[tag], act, out, tag)
        blocks += b
    plant_block = control.ss(sys.A, sys.B, sys.C, sys.D, inputs=acts + ["load_torque"],
                             outputs=outputs, name="turboshaft")
    closed = control.interconnect([plant_block] + blocks,
                                  inplist=[refs["fcu"], "load_torque"],
                                  outlist=["engine_pt_speed", "fuel_mass_flow"],
                                  inputs=["fcu_reference", "load_torque"],
                                  outputs=["pt_speed", "fuel_mass_flow"],
                                  check_unused=False)
    closed = control.ss(closed)
    dc = np.asarray(control.dcgain(closed))
    slope = float(dc[1, 0])            # fuel mass flow per metre of valve reference
    if not (np.isfinite(slope) and slope > 0):
        raise DesignError(f"coupled governor: metering slope {slope!r} kg/(s m) is not "
                          f"positive")
    b = closed.B.copy()
    b[:, 0] /= slope
    gov_plant = control.ss(closed.A, b, closed.C[:1], closed.D[:1] * np.array([1 / slope, 1]),
                           inputs=["fuel_demand", "load_torque"], outputs=["pt_speed"],
                           name="turboshaft_with_inner_loops")
    wf = float(op.output("fuel_mass_flow"))
    info = {"fuel_current": float(op.input("fuel_current")), "fuel_flow": wf,
            "power": float(op.output("engine_shaft_power")),
            "pt_speed": float(op.output("engine_pt_speed"))}
    loop = FeedbackLoop("governor", gov_plant, actuator="fuel_demand", output="pt_speed",
                        disturbance="load_torque", bias=wf, operating_point=info,
                        output_unit="rad/s", actuator_unit="kg/s", disturbance_unit="N*m",
                        ecu=Ecu(current_low=0.0, current_high=3.0 * wf))
    return {"loop": loop, "inner": inner, "operating_point": op,
            "fuel_per_valve_position": slope}


def coupled_available() -> bool:
    """True when the coupled ``turboshaft`` plant is registered."""
    return "turboshaft" in plants.available()


def governor_loop_default(point: Mapping | None = None) -> FeedbackLoop:
    """The governor loop the command line uses: on the coupled plant through the closed
    FCU, IGV and PTS loops (``{"fuel_current": A}``) when ``turboshaft`` is registered,
    else on the engine with the FCU loop as a lag (``{"fuel_fraction": f}``)."""
    point = dict(point or {})
    if "fuel_fraction" in point or not coupled_available():
        return governor_loop_from_plant(point)
    unknown = set(point) - {"fuel_current"}
    if unknown:
        raise DesignError(f"loop governor: unknown scheduling variable(s) "
                          f"{', '.join(sorted(unknown))}; use fuel_current or fuel_fraction")
    return coupled_governor_loop(point.get("fuel_current"))["loop"]


# ------------------------------------------------- gains scheduled on corrected HP speed
#: default schedule axis [rad/s]: corrected HP speed 36,000-46,000 rpm, the PT-held
#: operating line's range from about 15 % power (ISA) to the 3000 m day's maximum
CORRECTED_SPEED_GRID = tuple(n * math.pi / 30.0 for n in (36000, 38000, 40000, 42000,
                                                          44000, 46000))
#: corrected HP speeds [rad/s] where a schedule is checked at every envelope day: inside
#: each day's PT-held operating line (the hot day's maximum is at 41,700 rpm corrected)
VALIDATION_SPEEDS = tuple(n * math.pi / 30.0 for n in (37000, 39500, 41500))
#: the schedule is tuned to the governor spec with this fraction of its settling time, so
#: that the days whose gas generator answers slower (cold) still meet the spec itself
SETTLING_HEADROOM = 0.875


def corrected_gain_factor(inlet_temperature) -> float:
    """``1 / sqrt(theta)``, ``theta = T_1 / 288.15 K``: the scheduled gains act on the
    corrected PT-speed error ``(N_ref - N) / sqrt(theta)`` (TTECTrA's convention of
    corrected speeds in the control law), i.e. the table's gains times this factor.

    Why this and not ``delta``: the governor's plant, fuel flow to PT torque at the held
    PT speed, has a gain set by the cycle's efficiency, nearly independent of the inlet
    pressure; scaling by ``delta`` cut the 3000 m day's bandwidth to 1.8 rad/s (spec 2).
    Without a correction the table settles in 4.04 s on the cold day at 37,000 rpm
    corrected (spec 4 s) and 2.1 s on the hot day; with ``1/sqrt(theta)`` every day
    settles in 3.2-3.6 s (3000 m: 1.2-1.3 s) with bandwidths 2.3-2.8 rad/s (measured;
    docs/design.md, Gains on corrected speed). The law is
    :func:`design.selection.corrected_gain_factor` (the shipped governor's graph uses it)."""
    return float(_corrected_gain_factor(float(inlet_temperature)))


def corrected_operating_point(plant, corrected_hp_speed: float, ambient=None, initial=None):
    """The engine trimmed with the PT at its nominal speed and the corrected HP speed
    (the output ``hp_speed_corrected``) at ``corrected_hp_speed`` [rad/s], at
    ``ambient`` (a :class:`plants.atmosphere.AmbientDay`; None: the nominal inputs, ISA
    sea level); fuel flow and load torque solved."""
    nominal = nominal_operating_point(plant)
    fix = {"pt_speed": float(nominal.state("pt_speed")),
           "hp_speed_corrected": float(corrected_hp_speed)}
    if ambient is not None:
        fix.update(ambient.inputs())
    return trim(plant, fix=fix, free=["fuel_flow", "load_torque"], initial=initial)


def corrected_governor_loop(point: Mapping | None = None, *, plant=None, ambient=None,
                            actuator: control.StateSpace | None = None,
                            ecu: Ecu | None = None, initial=None) -> FeedbackLoop:
    """The governor loop at ``point = {"corrected_hp_speed": rad/s}`` (default the
    nominal point's) on the day ``ambient`` (:class:`plants.atmosphere.AmbientDay`;
    default ISA sea level): the engine trimmed there (:func:`corrected_operating_point`) and
    linearized exactly, the FCU loop as a lag. The operating point records the ambient."""
    plant = plant or plants.load("engine")
    point = dict(point or {})
    unknown = set(point) - {"corrected_hp_speed"}
    if unknown:
        raise DesignError(f"loop governor: unknown scheduling variable(s) "
                          f"{', '.join(sorted(unknown))} with corrected_hp_speed")
    nominal = nominal_operating_point(plant)
    nc = float(point.get("corrected_hp_speed", nominal.output("hp_speed_corrected")))
    op = corrected_operating_point(plant, nc, ambient, initial)
    sys = linearize(plant, op, inputs=["fuel_flow", "load_torque"], outputs=["pt_speed"])
    wf = float(op.input("fuel_flow"))
    sig = plant.signal("fuel_flow")
    info = {"corrected_hp_speed": nc, "hp_speed": float(op.state("hp_speed")),
            "fuel_flow": wf, "power": float(op.output("shaft_power")),
            "pt_speed": float(op.state("pt_speed")),
            "load_torque": float(op.input("load_torque")),
            "ambient_pressure": float(op.input("ambient_pressure")),
            "ambient_temperature": float(op.input("ambient_temperature"))}
    loop = governor_loop(sys, actuator=actuator, ecu=ecu, bias=wf,
                         fuel_limits=(sig.low or 0.0, sig.high or 3.0 * wf),
                         operating_point=info)
    loop.trimmed_point = op
    return loop


def corrected_governor_schedule(corrected_speeds: Sequence[float] = CORRECTED_SPEED_GRID,
                                spec: LoopSpec | None = None, structure: str = "pi", *,
                                plant=None, actuator: control.StateSpace | None = None,
                                settling_headroom: float = SETTLING_HEADROOM):
    """Governor gains scheduled on corrected HP speed [rad/s] (TTECTrA-style): the
    engine trimmed on the ISA sea-level day at each corrected speed with the PT speed
    held, linearized exactly, tuned to ``spec`` (default the governor's) with its
    settling time times ``settling_headroom``; one table for every day, the gains acting
    on the corrected PT-speed error (:func:`corrected_schedule_controller`).

    Returns
    -------
    design.scheduling.GainSchedule
        Over ``corrected_hp_speed``; ``spec`` is the spec it was tuned to, and
        ``.loop_spec`` the governor's own (what :func:`validate_corrected_schedule`
        checks).
    """
    plant = plant or plants.load("engine")
    spec = spec or default_spec("governor")
    tuned = spec
    if spec.settling_time is not None:
        tuned = spec.replace(settling_time=spec.settling_time * float(settling_headroom))
    speeds = sorted(float(v) for v in corrected_speeds)
    if len(speeds) < 2 or len(set(speeds)) != len(speeds):
        raise DesignError("corrected-speed schedule: give two or more distinct corrected "
                          "HP speeds")
    loops, op = {}, None
    for nc in reversed(speeds):  # continuation from the top (the design point's side)
        loop = corrected_governor_loop({"corrected_hp_speed": nc}, plant=plant,
                                       actuator=actuator, initial=op)
        op = loop.trimmed_point
        loops[(nc,)] = loop
    gs = schedule_from_models(loops, {"corrected_hp_speed": speeds}, tuned, structure,
                              "governor")
    gs.units = {"corrected_hp_speed": "rad/s"}
    gs.loop_spec = spec
    return gs


def corrected_schedule_controller(gs, corrected_hp_speed: float, inlet_temperature: float,
                                  bias: float | None = None, warn: bool = True) -> Controller:
    """The scheduled governor at a corrected HP speed [rad/s] and engine-face temperature
    [K]: the table's gains there times :func:`corrected_gain_factor`; ``bias`` the fuel
    flow of the operating point [kg/s] (default the table's, an ISA-day value)."""
    c = gs.controller_at({"corrected_hp_speed": corrected_hp_speed}, warn)
    k = corrected_gain_factor(inlet_temperature)
    return Controller(c.structure, {n: v * k for n, v in c.gains.items()}, sign=c.sign,
                      bias=c.bias if bias is None else float(bias))


def validate_corrected_schedule(gs, points: Mapping, *, plant=None, spec: LoopSpec | None = None,
                                actuator: control.StateSpace | None = None) -> list[dict]:
    """The scheduled governor checked on the linear loop at each day and corrected speed.

    Parameters
    ----------
    gs : GainSchedule
        Of :func:`corrected_governor_schedule`.
    points : mapping
        ``AmbientDay -> corrected HP speeds [rad/s]``.
    spec : LoopSpec, optional
        Default ``gs.loop_spec`` (the governor's spec, not the tightened tuning one).

    Returns
    -------
    list of dict
        One row per point: ``day``, ``corrected_hp_speed``, ``hp_speed`` [rad/s],
        ``power`` [W], ``kp``, ``ki``, the metrics ``phase_margin_deg``,
        ``gain_margin_db``, ``bandwidth`` [rad/s], ``settling_time_s``, ``met`` and
        ``missed`` (spec names), or ``error`` (the reason) for a point that did not trim.
    """
    plant = plant or plants.load("engine")
    spec = spec or getattr(gs, "loop_spec", None) or default_spec("governor")
    rows = []
    for day, speeds in points.items():
        op = None
        for nc in sorted(speeds, reverse=True):
            row = {"day": day.name, "corrected_hp_speed": float(nc)}
            try:
                loop = corrected_governor_loop({"corrected_hp_speed": nc}, plant=plant,
                                               ambient=day, actuator=actuator, initial=op)
            except TurboctlError as exc:
                rows.append(dict(row, met=False, error=f"{type(exc).__name__}: {exc}"))
                continue
            op = loop.trimmed_point
            ctrl = corrected_schedule_controller(gs, nc, float(op.output("T1")),
                                                 bias=loop.bias, warn=False)
            m = loop_metrics(loop.with_controller(ctrl))
            table = spec_table(spec, m, loop.output_unit)
            rows.append(dict(row, hp_speed=float(op.state("hp_speed")),
                             power=float(op.output("shaft_power")),
                             tit=float(op.output("tit")),
                             kp=ctrl.gains["kp"], ki=ctrl.gains["ki"],
                             phase_margin_deg=float(m["phase_margin_deg"]),
                             gain_margin_db=float(m["gain_margin_db"]),
                             bandwidth=2 * math.pi * float(m["bandwidth_hz"]),
                             settling_time_s=float(m["settling_time_s"]),
                             met=all(r.met for r in table),
                             missed=[r.name for r in table if not r.met]))
    return sorted(rows, key=lambda r: (r["day"], r["corrected_hp_speed"]))


#: the shipped governor's gain table (design/data; regenerate: ``python3 -m
#: design.defaults --loop governor``): :func:`corrected_governor_schedule` at its defaults
GOVERNOR_SCHEDULE_ARTIFACT = ("governor", "schedule", "full")


def shipped_governor_schedule() -> GovernorGainSchedule | None:
    """The shipped governor's gains on corrected HP speed
    (``design/data/governor-full.schedule.json``, :func:`corrected_governor_schedule`
    at its defaults) as the selection's table, or None when none is shipped."""
    from .artifacts import default_artifact, default_artifact_path

    gs = default_artifact(*GOVERNOR_SCHEDULE_ARTIFACT)
    if gs is None:
        return None
    path = default_artifact_path(*GOVERNOR_SCHEDULE_ARTIFACT)
    return GovernorGainSchedule.from_gain_schedule(gs, source=f"design/data/{path.name}")
