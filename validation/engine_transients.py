"""Engine transients on the nonlinear coupled plant under the sampled ECU.

The plant is the coupled turboshaft (``plants.load("turboshaft")``: engine + FCU + IGV
and PTS EHSAs, 57 states) with the three LVDT demodulation filters
(:func:`validation.closed_loop.lvdt_filter`) on its LVDT signals. The ECU runs every
sample (1 ms, the loops' ECU):

1. reads the three filtered LVDT voltages and the engine sensors (the engine outputs the
   governor/limiter selection asks for);
2. runs the governor/limiter selection (:class:`design.ecu_law.LimiterSelectionLaw` of
   :func:`design.engine_outer_loop`, the governor's gains scheduled on the sensed
   corrected HP speed by the shipped table ``design/data/governor-full.schedule.json``,
   :func:`design.governor.shipped_governor_schedule`), whose fuel demand [kg/s] becomes the FCU
   metering-valve position reference through the FCU's metering characteristic
   (:func:`metering_characteristic`: the FCU plant trimmed at valve positions over its
   contour, inverted);
3. turns the vane schedules (:func:`design.default_vane_schedules`, angle against
   corrected HP speed) into piston-stroke references by inverting the EHSA crank
   linkage (:func:`plants.vanes.stroke_for_vane_angle`);
4. runs the FCU, IGV and PTS position laws of the shipped gain schedules
   (``design/data/<loop>-full.schedule.json``: :class:`design.ecu_law.ScheduledEcuLaw`,
   gains interpolated in the loop's scheduling variables read from the plant, current
   limits, back-calculation anti-windup, the operating current carried by the
   integral);
5. queues the three currents through the ECU's one-sample delay and holds them (ZOH).

Between samples the coupled plant and the filters are integrated by CVODES
(:func:`plants.integration.scaled_integrator`); a run is one CasADi ``mapaccum`` per
:data:`CHUNK_SAMPLES` samples (:func:`validation.closed_loop.run_samples`), the physical
domain checked after each (a run that leaves it stops there).

The selection's measurement mapping is built from ``selection.input_names``: the name
``pt_speed_reference`` is the throttle's reference; a name ending in ``_limit`` is a
limit, its value ``outer["limits"][name without "_limit"]`` (a number, or a callable of
the measured engine outputs giving a CasADi expression, for scheduled limits) unless a
run overrides it as an input; any other name is the engine output of that name
(``engine_<name>`` on the coupled plant).

Manoeuvres (:data:`MANOEUVRES`) and their checks: ``docs/validation.md``, section
"Engine transients on the coupled plant".
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

import plants
from design import default_vane_schedules, engine_outer_loop
from design.artifacts import default_artifact
from design.ecu_law import LimiterSelectionLaw, ScheduledEcuLaw
from design.engine_schedules import corrected_speed
from design.errors import DesignError
from design.governor import shipped_governor_schedule
from design.protection import ACCEL_TIT_LIMIT, SURGE_ALLOWANCE
from design.registry import loop_definition
from linearize import trim
from linearize.trim import ground_idle
from plants.atmosphere import ENVELOPE_DAYS
from plants.compiled import compiled, evaluate
from plants.compose import connect
from plants.errors import SimulationError, TurboctlError
from plants.integration import CVODES, RODAS3_METHOD, interval_integrator, scaled_ode
from plants.simulation import check_domain
from plants.vanes import stroke_for_vane_angle

from .closed_loop import lvdt_filter, run_samples
from .results import Check, Curve, FigureSpec, Section, Table, check_ge, check_le, guarded

__all__ = ["DAYS", "MANOEUVRES", "Throttle", "TransientLimits", "CoupledEngineEcu",
           "coupled_engine_ecu", "metering_characteristic",
           "selection_measurements", "simulate_coupled", "run_manoeuvre",
           "manoeuvre_section", "transient_sections", "transient_rows"]

RPM = math.pi / 30.0
#: rated output shaft power [W] (seed: 1118.5 kW at 3000 rpm output)
RATED_POWER = 1118.5e3
#: the ambient days of the studies, by name (plants.atmosphere.ENVELOPE_DAYS)
DAYS = {d.name: d for d in ENVELOPE_DAYS}
#: the manoeuvres: name -> (title, default duration [s])
MANOEUVRES = {"accel": ("idle -> maximum acceleration", 12.0),
              "decel": ("maximum -> idle deceleration", 10.0),
              "dump": ("full load dump at maximum", 8.0),
              "accept": ("load acceptance 50 -> 100 %", 10.0)}
#: the position loops the ECU runs, with the prefix of their part on the coupled plant
LOOPS = ("fcu", "igv", "pts")
#: the coupled plant's current input of each loop
CURRENT_INPUT = {"fcu": "fuel_current", "igv": "igv_current", "pts": "pts_current"}
_LOOP_OF_CURRENT = {v: k for k, v in CURRENT_INPUT.items()}
#: time of the throttle or load step in every manoeuvre [s]
STEP_TIME = 1.0
#: CVODES tolerances of the studies' runs: against 1e-6 / 1e-8 the PT speed of a 3-s
#: load acceptance differs by 0.002 rpm, for a third less time
STUDY_RTOL, STUDY_ATOL = 1e-5, 1e-7
#: relaxation of the steady state's vane-schedule iteration (engine_steady)
VANE_RELAXATION = 0.7
#: integration of the studies' runs: the compiled RODAS3 fast path (agreement with CVODES
#: at STUDY_RTOL tested in tests/test_engine_transients_fast.py)
STUDY_METHOD = RODAS3_METHOD
#: ECU samples per mapaccum call (the domain is checked after each: a run that leaves
#: it stops within half a second of the exit)
CHUNK_SAMPLES = 500
#: RODAS3 steps per ECU interval on the fast path (``method="rodas3"``)
RODAS3_STEPS = 1

_CACHE: dict = {}


# ------------------------------------------------------------------ definitions
@dataclass(frozen=True)
class Throttle:
    """A throttle setting: the PT speed reference [rad/s] and the drivetrain load demand
    (the engine's ``load_demand``: 1 absorbs the rated power at the rated output speed;
    ``load_torque`` is 0, the vehicle load alone)."""

    pt_speed_reference: float
    load_demand: float


@dataclass(frozen=True)
class TransientLimits:
    """The limits the manoeuvres are checked against (defaults: ``docs/validation.md``).

    Attributes
    ----------
    accel_time : float
        Idle -> maximum: time from the throttle step to 95 % of the final power [s].
    lpc_surge_margin, hpc_surge_margin : float
        Smallest surge margins allowed in any manoeuvre [-] (issue 13: 8 % LPC, 10 % HPC)
        where the steady operating line has them (:func:`required_surge_margin`).
    surge_allowance : float
        Below that, how far under the steady line's own margin a transient may go [-].
    tit : float
        TIT peak [K] (the TIT limiter's limit, 2200 K, is the controller's; this is the
        material limit checked).
    hp_speed_fraction : float
        HP speed peak over the design HP speed (the overspeed flag's 105 %).
    pt_overspeed_fraction : float
        PT speed peak over the rated PT speed in the load dump (110 %).
    idle_undershoot : float
        Deceleration: the HP speed may not fall more than this fraction below the ground
        idle HP speed (the idle governor's minimum: ``hp_speed_idle``; its PI may dip
        under it by a little before it holds).
    droop_pct, recovery_time, band_pct
        Load acceptance: PT speed droop [% of rated], time to re-enter and stay in the
        ``+-band_pct`` band after the step [s].
    flameout : float
        Largest allowed ``flameout`` output (0 burning, 1 out).
    """

    accel_time: float = 5.0
    lpc_surge_margin: float = 0.08
    hpc_surge_margin: float = 0.10
    surge_allowance: float = SURGE_ALLOWANCE
    tit: float = ACCEL_TIT_LIMIT
    hp_speed_fraction: float = 1.05
    pt_overspeed_fraction: float = 1.10
    idle_undershoot: float = 0.01
    droop_pct: float = 10.0
    recovery_time: float = 8.0
    band_pct: float = 1.0
    flameout: float = 0.5


# ------------------------------------------------------------------ small laws
def metering_characteristic(fcu, fractions=None) -> tuple[np.ndarray, np.ndarray]:
    """The FCU's metering characteristic: delivered fuel mass flow [kg/s] against valve
    position [m], from the FCU plant itself.

    The FCU plant (the coupled plant's part, at its nominal pump speed and downstream
    pressure) is trimmed with its metering valve held at each position (the solenoid
    current free); the delivered mass flow is read at each. The pressure-regulating
    valve holds the metering pressure drop, so the characteristic hardly depends on the
    pump speed and the downstream pressure; the governor's integral takes up the rest.

    Returns
    -------
    flow, position : ndarray
        Increasing flows [kg/s] and their valve positions [m] (the table the ECU
        interpolates to turn a fuel demand into a position reference).
    """
    end = float(fcu.params.metering_contour_end)
    fractions = np.linspace(0.0, 1.0, 21) if fractions is None else np.asarray(fractions)
    op, flow, pos = None, [], []
    for frac in fractions[::-1]:  # from full open: the closed valve trims last
        op = trim(fcu, fix={"metering_valve_position": float(frac) * end},
                  free=["current"], initial=op)
        flow.append(float(op.output("delivered_mass_flow")))
        pos.append(float(frac) * end)
    flow, pos = np.asarray(flow[::-1]), np.asarray(pos[::-1])
    if np.any(np.diff(flow) <= 0):
        raise DesignError("FCU metering characteristic: the delivered flow does not rise "
                          "with the valve position")
    return flow, pos


def selection_measurements(input_names, outer: dict, engine_outputs: Mapping,
                           external: Mapping) -> list:
    """The selection's input vector, by name (the mapping of the module notes).

    Parameters
    ----------
    input_names : sequence of str
        ``selection.input_names``.
    outer : dict
        :func:`design.engine_outer_loop`'s result (its ``"limits"``).
    engine_outputs : mapping
        Engine output name (unprefixed) -> value or CasADi expression.
    external : mapping
        ``pt_speed_reference`` and any limit overridden by the run (name -> value).
    """
    out = []
    for name in input_names:
        if name in external:
            out.append(external[name])
        elif name == "pt_speed_reference":
            raise DesignError("selection input 'pt_speed_reference' has no value")
        elif name.endswith("_limit"):
            key = name[:-len("_limit")]
            limits = outer.get("limits", {})
            if key not in limits:
                raise DesignError(f"selection input {name!r}: the outer loop's limits have "
                                  f"no {key!r} (they have {', '.join(limits)})")
            value = limits[key]
            out.append(value(engine_outputs) if callable(value) else float(value))
        elif name in engine_outputs:
            out.append(engine_outputs[name])
        else:
            raise DesignError(f"selection input {name!r} is neither the PT speed reference, "
                              f"a limit nor an engine output")
    return out


def _limit_inputs(sel) -> list[str]:
    """The selection's limit inputs (run inputs a study may override)."""
    return [n for n in sel.input_names if n.endswith("_limit")]


# ------------------------------------------------------------------ the model
@dataclass
class CoupledEngineEcu:
    """The coupled plant, its ECU laws and what they were built from.

    Attributes
    ----------
    plant : plants.model.Plant
        ``plants.load("turboshaft")``.
    held : plants.model.Plant
        The plant with the three LVDT filters (``fcu_lvdt_filtered`` ...), integrated
        between samples; its inputs are the plant's.
    engine : plants.model.Plant
        ``plants.load("engine")`` (the steady states are trimmed on it first).
    outer : dict
        :func:`design.engine_outer_loop` result.
    selection_law : LimiterSelectionLaw
    laws : dict
        ``{loop: ScheduledEcuLaw}``.
    loops : dict
        ``{loop: FeedbackLoop}`` of the shipped nominal designs (ECU, LVDT, bias).
    schedules : dict
        The vane schedules.
    metering : tuple
        :func:`metering_characteristic` (flow, position).
    """

    plant: object
    held: object
    engine: object
    outer: dict
    selection_law: LimiterSelectionLaw
    laws: dict
    loops: dict
    schedules: dict
    metering: tuple
    cache: dict = field(default_factory=dict)

    @property
    def sample_time(self) -> float:
        return self.selection_law.sample_time

    @property
    def rated_pt_speed(self) -> float:
        return float(self.engine.nominal_state()[self.engine.state_index("pt_speed")])

    @property
    def design_hp_speed(self) -> float:
        return float(self.engine.nominal_state()[self.engine.state_index("hp_speed")])

    def maximum(self, day=None) -> Throttle:
        """Maximum: PT speed reference at the rated PT speed, drivetrain demand 1 (the
        rated power at the rated output speed), flat-rated on a ``day`` whose engine
        cannot give it at the rating TIT (:data:`validation.engine_studies.RATING_TIT`,
        the calibrated rated TIT): there the demand whose steady TIT is the rating TIT
        (the hot day and 3000 m: the ambient study's TIT-limited maximum)."""
        if day is None:
            return Throttle(self.rated_pt_speed, 1.0)
        key = ("maximum", day.name)
        if key not in self.cache:
            self.cache[key] = Throttle(self.rated_pt_speed, self._rated_demand(day))
        return self.cache[key]

    def _rated_demand(self, day) -> float:
        """The largest drivetrain demand <= 1 whose steady TIT at ``day`` (PT at rated
        speed, vanes on their schedules) is at most the rating TIT: a secant on the
        demand (TIT rises with it), to 0.05 K."""
        from .engine_studies import RATING_TIT

        def tit(demand):
            op = self.engine_steady(day, Throttle(self.rated_pt_speed, demand))
            return float(op.output("tit")) - RATING_TIT

        hi = 1.0
        f_hi = tit(hi)
        if f_hi <= 0.05:
            return 1.0
        lo, f_lo = 0.5, tit(0.5)
        for _ in range(30):
            if f_lo > 0:
                lo, f_lo = 0.5 * lo, tit(0.5 * lo)
                continue
            mid = hi - f_hi * (hi - lo) / (f_hi - f_lo)
            f_mid = tit(mid)
            if abs(f_mid) < 0.05:
                return float(mid)
            if f_mid > 0:
                hi, f_hi = mid, f_mid
            else:
                lo, f_lo = mid, f_mid
        raise SimulationError(f"maximum at {day.name}: the rating TIT was not bracketed")

    def idle(self) -> Throttle:
        """Idle: PT speed reference at the engine's ``pt_speed_idle`` (50 %), drivetrain
        demand such that it absorbs the ground-idle load (``linearize.ground_idle`` at
        ISA, docs/plants/engine.md) at the idle output speed."""
        if "idle" not in self.cache:
            gi = ground_idle(self.engine)
            prm = self.engine.params
            w = float(prm.pt_speed_idle) / float(prm.gear_ratio)
            g = (float(prm.drivetrain_torque_constant) + float(prm.drivetrain_torque_linear)
                 * w + float(prm.drivetrain_torque_quadratic) * w * w)
            self.cache["idle"] = Throttle(float(prm.pt_speed_idle),
                                          float(gi.input("load_torque")) / g)
        return self.cache["idle"]

    def partial(self, fraction: float, day=None) -> Throttle:
        """Rated PT speed with the drivetrain demand ``fraction`` of the maximum's
        (:meth:`maximum` at ``day``; without a day: ``fraction`` of rated)."""
        return Throttle(self.rated_pt_speed,
                        float(fraction) * self.maximum(day).load_demand)

    # ------------------------------------------------------------ steady states
    def engine_steady(self, day, throttle: Throttle):
        """The engine's steady state at ``day`` and ``throttle`` with the vanes on their
        schedules: PT speed held at the reference (the governor's integral makes the
        error zero), fuel flow free; the vane angles iterated to the schedule's at the
        trimmed corrected speed (a contraction: a few iterations)."""
        key = ("engine", day.name, throttle)
        if key in self.cache:
            return self.cache[key]
        e = self.engine
        ang = {k: float(e.nominal_inputs()[e.input_index(f"{k}_angle")]) for k in LOOPS[1:]}
        op = None
        for _ in range(40):
            fix = {"pt_speed": throttle.pt_speed_reference, "load_torque": 0.0,
                   "load_demand": throttle.load_demand, **day.inputs(),
                   "igv_angle": ang["igv"], "pts_angle": ang["pts"]}
            op = trim(e, fix=fix, free=["fuel_flow"], initial=op)
            corr = float(corrected_speed(op.output("hp_speed"), op.output("T1")))
            new = {k: self.schedules[k](corr, warn=False)[0] for k in ang}
            change = max(abs(new[k] - ang[k]) for k in ang)
            # relaxed: opening the PTS speeds the gas generator up, which closes it again
            # (the plain iteration alternates, factor -0.3 to -0.45 a step)
            ang = {k: ang[k] + VANE_RELAXATION * (new[k] - ang[k]) for k in ang}
            if change < 1e-10:
                break
        else:
            raise SimulationError(f"steady state at {day.name}: the vane schedules did not "
                                  f"converge")
        self.cache[key] = op
        return op

    def steady(self, day, throttle: Throttle) -> dict:
        """The sampled closed loop's steady state at ``day`` and ``throttle``: the coupled
        plant trimmed at the engine's steady fuel flow and vane angles (currents free),
        the filters at the LVDT signals, every law at rest there.

        Returns ``{"x": held states, "u": plant inputs, "q": selection states,
        "xc": {loop: law state}, "currents": {loop: A}, "engine": engine op,
        "plant_op": coupled op}``.
        """
        key = ("coupled", day.name, throttle)
        if key in self.cache:
            return self.cache[key]
        eop = self.engine_steady(day, throttle)
        p = self.plant
        x0, u0 = self._guess(eop, throttle, day)
        fix = {"fuel_mass_flow": float(eop.input("fuel_flow")),
               "igv_vane_angle": float(eop.input("igv_angle")),
               "pts_vane_angle": float(eop.input("pts_angle")),
               "load_torque": 0.0, "load_demand": throttle.load_demand, **day.inputs()}
        op = trim(p, fix=fix, free=["fuel_current", "igv_current", "pts_current"],
                  initial=(x0, u0))
        x, u = np.asarray(op.states, float), np.asarray(op.inputs, float)
        y = p.output(x, u)
        filt = [float(y[p.output_index(f"{k}_lvdt_signal")]) for k in LOOPS]
        xh = np.concatenate([x, filt])
        currents = {k: float(u[p.input_index(CURRENT_INPUT[k])]) for k in LOOPS}
        sched = self._scheduling_numeric(x, u)
        xc = {k: self.laws[k].initial_state(currents[k], sched[k]) for k in LOOPS}
        # the demand the ECU must be sending: the table's flow at the trimmed valve
        flow, pos = self.metering
        x_valve = float(x[p.state_index("fcu_metering_valve_position")])
        demand = float(np.interp(x_valve, pos, flow))
        q = self._selection_at_rest(demand, self._engine_values(y), throttle)
        out = {"x": xh, "u": u, "q": q, "xc": xc, "currents": currents, "engine": eop,
               "plant_op": op, "demand": demand, "throttle": throttle, "day": day}
        self.cache[key] = out
        return out

    def _guess(self, eop, throttle: Throttle, day):
        """The coupled trim's first guess from the parts' own steady states at the
        engine's: the engine's states; the FCU trimmed for the fuel flow at the AGB pump
        speed and the manifold pressure of the nozzle law; each EHSA trimmed at the stroke
        of its vane angle; the manifold at the combustor pressure plus the nozzle drop."""
        p, prm = self.plant, self.plant.params
        x0 = p.nominal_state().copy()
        for k, n in enumerate(self.engine.state_names):
            x0[p.state_index(f"engine_{n}")] = eop.states[k]
        u0 = p.input_vector({"load_torque": 0.0, "load_demand": throttle.load_demand,
                             **day.inputs()})
        wf = float(eop.input("fuel_flow"))
        c, rho = prm.coupling, float(prm.fcu.density)
        drop = 0.5 * rho * (wf / rho / (float(c.nozzle_discharge_coefficient)
                                        * float(c.nozzle_area))) ** 2
        p_man = float(eop.output("p4")) - day.pressure + drop
        x0[p.state_index("manifold_pressure")] = p_man
        fcu = p.parts["fcu"]
        fop = trim(fcu, fix={"delivered_mass_flow": wf, "pump_speed": float(
            c.agb_ratio) * float(eop.state("hp_speed")), "downstream_pressure": p_man},
            free=["current"])
        for k, n in enumerate(fcu.state_names):
            x0[p.state_index(f"fcu_{n}")] = fop.states[k]
        u0[p.input_index("fuel_current")] = fop.input("current")
        for k in LOOPS[1:]:
            part, kp = p.parts[k], getattr(prm, k)
            y = float(stroke_for_vane_angle(float(eop.input(f"{k}_angle")),
                                            float(kp.stroke) / 2, float(kp.linkage_arm),
                                            float(kp.vane_angle_mid)))
            eh = trim(part, fix={"piston_position": y, "load_force": 0.0}, free=["current"])
            for j, n in enumerate(part.state_names):
                x0[p.state_index(f"{k}_{n}")] = eh.states[j]
            u0[p.input_index(CURRENT_INPUT[k])] = eh.input("current")
        return x0, u0

    def _engine_values(self, y) -> dict:
        p = self.plant
        return {n: float(y[p.output_index(f"engine_{n}")]) for n in self.engine.output_names}

    def _selection_at_rest(self, demand: float, engine_y: dict, throttle: Throttle):
        """The selection's states at rest at the trimmed state: every integrator started
        at ``demand - w_0`` and the law run at the constant measurements until it settles
        (the non-selected loops' tracking, time constant ``T_t``); the delivered demand
        must then be ``demand`` (a limiter holding the state below the reference is not a
        steady state of this throttle: SimulationError)."""
        law = self.selection_law
        meas = np.asarray([float(v) for v in selection_measurements(
            law.input_names, self.outer, engine_y,
            {"pt_speed_reference": throttle.pt_speed_reference})])
        q = law.initial_state(demand, dict(zip(law.input_names, meas)))
        n = int(math.ceil(20.0 * self.outer["selection"].tracking_time / law.sample_time))
        run = law.function().mapaccum("selection_rest", n)
        qs, ws, _ = run(q, np.tile(meas[:, None], (1, n)))
        q = np.asarray(qs)[:, -1]
        w_end = float(np.asarray(ws)[0, -1])
        if abs(w_end - demand) > 1e-6 * max(1.0, abs(demand)):
            raise SimulationError(f"steady state: the selection delivers {w_end * 3600:.4g}"
                                  f" kg/h, not the trimmed {demand * 3600:.4g} kg/h (a limiter"
                                  f" holds the engine at this throttle)")
        return q

    # ------------------------------------------------------------ scheduling
    def _scheduling_exprs(self, x_phys, u, y) -> dict:
        """Each position law's scheduling variables on the coupled plant, from its loop
        definition (:func:`design.registry.loop_definition`): a state of the stand-alone
        plant is the coupled plant's ``<loop>_<state>``; an input is the coupled output
        of that name if there is one (``pump_speed``, driven by the AGB), else the part's
        parameter (``supply_pressure``); each divided by its scale."""
        p = self.plant
        out = {}
        for k in LOOPS:
            law, definition = self.laws[k], loop_definition(k)
            part = p.parts[k]
            vals = []
            for name in law.variables:
                var = definition.variable(name)
                if var.kind == "state":
                    expr = x_phys[p.state_index(f"{k}_{var.signal}")]
                elif f"{k}_{var.signal}" in p.output_names:
                    expr = y[p.output_index(f"{k}_{var.signal}")]
                elif var.signal in p.output_names:
                    expr = y[p.output_index(var.signal)]
                else:
                    expr = float(getattr(getattr(p.params, k), var.signal))
                vals.append(expr / var.scale(part))
            out[k] = vals
        return out

    def _scheduling_numeric(self, x, u) -> dict:
        y = self.plant.output(x, u)
        return {k: np.asarray([float(v) for v in vals]) for k, vals in
                self._scheduling_exprs(x, u, y).items()}


def _engine_and_outer_loop():
    """The shipped engine and its outer loop, shared with the engine studies' cache
    (:func:`validation.engine_closed_loop.engine_design`: the tuning is done once per
    process), else tuned here."""
    try:
        from .engine_closed_loop import engine_design
    except ImportError:  # pragma: no cover - the studies' module is optional here
        engine = plants.load("engine")
        return engine, engine_outer_loop(plant=engine)
    return engine_design()


def coupled_engine_ecu(governor_schedule="shipped") -> CoupledEngineEcu:
    """The coupled plant under its ECU, built once per process and governor schedule (the
    outer loop's tuning and the metering table take a few seconds).

    ``governor_schedule``: ``"shipped"`` (default) the governor's gains scheduled on
    corrected HP speed by the shipped table
    (:func:`design.governor.shipped_governor_schedule`); None the fixed gains tuned at
    rated (``outer["selection"]`` as :func:`design.engine_outer_loop` returns it); or a
    :class:`design.selection.GovernorGainSchedule`. The model's ``outer`` is the outer
    loop with that selection (``outer["governor_schedule"]`` the table or None)."""
    gov = governor_schedule
    if isinstance(gov, str):
        if gov != "shipped":
            raise DesignError(f"coupled ECU: governor schedule {gov!r}: 'shipped', None or "
                              f"a GovernorGainSchedule")
        gov = shipped_governor_schedule()
        if gov is None:
            raise DesignError("no shipped governor schedule (design/data/governor-full."
                              "schedule.json; python3 -m design.defaults --loop governor)")
    key = ("model", gov)
    if key in _CACHE:
        return _CACHE[key]
    plant = plants.load("turboshaft")
    engine, outer = _engine_and_outer_loop()
    sel = outer["selection"].replaced(governor_schedule=gov)
    outer = dict(outer, selection=sel, governor_schedule=gov)
    ecu = outer["designs"]["governor"].loop.ecu
    sel_law = LimiterSelectionLaw(sel, ecu.sample_time, method=ecu.discretization)
    laws, loops = {}, {}
    for k in LOOPS:
        gs = default_artifact(k, "schedule", "full")
        nominal = default_artifact(k, "design", "full")
        if gs is None or nominal is None:
            raise DesignError(f"no shipped design/schedule artifact for loop {k!r} "
                              f"(design/data)")
        loop = nominal.loop
        if not math.isclose(loop.ecu.sample_time, ecu.sample_time, rel_tol=1e-12):
            raise DesignError(f"loop {k!r}: ECU sample time {loop.ecu.sample_time:g} s is "
                              f"not the governor's {ecu.sample_time:g} s")
        loops[k] = loop
        # incremental form: the integral carries the operating current (ScheduledEcuLaw)
        laws[k] = ScheduledEcuLaw(gs, loop, fixed_bias=loop.bias)
    filters = {f"{k}_lvdt": lvdt_filter(loops[k].sensor.filter_cutoff) for k in LOOPS}
    held = connect({"plant": plant, **filters},
                   {f"{k}_lvdt.signal": f"plant.{k}_lvdt_signal" for k in LOOPS},
                   prefixes={"plant": "", **{f"{k}_lvdt": f"{k}_lvdt_" for k in LOOPS}},
                   outputs=[f"plant.{n}" for n in plant.output_names],
                   name="turboshaft_with_lvdts")
    expected = plant.state_names + [f"{k}_lvdt_filtered" for k in LOOPS]
    if held.state_names != expected or held.input_names != plant.input_names:
        raise AssertionError("coupled ECU loop: the connection's signals moved")
    y0 = engine.output(engine.nominal_state())
    vs = default_vane_schedules(float(corrected_speed(y0[engine.output_index("hp_speed")],
                                                      y0[engine.output_index("T1")])))
    metering = metering_characteristic(plant.parts["fcu"])
    model = CoupledEngineEcu(plant, held, engine, outer, sel_law, laws, loops, vs, metering)
    _CACHE[key] = model
    return model


# ------------------------------------------------------------------ the sampled run
def _sampled_run(model: CoupledEngineEcu, n: int, rtol: float = 1e-6, atol: float = 1e-8,
                 method: str = CVODES):
    """The one-call run of ``n`` samples (built once per length): carry = (scaled held
    states, selection states, the three laws' states, the delay queues), per-sample
    input = (PT speed reference, load torque, load demand, ambient pressure and
    temperature, the selection's limits)."""
    key = ("run", n, rtol, atol, method)
    if key not in model.cache:
        graph = _sampled_graph(model, n, rtol, atol, method)
        # compiled here, not where the graph was built: on a cold cache the report's
        # workers compile (two models at once), not the process that forks them
        model.cache[key] = dict(graph, run=compiled(graph["run"]) if method == RODAS3_METHOD
                                else graph["run"])
    return model.cache[key]


def _sampled_graph(model: CoupledEngineEcu, n: int, rtol: float, atol: float, method: str):
    """:func:`_sampled_run`'s dict with its run as a CasADi graph (not compiled), built
    once per length."""
    key = ("graph", n, rtol, atol, method)
    if key in model.cache:
        return model.cache[key]
    p, held, sel_law = model.plant, model.held, model.selection_law
    scale = held.state_scales()
    z, ode = scaled_ode(held.x, ca.substitute(held.f, held.p, ca.DM(held.parameter_vector)),
                        scale)
    dt = model.sample_time
    try:
        integ = interval_integrator("coupled_ecu_interval", z, ode, p=held.u, interval=dt,
                                    method=method, rtol=rtol, atol=atol,
                                    steps=RODAS3_STEPS)
    except ValueError as exc:
        raise SimulationError(f"coupled ECU run: {exc}") from exc
    x_phys = z[:p.nstates] * ca.DM(scale[:p.nstates])
    filtered = {k: z[p.nstates + j] * float(scale[p.nstates + j]) for j, k in enumerate(LOOPS)}
    limits = _limit_inputs(sel_law)
    ext_names = ["pt_speed_reference", "load_torque", "load_demand", "ambient_pressure",
                 "ambient_temperature"] + limits
    w = ca.SX.sym("w", len(ext_names))
    wv = dict(zip(ext_names, ca.vertsplit(w)))
    delays = {k: model.loops[k].ecu.discrete_delay() for k in LOOPS}
    nds = {k: delays[k].nstates for k in LOOPS}
    queues = {k: ca.SX.sym(f"queue_{k}", nds[k]) for k in LOOPS}
    applied = {}
    for k in LOOPS:
        d = delays[k]
        cd = np.asarray(d.C, float).reshape(1, -1)
        applied[k] = ca.mtimes(ca.DM(cd), queues[k]) if nds[k] else None
    # the measured outputs at the sample, with the currents the plant holds now
    u_meas = ca.vertcat(*[(applied[_LOOP_OF_CURRENT[n]] if n in _LOOP_OF_CURRENT
                           and applied[_LOOP_OF_CURRENT[n]] is not None else
                           (wv[n] if n in wv else ca.SX(0))) for n in p.input_names])
    y = p.h_function(x_phys, u_meas, p.parameter_vector)
    engine_y = {n: y[p.output_index(f"engine_{n}")] for n in model.engine.output_names}
    q = ca.SX.sym("q", sel_law.nstates)
    sel_in = ca.vertcat(*selection_measurements(
        sel_law.input_names, model.outer, engine_y,
        {"pt_speed_reference": wv["pt_speed_reference"], **{n: wv[n] for n in limits}}))
    q_next, demand, selected = sel_law.function()(q, sel_in)
    flow, pos = model.metering
    table = ca.interpolant("fcu_metering_inverse", "linear", [flow.tolist()], pos.tolist())
    refs = {"fcu": table(ca.fmin(ca.fmax(demand, float(flow[0])), float(flow[-1])))}
    corrected = corrected_speed(engine_y["hp_speed"], engine_y["T1"])
    for k in LOOPS[1:]:
        prm = getattr(p.params, k)
        angle = model.schedules[k].casadi(corrected)
        refs[k] = stroke_for_vane_angle(angle, float(prm.stroke) / 2, float(prm.linkage_arm),
                                        float(prm.vane_angle_mid))
    sched = model._scheduling_exprs(x_phys, u_meas, y)
    xcs, xc_next, cmds, now, q_queue_next, clamped = {}, {}, {}, {}, {}, []
    for k in LOOPS:
        law = model.laws[k]
        xcs[k] = ca.SX.sym(f"xc_{k}", law.nstates)
        xc_next[k], cmds[k], cl_k = law.function()(xcs[k], refs[k], filtered[k],
                                                  ca.vertcat(*sched[k]))
        clamped.append(cl_k)
        d = delays[k]
        dd = float(np.asarray(d.D, float).reshape(-1)[0])
        now[k] = (applied[k] if applied[k] is not None else 0) + dd * cmds[k]
        if nds[k]:
            q_queue_next[k] = (ca.mtimes(ca.DM(np.asarray(d.A, float).reshape(nds[k], nds[k])),
                                         queues[k])
                               + ca.DM(np.asarray(d.B, float).reshape(nds[k], 1)) * cmds[k])
        else:
            q_queue_next[k] = queues[k]
    u_now = ca.vertcat(*[now[_LOOP_OF_CURRENT[n]] if n in _LOOP_OF_CURRENT else
                         (wv[n] if n in wv else ca.SX(0)) for n in p.input_names])
    z_next = integ(x0=z, p=u_now)["xf"]
    carry = ca.vertcat(z, q, *[xcs[k] for k in LOOPS], *[queues[k] for k in LOOPS])
    carry_next = ca.vertcat(z_next, q_next, *[xc_next[k] for k in LOOPS],
                            *[q_queue_next[k] for k in LOOPS])
    record = ca.vertcat(demand, selected, *[refs[k] for k in LOOPS],
                        *[now[k] for k in LOOPS], *[cmds[k] for k in LOOPS],
                        sum(clamped))
    # common subexpressions merged (the stages' right-hand sides, the measurement and
    # the scheduling read the same quantities): the same operations, fewer of them
    step = ca.Function("coupled_ecu_step", [carry, w], ca.cse([carry_next, record]))
    run = step.mapaccum("coupled_ecu_run", n)
    out = {"run": run, "ext": ext_names,
           "nq": sel_law.nstates, "nx": {k: model.laws[k].nstates for k in LOOPS},
           "nd": nds, "scale": scale}
    model.cache[key] = out
    return out


def _output_map(model: CoupledEngineEcu):
    """The fast path's compiled map of the plant's outputs over ``CHUNK_SAMPLES + 1``
    columns, built once per model (the report builds it before its workers fork:
    :func:`prepare_fast_path`)."""
    if "output_map" not in model.cache:
        model.cache["output_map"] = compiled(_output_graph(model))
    return model.cache["output_map"]


def _output_graph(model: CoupledEngineEcu):
    """:func:`_output_map` as a CasADi graph (not compiled), built once per model."""
    if "output_graph" not in model.cache:
        p = model.plant
        ins = p.h_function.sx_in()  # common subexpressions merged: same numbers, less work
        h = ca.Function("coupled_h", ins, ca.cse(p.h_function.call(ins)))
        model.cache["output_graph"] = h.map("coupled_outputs", "serial", CHUNK_SAMPLES + 1,
                                            [2], [])
    return model.cache["output_graph"]


def prepare_fast_path(model: CoupledEngineEcu) -> None:
    """Build the graphs of the studies' run (:data:`CHUNK_SAMPLES` samples at the
    studies' tolerances) and output map now, with their common subexpressions merged
    (about 1 s): the report's transient jobs, forked after this, inherit them instead of
    each building them. Each job then compiles them (on a warm cache: generates their C
    code, whose hash finds the library)."""
    _sampled_graph(model, CHUNK_SAMPLES, STUDY_RTOL, STUDY_ATOL, STUDY_METHOD)
    if STUDY_METHOD == RODAS3_METHOD:
        _output_graph(model)


def _outputs(model: CoupledEngineEcu, x: np.ndarray, u: np.ndarray, method: str) -> np.ndarray:
    """The plant's outputs at the samples (columns of ``x``, ``u``). The fast path
    evaluates them with one compiled map of ``CHUNK_SAMPLES + 1`` columns, chunk by chunk
    (the outputs hold the surge lines' Newton steps: the costliest part of a run after
    the integration)."""
    p = model.plant
    if method != RODAS3_METHOD:
        return np.asarray(p.h_function.map(x.shape[1])(x, u, p.parameter_vector))
    width = CHUNK_SAMPLES + 1
    fmap = _output_map(model)
    m = x.shape[1]
    ys = np.empty((p.noutputs, m))
    for k0 in range(0, m, width):
        k1 = min(k0 + width, m)
        xa = np.zeros((x.shape[0], width))
        ua = np.zeros((u.shape[0], width))
        xa[:, :k1 - k0], ua[:, :k1 - k0] = x[:, k0:k1], u[:, k0:k1]
        if k1 - k0 < width:  # pad with the last sample (a physical point)
            xa[:, k1 - k0:] = x[:, k1 - 1:k1]
            ua[:, k1 - k0:] = u[:, k1 - 1:k1]
        # on numpy arrays (a FunctionBuffer): no conversion to and from DM per chunk
        ys[:, k0:k1] = evaluate(fmap, [xa, ua, p.parameter_vector])[0][0][:, :k1 - k0]
    return ys


def simulate_coupled(model: CoupledEngineEcu, start: dict, duration: float,
                     inputs: Mapping | None = None, *, truncate: bool = False,
                     rtol: float = 1e-6, atol: float = 1e-8, method: str = CVODES) -> dict:
    """Run the coupled plant under the sampled ECU from a steady state.

    Parameters
    ----------
    model : CoupledEngineEcu
    start : dict
        :meth:`CoupledEngineEcu.steady`.
    duration : float
        [s] (a multiple of the ECU sample time is used).
    inputs : mapping, optional
        ``pt_speed_reference`` [rad/s], ``load_demand``, ``load_torque`` [N m],
        ``ambient_pressure`` [Pa], ``ambient_temperature`` [K] and the selection's limit
        inputs: constants or callables of time (sampled at the interval's midpoint and
        held). Default: the start's values.
    truncate : bool
        A trajectory that leaves the physical domain returns its samples before the exit,
        with ``"domain_exit"`` = ``{"time", "signal", "message"}`` (None when it stays
        inside); False: the exit raises.
    rtol, atol : float
        CVODES tolerances (``method="cvodes"``).
    method : str
        ``"cvodes"`` (error-controlled, the reference) or ``"rodas3"``: the fast path,
        :func:`plants.integration.rosenbrock_integrator` with :data:`RODAS3_STEPS` steps
        per ECU interval, the run compiled to C and cached (:func:`plants.compiled.compiled`);
        its agreement with CVODES is tested (``tests/test_engine_transients_fast.py``).

    Returns
    -------
    dict
        ``{"time": samples, <plant output>: array, "fuel_demand", "selected",
        "<loop>_reference", "<loop>_current", "<loop>_command", "clamped"}`` at every
        ECU sample (the ECU's records at the last sample repeat the one before).

    Raises
    ------
    plants.errors.SimulationError
        CVODES failed, a state turned non-finite, or (unless ``truncate``) the trajectory
        left the plant's physical domain (time, signal and bound named).
    """
    dt = model.sample_time
    n = int(round(duration / dt))
    if n < 2:
        raise SimulationError(f"coupled ECU run: duration {duration!r} s is under two "
                              f"samples")
    chunk = min(n, CHUNK_SAMPLES)
    built = _sampled_run(model, chunk, rtol, atol, method)
    ext = built["ext"]
    given = dict(inputs or {})
    for name in given:
        if name not in ext:
            raise SimulationError(f"coupled ECU run: unknown input {name!r} (inputs: "
                                  f"{', '.join(ext)})")
    u0, p = start["u"], model.plant
    defaults = {"pt_speed_reference": start["throttle"].pt_speed_reference,
                **{name: float(u0[p.input_index(name)]) for name in ext[1:5]}}
    engine_y = model._engine_values(p.output(start["x"][:p.nstates], u0))
    for name in ext[5:]:
        defaults[name] = selection_measurements([name], model.outer, engine_y, {})[0]
    times = np.arange(n + 1) * dt
    mid = times[:-1] + 0.5 * dt
    def sampled(name, at):  # a constant without a Python call per sample
        value = given.get(name, defaults[name])
        if callable(value):
            return [value(t) for t in at]
        return np.full(at.size, float(value))

    w = np.array([sampled(name, mid) for name in ext], dtype=float)
    w_at = np.array([sampled(name, times) for name in ext], dtype=float)
    if not (np.all(np.isfinite(w)) and np.all(np.isfinite(w_at))):
        raise SimulationError("coupled ECU run: an input value is not finite")
    scale = built["scale"]
    nh = model.held.nstates
    carry = np.concatenate([start["x"] / scale, start["q"],
                            *[start["xc"][k] for k in LOOPS],
                            *[np.full(built["nd"][k], start["currents"][k]) for k in LOOPS]])
    # in chunks of CHUNK_SAMPLES (one mapaccum each), the domain checked after each: a
    # run that leaves it stops there instead of integrating a non-physical state
    xs, recs, exit_, k0 = [carry[:nh, None] * scale[:, None]], [], None, 0
    fast, ys_c, y_end = method == RODAS3_METHOD, [], None
    while k0 < n and exit_ is None:
        m = min(chunk, n - k0)
        run = built["run"] if m == chunk else _sampled_run(model, m, rtol, atol, method)["run"]
        carries, records = run_samples(run, carry, w[:, k0:k0 + m],
                                       times[k0:k0 + m + 1], "coupled ECU run")
        carry = carries[:, -1]
        xc = carries[:nh] * scale[:, None]
        rec_c = np.asarray(records)
        # the plant's inputs at these samples: the applied currents, the others sampled
        uh = w_at[:, k0:k0 + m + 1]
        uc = np.empty((p.ninputs, m + 1))
        for j, name in enumerate(p.input_names):
            if name in _LOOP_OF_CURRENT:
                row = rec_c[2 + len(LOOPS) + LOOPS.index(_LOOP_OF_CURRENT[name])]
                uc[j] = np.append(row, row[-1])
            else:
                uc[j] = uh[ext.index(name)]
        # fast path: the chunk's outputs once, read by the domain check and kept for the
        # record (its columns but the last are the record's: the last's applied currents
        # are the next chunk's first, except at the run's end)
        # (the held plant's outputs are the plant's)
        yc = _outputs(model, xc[:p.nstates], uc, method) if fast else None
        try:
            check_domain(model.held, times[k0:k0 + m + 1], xc, uc, yc)
        except SimulationError as exc:
            if not truncate or not hasattr(exc, "time"):
                raise
            exit_ = {"time": float(exc.time), "signal": exc.signal,
                     "message": str(exc).split(" with state")[0]}
        xs.append(xc[:, 1:])
        recs.append(rec_c)
        if fast:
            ys_c.append(yc[:, :m])
            y_end = yc[:, m:]
        k0 += m
    xh = np.hstack(xs)
    rec = np.hstack(recs)
    rec = np.hstack([rec, rec[:, -1:]])
    times = times[:xh.shape[1]]
    w_at = w_at[:, :xh.shape[1]]
    uh = np.empty((p.ninputs, times.size))
    for k, name in enumerate(p.input_names):
        if name in _LOOP_OF_CURRENT:
            uh[k] = rec[2 + len(LOOPS) + LOOPS.index(_LOOP_OF_CURRENT[name])]
        else:
            uh[k] = w_at[ext.index(name)]
    ys = np.hstack(ys_c + [y_end]) if fast else None
    if exit_ is not None:  # nothing non-physical is returned
        keep = times < exit_["time"]
        if keep.sum() < 2:
            raise SimulationError(f"coupled ECU run: {exit_['message']}")
        times, xh, uh, rec, w_at = (times[keep], xh[:, keep], uh[:, keep], rec[:, keep],
                                    w_at[:, keep])
        ys = None if ys is None else ys[:, keep]
    if ys is None:
        ys = _outputs(model, xh[:p.nstates], uh, method)
    out = {"time": times, "domain_exit": exit_}
    for k, name in enumerate(p.output_names):
        out[name] = ys[k]
    out["fuel_demand"], out["selected"] = rec[0], rec[1]
    for j, k in enumerate(LOOPS):
        out[f"{k}_reference"] = rec[2 + j]
        out[f"{k}_current"] = rec[2 + len(LOOPS) + j]
        out[f"{k}_command"] = rec[2 + 2 * len(LOOPS) + j]
        out[f"{k}_measurement"] = xh[p.nstates + j]
    out["clamped"] = rec[-1]
    for name in ext:
        out[f"input_{name}"] = w_at[ext.index(name)]
    return out


# ------------------------------------------------------------------ the manoeuvres
def _step(before: float, after: float, at: float = STEP_TIME) -> Callable[[float], float]:
    return lambda t: before if t < at else after


def manoeuvre_plan(model: CoupledEngineEcu, manoeuvre: str, day=None):
    """``(start throttle, end throttle)`` of a manoeuvre at ``day`` (the maximum
    flat-rated there: :meth:`CoupledEngineEcu.maximum`); the step is at
    :data:`STEP_TIME`."""
    idle, mx = model.idle(), model.maximum(day)
    if manoeuvre == "accel":
        return idle, mx
    if manoeuvre == "decel":
        return mx, idle
    if manoeuvre == "dump":
        return mx, Throttle(mx.pt_speed_reference, 0.0)
    if manoeuvre == "accept":
        return model.partial(0.5, day), mx
    raise DesignError(f"manoeuvre {manoeuvre!r}: known {', '.join(MANOEUVRES)}")


def run_manoeuvre(model: CoupledEngineEcu, manoeuvre: str, day, *,
                  duration: float | None = None,
                  limits: TransientLimits | None = None, method: str = STUDY_METHOD) -> dict:
    """Run one manoeuvre at one day and check it (``method``: see :func:`simulate_coupled`).

    Returns ``{"manoeuvre", "day", "metrics": {...}, "checks": [Check], "run": the
    simulate_coupled record or None, "error": message or None}``. A failed trim or a
    solver failure is a failed check with its reason; a trajectory leaving the physical
    domain is a failed check at its time, the metrics computed up to it.
    """
    limits = limits or TransientLimits()
    title, default_duration = MANOEUVRES[manoeuvre]
    duration = default_duration if duration is None else float(duration)
    start_t, end_t = manoeuvre_plan(model, manoeuvre, day)
    label = f"{manoeuvre} {day.name}"
    out = {"manoeuvre": manoeuvre, "day": day.name, "title": title, "metrics": {},
           "checks": [], "run": None, "error": None, "limits": limits}
    try:
        start = model.steady(day, start_t)
        final = model.engine_steady(day, end_t)
        idle_op = model.engine_steady(day, model.idle())
    except (TurboctlError, ArithmeticError, ValueError, RuntimeError) as exc:
        out["error"] = f"{type(exc).__name__}: {exc}"
        out["checks"].append(Check(f"{label}: steady states trimmed", False, None, None, "",
                                   "", out["error"][:400]))
        return out
    inputs = {"pt_speed_reference": _step(start_t.pt_speed_reference,
                                          end_t.pt_speed_reference),
              "load_demand": _step(start_t.load_demand, end_t.load_demand)}
    try:
        r = simulate_coupled(model, start, duration, inputs, truncate=True,
                             rtol=STUDY_RTOL, atol=STUDY_ATOL, method=method)
    except (TurboctlError, ArithmeticError, ValueError, RuntimeError) as exc:
        out["error"] = f"{type(exc).__name__}: {exc}"[:400]
        out["checks"].append(Check(f"{label}: run completed", False, None, None, "", "",
                                   out["error"]))
        return out
    out["run"] = r
    out["metrics"], out["checks"] = _assess(model, manoeuvre, day, r, start, final, idle_op,
                                            end_t, limits, duration)
    return out


def required_surge_margin(model, compressor: str, corrected_speed, minimum: float,
                          allowance: float) -> np.ndarray:
    """The surge margin a transient must keep at each corrected HP speed [rad/s]:
    ``minimum`` where the steady operating line has it, else the steady line's own margin
    less ``allowance`` (no fuel schedule can keep a margin the steady line lacks; the
    acceleration schedule sits at its floor there: design.protection). The steady line's
    margins are the schedules' design record (ISA; the corrected line collapses across
    the days, docs/plants/engine.md)."""
    sched = model.outer.get("schedules")
    if sched is None:
        return np.full(np.shape(corrected_speed), float(minimum))
    return sched.required_margin(compressor, corrected_speed, minimum, allowance)


def _ground_idle_speed(model) -> float:
    """The ground-idle HP speed [rad/s] the ECU holds (the idle governor's minimum, else
    the engine's ``hp_speed_idle``)."""
    limits = model.outer.get("limits", {})
    return float(limits.get("hp_speed_minimum", model.engine.params.hp_speed_idle))


def _assess(model, manoeuvre, day, r, start, final, idle_op, end_t, lim, duration):
    """The metrics and checks of one run (see :class:`TransientLimits`)."""
    t = r["time"]
    label = f"{manoeuvre} {day.name}"
    rated_pt, hp_design = model.rated_pt_speed, model.design_hp_speed
    m = {"lpc_surge_margin_min": float(np.min(r["engine_lpc_surge_margin"])),
         "hpc_surge_margin_min": float(np.min(r["engine_hpc_surge_margin"])),
         "tit_peak_K": float(np.max(r["engine_tit"])),
         "hp_speed_peak_pct": float(np.max(r["engine_hp_speed"]) / hp_design * 100),
         "pt_speed_peak_pct": float(np.max(r["engine_pt_speed"]) / rated_pt * 100),
         "flameout_max": float(np.max(r["engine_flameout"])),
         "fcu_current_peak_A": float(np.max(r["fcu_current"])),
         "limiter_selected_pct": float(np.mean(np.rint(r["selected"]) != 0) * 100)}
    exit_ = r.get("domain_exit")
    checks = [check_ge(f"{label}: stays in the physical domain (time of exit)",
                       exit_["time"] if exit_ else duration, duration, "s",
                       exit_["message"][:300] if exit_ else "")]
    m["domain_exit_s"] = exit_["time"] if exit_ else None
    for comp, minimum in (("lpc", lim.lpc_surge_margin), ("hpc", lim.hpc_surge_margin)):
        req = required_surge_margin(model, comp, r["engine_hp_speed_corrected"], minimum,
                                    lim.surge_allowance)
        excess = r[f"engine_{comp}_surge_margin"] - req
        k = int(np.argmin(excess))
        m[f"{comp}_surge_margin_excess_min"] = float(excess[k])
        checks.append(check_ge(
            f"{label}: {comp.upper()} surge margin above its requirement (smallest excess)",
            float(excess[k]), 0.0, "-",
            f"at {t[k]:.2f} s: margin {r[f'engine_{comp}_surge_margin'][k] * 100:.2f} %, "
            f"required {req[k] * 100:.2f} % ({minimum * 100:g} %, or the steady line's "
            f"margin less {lim.surge_allowance * 100:g} point where it lacks that)"))
    checks += [
               check_le(f"{label}: TIT peak", m["tit_peak_K"], lim.tit, "K"),
               check_le(f"{label}: HP speed peak", m["hp_speed_peak_pct"],
                        round(lim.hp_speed_fraction * 100, 9), "% design")]
    after = t >= STEP_TIME
    if manoeuvre == "accel":
        p_final = float(final.output("shaft_power"))
        hit = np.flatnonzero(after & (r["engine_shaft_power"] >= 0.95 * p_final))
        m["time_to_95pct_power_s"] = float(t[hit[0]] - STEP_TIME) if hit.size else math.inf
        checks.append(check_le(f"{label}: time to 95 % power", m["time_to_95pct_power_s"],
                               lim.accel_time, "s", f"final power {p_final / 1e3:.1f} kW"))
    if manoeuvre in ("accel", "decel", "dump", "accept"):
        checks.append(check_le(f"{label}: no flameout (largest flameout output)",
                               m["flameout_max"], lim.flameout, "-"))
    if manoeuvre in ("decel", "dump"):
        m["pt_speed_min_rpm"] = float(np.min(r["engine_pt_speed"]) / RPM)
        ground_idle = _ground_idle_speed(model)
        m["hp_speed_min_pct_idle"] = float(np.min(r["engine_hp_speed"]) / ground_idle * 100)
        checks.append(check_ge(f"{label}: no reverse rotation (PT speed minimum)",
                               m["pt_speed_min_rpm"], 0.0, "rpm"))
        checks.append(check_ge(f"{label}: LP and HP speeds never negative",
                               float(min(np.min(r["engine_lp_speed"]),
                                         np.min(r["engine_hp_speed"])) / RPM), 0.0, "rpm"))
    if manoeuvre == "decel":
        checks.append(check_ge(f"{label}: HP speed above its ground idle (minimum, % of "
                               f"the ground-idle HP speed)", m["hp_speed_min_pct_idle"],
                               round((1 - lim.idle_undershoot) * 100, 9), "%",
                               f"ground idle {ground_idle / RPM:.0f} rpm (the idle governor's "
                               f"minimum); the throttle's idle settles at "
                               f"{float(idle_op.state('hp_speed')) / RPM:.0f} rpm"))
    if manoeuvre == "dump":
        checks.append(check_le(f"{label}: PT overspeed peak", m["pt_speed_peak_pct"],
                               round(lim.pt_overspeed_fraction * 100, 9), "% rated"))
    if manoeuvre == "accept":
        dev = (r["engine_pt_speed"] / end_t.pt_speed_reference - 1) * 100
        m["droop_pct"] = float(-np.min(dev[after])) if after.any() else math.nan
        out_band = np.flatnonzero(after & (np.abs(dev) > lim.band_pct))
        if out_band.size == 0:
            rec = 0.0
        elif out_band[-1] == t.size - 1 or exit_:
            rec = math.inf
        else:
            rec = float(t[out_band[-1] + 1] - STEP_TIME)
        m["recovery_time_s"] = rec
        checks.append(check_le(f"{label}: PT speed droop", m["droop_pct"], lim.droop_pct,
                               "%"))
        checks.append(check_le(f"{label}: recovery to +-{lim.band_pct:g} %",
                               rec, lim.recovery_time, "s"))
    return m, checks


_FIG_SIGNALS = (("PT speed [% rated]", "engine_pt_speed", None),
                ("HP speed [% design]", "engine_hp_speed", None),
                ("shaft power [kW]", "engine_shaft_power", 1e-3),
                ("TIT [K]", "engine_tit", 1.0),
                ("fuel flow [kg/h]", "engine_fuel_flow", 3600.0),
                ("surge margin [%]", None, None),
                ("currents [A]", None, None))


def _figure(model, results: list[dict], title: str, signals=_FIG_SIGNALS):
    """Stacked panels of ``signals`` (entries of :data:`_FIG_SIGNALS`) of the runs, one
    line a day."""
    rated_pt, hp_design = model.rated_pt_speed, model.design_hp_speed

    def draw(fig):
        axes = []
        for k, (ylabel, name, sc) in enumerate(signals):
            ax = fig.add_subplot(len(signals), 1, k + 1,
                                 sharex=axes[0] if axes else None)
            for j, res in enumerate(results):
                r = res["run"]
                if r is None:
                    continue
                t, style = r["time"], f"C{j}-"
                if name == "engine_pt_speed":
                    ax.plot(t, r[name] / rated_pt * 100, style, label=res["day"])
                elif name == "engine_hp_speed":
                    ax.plot(t, r[name] / hp_design * 100, style, label=res["day"])
                elif name is not None:
                    ax.plot(t, r[name] * sc, style, label=res["day"])
                elif ylabel.startswith("surge"):
                    ax.plot(t, r["engine_lpc_surge_margin"] * 100, style,
                            label=f"{res['day']} LPC")
                    ax.plot(t, r["engine_hpc_surge_margin"] * 100, f"C{j}--",
                            label=f"{res['day']} HPC")
                else:
                    for loop, ls in zip(LOOPS, ("-", "--", ":")):
                        ax.plot(t, r[f"{loop}_current"], f"C{j}{ls}",
                                label=f"{res['day']} {loop}" if j == 0 else None)
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
            axes.append(ax)
        for k, ax in enumerate(axes):   # every panel with several curves names them
            if k == 0 or len(ax.get_legend_handles_labels()[0]) > 1:
                ax.legend(fontsize="small", loc="best")
        axes[0].set_title(title)
        axes[-1].set_xlabel("time [s]")
    return draw


_ROW_KEYS = (("time to 95 % power [s]", "time_to_95pct_power_s"),
             ("min LPC SM [%]", "lpc_surge_margin_min"),
             ("min HPC SM [%]", "hpc_surge_margin_min"),
             ("TIT peak [K]", "tit_peak_K"),
             ("HP peak [%]", "hp_speed_peak_pct"),
             ("PT peak [%]", "pt_speed_peak_pct"),
             ("HP min [% idle]", "hp_speed_min_pct_idle"),
             ("PT min [rpm]", "pt_speed_min_rpm"),
             ("droop [%]", "droop_pct"),
             ("recovery [s]", "recovery_time_s"),
             ("flameout max", "flameout_max"),
             ("limiter selected [%]", "limiter_selected_pct"),
             ("domain exit [s]", "domain_exit_s"))


def transient_rows(results: list[dict]) -> list[dict]:
    """One table row per result: the metrics (surge margins in %), passed/total checks."""
    rows = []
    for res in results:
        row = {"manoeuvre": res["manoeuvre"], "day": res["day"]}
        for head, key in _ROW_KEYS:
            v = res["metrics"].get(key)
            if v is not None and key.endswith("surge_margin_min"):
                v = 100 * v
            row[head] = v
        n_pass = sum(c.passed for c in res["checks"])
        row["checks passed"] = f"{n_pass}/{len(res['checks'])}"
        row["failed"] = "; ".join(c.name.split(": ", 1)[-1] for c in res["checks"]
                                  if not c.passed)
        rows.append(row)
    return rows


def manoeuvre_section(model: CoupledEngineEcu, manoeuvre: str, days, *,
                      duration: float | None = None, method: str = STUDY_METHOD,
                      limits: TransientLimits | None = None) -> Section:
    """One manoeuvre at each of ``days``: checks, the metrics table, one figure of the
    runs, the curves."""
    limits = limits or TransientLimits()
    title = MANOEUVRES[manoeuvre][0]
    results = [run_manoeuvre(model, manoeuvre, d, duration=duration, limits=limits,
                             method=method)
               for d in days]
    start_t, end_t = manoeuvre_plan(model, manoeuvre)
    rated_demands = ", ".join(f"{r['day']}: {model.maximum(DAYS[r['day']]).load_demand:.3g}"
                              for r in results)
    text = (f"{title[0].upper() + title[1:]} on the coupled turboshaft (engine + FCU + IGV "
            f"and PTS EHSAs, 57 states) under the sampled ECU: FCU, IGV and PTS position "
            f"laws from the shipped gain schedules, the governor/limiter selection every "
            f"1 ms, LVDT filters, one-sample delay. From the closed loop's trimmed steady "
            f"state at PT speed reference {start_t.pt_speed_reference / RPM:.0f} rpm and "
            f"drivetrain demand {start_t.load_demand:.3g}, both stepped at t = "
            f"{STEP_TIME:g} s to {end_t.pt_speed_reference / RPM:.0f} rpm and "
            f"{end_t.load_demand:.3g} (ISA; the maximum is flat-rated on a day that cannot "
            f"give the rated power at the rating TIT: demand "
            f"{rated_demands}). "
            f"Days: {', '.join(DAYS[r['day']].label() for r in results)}. Definitions and "
            f"limits: docs/validation.md.")
    sec = Section(f"transient_{manoeuvre}", f"Transient: {title}", text)
    for res in results:
        sec.checks.extend(res["checks"])
    rows = transient_rows(results)
    cols = ["manoeuvre", "day"] + [h for h, k in _ROW_KEYS
                                   if any(r.get(h) is not None for r in rows)] + [
        "checks passed", "failed"]
    sec.tables.append(Table(f"{title}: results", cols, [{c: r.get(c) for c in cols}
                                                        for r in rows]))
    for res in results:
        r = res["run"]
        if r is None:
            continue
        names = ("engine_pt_speed", "engine_hp_speed", "engine_lp_speed",
                 "engine_shaft_power", "engine_tit", "engine_fuel_flow", "fuel_demand",
                 "engine_lpc_surge_margin", "engine_hpc_surge_margin", "engine_flameout",
                 "engine_igv_angle", "engine_pts_angle", "fcu_current", "igv_current",
                 "pts_current", "selected")
        stride = 10  # 10 ms in the CSV
        sec.curves.append(Curve(f"transient_{manoeuvre}_{res['day']}", "time_s",
                                r["time"][::stride],
                                {n: r[n][::stride] for n in names if n in r}))
    sec.figures.append(FigureSpec(f"transient_{manoeuvre}_engine",
                                  f"{title}: PT and HP speed, power, TIT",
                                  _figure(model, results, f"{title} (coupled plant, "
                                          f"sampled ECU)", _FIG_SIGNALS[:4])))
    sec.figures.append(FigureSpec(f"transient_{manoeuvre}_control",
                                  f"{title}: fuel flow, surge margins, the ECU's currents",
                                  _figure(model, results, f"{title}: control",
                                          _FIG_SIGNALS[4:])))
    sec.full_figure = _figure(model, results, f"{title} (coupled plant, sampled ECU)")
    sec.result = results
    return sec


def transient_sections(quick: bool = False, progress=None) -> list[Section]:
    """The report's transient sections: every manoeuvre at every day (quick: the load
    acceptance at ISA only), each guarded."""
    out = []
    holder = {}

    def model():
        if "m" not in holder:
            holder["m"] = coupled_engine_ecu()
        return holder["m"]

    if quick:
        plan = [("accept", [DAYS["isa"]], None)]
    else:
        plan = [(k, list(DAYS.values()), None) for k in MANOEUVRES]
    for key, days, duration in plan:
        title = MANOEUVRES[key][0]
        out.extend(guarded(f"transient_{key}", f"transient {title}",
                           lambda key=key, days=days, duration=duration:
                           manoeuvre_section(model(), key, days, duration=duration)))
        if progress:
            progress(f"transient {title}")
    return out
