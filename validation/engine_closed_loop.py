"""Engine studies in closed loop: load acceptance with limiters, effect of fuel and air flow.

The closed-loop engine (:func:`closed_loop_engine`) is a connection
(:func:`plants.compose.connect`) of four plants into one :class:`plants.model.Plant`
whose parameters are the engine's (symbolic, as in the engine's graph) and whose
controller and actuator numbers are constants:

- the nonlinear engine plant (21 states, ``plants.load("engine")``: its ``f`` and ``h``
  with the inputs substituted);
- the FCU loop as the governor sees it, :func:`design.fuel_actuator` (a first-order lag
  at the FCU loop's bandwidth, the same model the governor was tuned on);
- the IGV and PTS position loops, each a first-order lag at the EHSA loop spec's
  bandwidth (``design.default_spec("igv").bandwidth``), commanded by the vane schedules
  of :func:`design.default_vane_schedules` against corrected gas-generator speed (or by
  the nominal angles when ``schedules=False``) plus a trim input;
- the governor, the TIT / HP-speed / PT-speed limiters and the acceleration /
  deceleration schedules of :func:`design.engine_outer_loop`, behind their sensors:
  :meth:`design.LimiterSelection.function` (PI laws, min/max selection, tracking; its
  sensor and compensator lags are states of the loop).

Its steady states are trimmed on it; the studies run it as the ECU does
(:func:`simulate_sampled_engine`: the discrete :class:`design.ecu_law.LimiterSelectionLaw`
every ECU sample, the engine, FCU lag and vane loops integrated between: one compiled
RODAS3 step per sample, CVODES the reference: :data:`SAMPLED_METHOD`). The
studies
(:func:`load_acceptance`, :func:`limiter_engagement`, :func:`protection_transients`,
:func:`fuel_flow_effect`,
:func:`air_flow_effect`) return :class:`validation.results.Section` objects;
:func:`engine_sections` collects them for the report. See ``docs/validation.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

import plants
from design import default_spec, default_vane_schedules, engine_outer_loop, fuel_actuator
from design.engine_schedules import corrected_speed
from design.errors import DesignError
from design.protection import SURGE_ALLOWANCE
from design.selection import SELECTED_LABELS, STANDARD_LOOPS
from linearize import trim
from plants.compose import connect
from plants.model import ModelBuilder, Plant, Signal
from plants.parameters import NoParameters

from .closed_loop import run_samples
from .results import (
    Curve,
    FigureSpec,
    Section,
    Table,
    check_between,
    check_ge,
    check_le,
    check_true,
    guarded,
)

__all__ = ["ClosedLoopEngine", "closed_loop_engine", "simulate_sampled_engine",
           "sampled_engine_loop", "engine_design", "load_acceptance",
           "limiter_engagement", "protection_transients", "fuel_flow_effect",
           "air_flow_effect", "engine_sections",
           "response_time", "EXPECTED_SIGNS", "RATED_POWER"]

RPM = math.pi / 30.0
#: rated output shaft power [W] (seed: 1118.5 kW at 3000 rpm output)
RATED_POWER = 1118.5e3
#: the calibrated design-point TIT [K] (docs/plants/engine.md)
DESIGN_TIT = 1463.15

_LOOP_LABELS = SELECTED_LABELS

_CACHE: dict = {}


def engine_design():
    """The shipped engine plant and its outer loop (:func:`design.engine_outer_loop` at
    rated power), computed once per process (tuning takes a few seconds)."""
    if "design" not in _CACHE:
        engine = plants.load("engine")
        _CACHE["design"] = (engine, engine_outer_loop(plant=engine))
    return _CACHE["design"]


@dataclass
class ClosedLoopEngine:
    """The closed-loop plant and what it was built from.

    Attributes
    ----------
    plant : plants.model.Plant
        Inputs ``pt_speed_reference`` [rad/s], ``load_torque`` [N m],
        ``ambient_pressure`` [Pa], ``ambient_temperature`` [K], ``igv_angle_trim``,
        ``pts_angle_trim`` [rad] (added to the scheduled angles), ``tit_limit`` [K],
        ``hp_speed_limit`` and ``pt_speed_limit`` [rad/s] (the controller's limits),
        ``load_demand`` (the vehicle drivetrain's). Outputs: the engine's, then
        ``fuel_demand``, ``selected`` (0 governor, 1 TIT limiter, 2 HP-speed limiter,
        3 PT-speed limiter, 4 acceleration schedule, 5 deceleration schedule),
        ``igv_command``, ``pts_command``, ``corrected_hp_speed``.
    engine : plants.model.Plant
    outer : dict
        The result of :func:`design.engine_outer_loop`.
    schedules : dict or None
        The vane schedules used (None: vanes at their nominal angles).
    fuel_bandwidth, vane_bandwidth : float
        Bandwidths of the FCU lag and of the vane position-loop lags [rad/s].

    ``plant.with_params(...)`` rebuilds the loop on an engine with other parameters,
    with the same (not re-tuned) controller; the controller's limits are inputs.
    """

    plant: Plant
    engine: Plant
    outer: dict
    schedules: dict | None
    fuel_bandwidth: float
    vane_bandwidth: float

    @property
    def rated_pt_speed(self) -> float:
        return float(self.engine.nominal_state()[self.engine.state_index("pt_speed")])

    def load_torque_for(self, power_fraction: float) -> float:
        """Load torque [N m] absorbing ``power_fraction`` of the rated power at the rated
        PT speed (the speed-proportional load term included)."""
        w_out = self.rated_pt_speed / float(self.engine.params.gear_ratio)
        c = float(self.engine.params.load_speed_coefficient)
        return power_fraction * RATED_POWER / w_out - c * w_out

    def steady(self, load_torque: float, step: float = 0.1, **inputs):
        """Trimmed closed-loop steady state at ``load_torque`` (all states steady, the
        other inputs nominal or as given).

        Continuation from the design point in load steps of at most ``step`` of the
        rated torque, each trim (Newton on the whole closed loop) starting from the
        previous point. The first guess: the engine's design state, the FCU lag at the
        design fuel flow, the vanes at their commands there, every integrator at the
        value that makes its demand equal that fuel flow.
        """
        eng, cl = self.engine, self.plant
        u_cl = cl.input_vector({"load_torque": load_torque, **inputs})
        wf = float(eng.nominal_inputs()[eng.input_index("fuel_flow")])
        sel = self.outer["selection"]
        y_nom = eng.output(eng.nominal_state())
        x = np.concatenate([eng.nominal_state(), [wf], eng.nominal_inputs()[
            [eng.input_index("igv_angle"), eng.input_index("pts_angle")]],
            sel.initial_state(wf, {s: y_nom[eng.output_index(s)] for s in sel.sensors})])
        u_start = cl.input_vector({k: v for k, v in inputs.items()
                                   if k in ("igv_angle_trim", "pts_angle_trim")})
        y = cl.output(x, u_start)
        x[eng.nstates + 1] = y[cl.output_index("igv_command")]
        x[eng.nstates + 2] = y[cl.output_index("pts_command")]
        rated = self.load_torque_for(1.0)
        k_load = cl.input_index("load_torque")
        l0 = float(u_start[k_load])
        n = max(1, int(math.ceil(abs(load_torque - l0) / (step * rated) - 1e-9)))
        op = None
        for k in range(1, n + 1):
            u_k = u_cl.copy()
            u_k[k_load] = l0 + (load_torque - l0) * k / n
            fix = dict(zip(cl.input_names, (float(v) for v in u_k)))
            op = trim(cl, fix=fix, initial=(x, u_k) if op is None else (op.states, u_k))
        if op is None or n == 0:
            op = trim(cl, fix=dict(zip(cl.input_names, map(float, u_cl))), initial=(x, u_cl))
        return op

    def steady_at(self, inputs: dict, steps: int = 12, start=None):
        """Trimmed closed-loop steady state at the given inputs (the others nominal), by
        continuation from ``start`` (default the rated steady state, constant-torque
        load): every given input moved linearly in ``steps`` steps, each trim starting
        from the previous point."""
        cl = self.plant
        op = start if start is not None else self.steady(self.load_torque_for(1.0))
        u0 = np.asarray(op.inputs, dtype=float)
        u1 = u0.copy()
        for k, v in inputs.items():
            u1[cl.input_index(k)] = float(v)
        for j in range(1, steps + 1):
            u = u0 + (u1 - u0) * j / steps
            op = trim(cl, fix=dict(zip(cl.input_names, map(float, u))),
                      initial=(op.states, u))
        return op

    def idle_inputs(self) -> dict:
        """The closed loop's inputs at ground idle with the vehicle load: the PT speed
        reference at the engine's ``pt_speed_idle``, ``load_torque`` 0 and the drivetrain
        demand ``load_demand`` that absorbs the ground-idle load
        (:func:`linearize.ground_idle`, docs/plants/engine.md) at the idle PT speed, as
        the coupled transients' idle (``validation.engine_transients``); with the vanes
        on their schedules the gas generator then settles above its ground-idle speed
        (the opened PTS: 72 % corrected at ISA)."""
        from linearize import ground_idle
        eng = self.engine
        gi = ground_idle(eng)
        pt = float(eng.params.pt_speed_idle)
        return {"pt_speed_reference": pt, "load_torque": 0.0,
                "load_demand": float(gi.input("load_torque")) / self.drivetrain_torque(pt)}

    def drivetrain_torque(self, pt_speed: float) -> float:
        """Torque the vehicle drivetrain absorbs at full demand (``load_demand`` 1) at PT
        speed ``pt_speed`` [rad/s] (the engine's characteristic ``a + b w + c w^2`` at the
        output speed)."""
        from plants.engine.load import drivetrain_torque
        prm = self.engine.params
        w = pt_speed / float(prm.gear_ratio)
        return float(drivetrain_torque(w, float(prm.drivetrain_torque_constant),
                                       float(prm.drivetrain_torque_linear),
                                       float(prm.drivetrain_torque_quadratic)))


def closed_loop_engine(engine: Plant | None = None, outer: dict | None = None, *,
                       schedules: bool = True, fuel_bandwidth: float | None = None,
                       vane_bandwidth: float | None = None) -> ClosedLoopEngine:
    """Build the closed-loop engine as one :class:`~plants.model.Plant`.

    Parameters
    ----------
    engine, outer : optional
        The engine plant and its :func:`design.engine_outer_loop` result (default: the
        shipped engine, tuned once, :func:`engine_design`).
    schedules : bool
        Vanes on :func:`design.default_vane_schedules` (assumed numbers) against
        corrected HP speed; False: vanes at their nominal angles (plus the trims).
    fuel_bandwidth : float, optional
        FCU loop bandwidth [rad/s]; default that of :func:`design.fuel_actuator`.
    vane_bandwidth : float, optional
        IGV/PTS position loop bandwidth [rad/s]; default the EHSA loop spec's.
    """
    if engine is None or outer is None:
        engine, outer = engine_design()
    sel = outer["selection"]
    act = fuel_actuator() if fuel_bandwidth is None else fuel_actuator(fuel_bandwidth)
    fuel_bw = float(-act.A[0, 0])
    vane_bw = float(default_spec("igv").bandwidth if vane_bandwidth is None
                    else vane_bandwidth)
    u_nom = engine.nominal_inputs()
    x_nom = engine.nominal_state()
    y_nom = engine.output(x_nom)

    def isig(name, unit, desc, nominal, scale, display=None, low=None, high=None):
        return Signal(name, unit, desc, display or unit, float(scale), float(nominal), low,
                      high)

    # external inputs of the closed loop
    ins = [isig("pt_speed_reference", "rad/s", "PT speed reference", x_nom[
               engine.state_index("pt_speed")], 2000.0, "rpm"),
           engine.signal("load_torque"), engine.signal("ambient_pressure"),
           engine.signal("ambient_temperature"),
           isig("igv_angle_trim", "rad", "IGV angle added to the scheduled angle", 0.0, 0.1,
                "deg"),
           isig("pts_angle_trim", "rad", "PTS angle added to the scheduled angle", 0.0, 0.1,
                "deg"),
           isig("tit_limit", "K", "TIT limiter's limit", outer["limits"]["tit_limiter"],
                1000.0),
           isig("hp_speed_limit", "rad/s", "HP-speed limiter's limit",
                outer["limits"]["hp_speed_limiter"], 4000.0, "rpm")]
    if "pt_speed_limiter_limit" in sel.input_names:
        ins.append(isig("pt_speed_limit", "rad/s", "PT-speed limiter's limit",
                        outer["limits"]["pt_speed_limiter"], 2000.0, "rpm"))
    if "hp_speed_minimum_limit" in sel.input_names:
        ins.append(isig("hp_speed_minimum", "rad/s", "ground-idle governor's minimum HP "
                        "speed", outer["limits"]["hp_speed_minimum"], 4000.0, "rpm"))
    # the engine's other load inputs pass through (the drivetrain demand: load steps, dumps)
    ins += [engine.signal(n) for n in ("load_demand",) if n in engine.input_names]
    if float(act.D[0, 0]) != 0.0:
        raise DesignError("closed-loop engine: the fuel actuator must be strictly proper")
    missing = [n for n in sel.input_names if n not in _GOVERNOR_SOURCES]
    if missing:
        raise DesignError(f"closed-loop engine: selection input {missing[0]!r} is not "
                          f"connected")
    vs = None
    if schedules:
        vs = default_vane_schedules(float(corrected_speed(
            y_nom[engine.output_index("hp_speed")], y_nom[engine.output_index("T1")])))
    base = {k: float(u_nom[engine.input_index(f"{k}_angle")]) for k in ("igv", "pts")}
    parts = {"engine": engine, "fcu": fuel_lag_plant(act),
             "vanes": _vane_loops(vs, base, vane_bw),
             "governor": _selection_plant(sel)}
    connections = {"engine.fuel_flow": "fcu.fuel_flow", "fcu.fuel_demand": "governor.fuel_demand",
                   "engine.igv_angle": "vanes.igv_angle", "engine.pts_angle": "vanes.pts_angle",
                   "vanes.hp_speed": "engine.hp_speed", "vanes.T1": "engine.T1"}
    connections.update({f"governor.{n}": f"engine.{src}"
                        for n, src in _GOVERNOR_SOURCES.items()
                        if src and n in sel.input_names})
    inputs = {"pt_speed_reference": "governor.pt_speed_reference",
              "load_torque": "engine.load_torque", "ambient_pressure": "engine.ambient_pressure",
              "ambient_temperature": "engine.ambient_temperature",
              "igv_angle_trim": "vanes.igv_angle_trim", "pts_angle_trim": "vanes.pts_angle_trim",
              "tit_limit": "governor.tit_limiter_limit",
              "hp_speed_limit": "governor.hp_speed_limiter_limit"}
    if "pt_speed_limiter_limit" in sel.input_names:
        inputs["pt_speed_limit"] = "governor.pt_speed_limiter_limit"
    if "hp_speed_minimum_limit" in sel.input_names:
        inputs["hp_speed_minimum"] = "governor.hp_speed_minimum_limit"
    inputs.update({n: f"engine.{n}" for n in ("load_demand",) if n in engine.input_names})
    outputs = {n: f"engine.{n}" for n in engine.output_names}
    outputs.update({"fuel_demand": "governor.fuel_demand", "selected": "governor.selected",
                    "igv_command": "vanes.igv_command", "pts_command": "vanes.pts_command",
                    "corrected_hp_speed": "vanes.corrected_hp_speed"})
    loop = connect(parts, connections, inputs=inputs, outputs=outputs,
                   prefixes={k: "" for k in parts}, name="engine_closed_loop")
    x, u, f, h = loop.x, loop.u, loop.f, loop.h
    # the controller parts have no parameters: the loop's are the engine's, in its order
    p = loop.p
    if p.numel() != engine.p.numel():
        raise AssertionError("closed-loop engine: a controller part has parameters")

    wf0 = float(u_nom[engine.input_index("fuel_flow")])
    states = list(engine.states) + [
        isig("fcu_loop_lag", "kg/s", "FCU loop lag state (fuel_actuator)", wf0 / float(
            act.C[0, 0]), 0.05, "kg/h", 0.0),
        isig("igv_angle", "rad", "IGV angle (position loop lag)",
             u_nom[engine.input_index("igv_angle")], 0.1, "deg"),
        isig("pts_angle", "rad", "PTS angle (position loop lag)",
             u_nom[engine.input_index("pts_angle")], 0.1, "deg")] + [
        isig(n, "kg/s", f"{n} (LimiterSelection)", 0.0, 0.05) for n in sel.state_names
        if n.endswith("_integral")] + [
        isig(f"{s}_sensor", engine.signal(s).unit, f"{s} as the limiters' sensor sees it",
             y_nom[engine.output_index(s)], engine.signal(s).scale)
        for s in sel.sensors] + [
        isig(f"{s}_compensator", engine.signal(s).unit, f"{s} sensor compensation lag",
             y_nom[engine.output_index(s)], engine.signal(s).scale)
        for s in sel.compensation]
    outputs = list(engine.outputs) + [
        isig("fuel_demand", "kg/s", "selected fuel demand", 0.0, 0.05, "kg/h"),
        isig("selected", "", "selected: " + ", ".join(
            f"{k} {v}" for k, v in enumerate(SELECTED_LABELS)), 0.0, 1.0),
        isig("igv_command", "rad", "IGV angle command (schedule + trim)", 0.0, 0.1, "deg"),
        isig("pts_command", "rad", "PTS angle command (schedule + trim)", 0.0, 0.1, "deg"),
        isig("corrected_hp_speed", "rad/s", "N_HP / sqrt(T_1 / 288.15 K)", 0.0, 4000.0,
             "rpm")]
    if [sg.name for sg in states] != loop.state_names or \
            [sg.name for sg in ins] != loop.input_names or \
            [sg.name for sg in outputs] != loop.output_names:
        raise AssertionError("closed-loop engine: the connection's signals moved")
    plant = Plant(name="engine_closed_loop",
                  description="engine + FCU lag + vane loops + governor/limiters",
                  params=engine.params, states=tuple(states), inputs=tuple(ins),
                  outputs=tuple(outputs), x=x, u=u, p=p, f=f, h=h, hold={},
                  domain=engine.domain,  # the engine's states and outputs, same names
                  rebuild=lambda prm: closed_loop_engine(
                      engine.with_params(prm), outer, schedules=schedules,
                      fuel_bandwidth=fuel_bw, vane_bandwidth=vane_bw).plant)
    plant.parts = loop.parts  # what it was connected from
    return ClosedLoopEngine(plant, engine, outer, vs, fuel_bw, vane_bw)



# ------------------------------------------------------------------ the loop's parts
#: where each input of the limiter selection comes from (engine outputs; the reference
#: and the limits are external inputs of the loop)
_GOVERNOR_SOURCES = {"pt_speed_reference": None, "pt_speed": "pt_speed", "tit": "tit",
                     "hp_speed": "hp_speed", "p3": "p3", "T1": "T1",
                     "tit_limiter_limit": None, "hp_speed_limiter_limit": None,
                     "pt_speed_limiter_limit": None, "hp_speed_minimum_limit": None}
#: the closed loop's input feeding each limit input of the selection
_LIMIT_INPUTS = {"tit_limiter_limit": "tit_limit", "hp_speed_limiter_limit": "hp_speed_limit",
                 "pt_speed_limiter_limit": "pt_speed_limit",
                 "hp_speed_minimum_limit": "hp_speed_minimum"}


def _index_of(cl, label: str) -> int:
    """The ``selected`` value of a loop or schedule of ``cl``'s selection by its label
    (:data:`design.selection.SELECTED_LABELS`): loops in the selection's order, then the
    acceleration and deceleration schedules."""
    names = list(cl.outer["selection"].names)
    by_name = dict(zip(STANDARD_LOOPS, SELECTED_LABELS))
    labels = [by_name.get(n, n) for n in names] + list(SELECTED_LABELS[len(STANDARD_LOOPS):])
    return labels.index(label)


def fuel_lag_plant(act) -> Plant:
    """The FCU loop as the governor sees it: ``dx/dt = a x + b w_d``, ``w_f = c x``
    (:func:`design.fuel_actuator`, first order, strictly proper); input ``fuel_demand``,
    output ``fuel_flow``."""
    b = ModelBuilder("fcu_loop", NoParameters(), "FCU loop lag (design.fuel_actuator)")
    demand = b.input("fuel_demand", "kg/s", "fuel demand", nominal=0.0, scale=0.05)
    xa = b.state("fcu_loop_lag", "kg/s", "FCU loop lag state", scale=0.05)
    b.set_rhs("fcu_loop_lag", float(act.A[0, 0]) * xa + float(act.B[0, 0]) * demand)
    b.output("fuel_flow", "kg/s", "delivered fuel flow", float(act.C[0, 0]) * xa,
             scale=0.05)
    return b.build()


def _vane_loops(schedules, base: dict, bandwidth: float) -> Plant:
    """The IGV and PTS position loops: first-order lags at ``bandwidth`` [rad/s] towards
    the schedule's angle at corrected HP speed ``N / sqrt(T_1 / 288.15 K)`` (or the nominal
    angle ``base`` without schedules) plus a trim input."""
    b = ModelBuilder("vane_loops", NoParameters(), "IGV/PTS position loop lags")
    speed = b.input("hp_speed", "rad/s", "HP spool speed", nominal=0.0, scale=4000.0)
    t1 = b.input("T1", "K", "compressor inlet temperature", nominal=288.15, scale=300.0)
    trims = {k: b.input(f"{k}_angle_trim", "rad", f"{k.upper()} angle trim", nominal=0.0,
                        scale=0.1) for k in ("igv", "pts")}
    corrected = corrected_speed(speed, t1)
    for k in ("igv", "pts"):
        angle = b.state(f"{k}_angle", "rad", f"{k.upper()} angle", scale=0.1)
        cmd = (schedules[k].casadi(corrected) if schedules else base[k]) + trims[k]
        b.set_rhs(f"{k}_angle", bandwidth * (cmd - angle))
        b.output(f"{k}_angle", "rad", f"{k.upper()} angle", angle, scale=0.1)
        b.output(f"{k}_command", "rad", f"{k.upper()} angle command", cmd, scale=0.1)
    b.output("corrected_hp_speed", "rad/s", "corrected HP speed", corrected, scale=4000.0)
    return b.build()


def _selection_plant(sel) -> Plant:
    """The governor and limiters (:class:`design.LimiterSelection`'s own graph) as a
    plant: inputs its ``input_names``, states its integrals and sensors, outputs demand
    and index."""
    b = ModelBuilder("limiter_selection", NoParameters(), "governor + limiters")
    u = ca.vertcat(*[b.input(n, "1", n, nominal=0.0, scale=1.0) for n in sel.input_names])
    q = ca.vertcat(*[b.state(n, "kg/s", n, scale=0.05) if n.endswith("_integral") else
                     b.state(n, "1", n, scale=1.0) for n in sel.state_names])
    dq, y = sel.function()(q, u)
    for k, n in enumerate(sel.state_names):
        b.set_rhs(n, dq[k])
    b.output("fuel_demand", "kg/s", "selected fuel demand", y[0], scale=0.05)
    b.output("selected", "1", "selected loop index", y[1])
    return b.build()


# ------------------------------------------------------------------ the sampled loop
def sampled_engine_loop(cl: ClosedLoopEngine) -> dict:
    """What :func:`simulate_sampled_engine` runs, built once per closed loop: the
    continuous part (engine + FCU lag + vane loops connected, the fuel demand an input
    held by the ECU's ZOH), the discrete governor/limiter law
    (:class:`design.ecu_law.LimiterSelectionLaw` on the governor loop's ECU) and the
    ECU's computation delay."""
    cache = cl.__dict__.setdefault("_sampled", {})
    if cache:
        return cache
    from design.ecu_law import LimiterSelectionLaw

    parts = {k: v for k, v in cl.plant.parts.items() if k != "governor"}
    ecu = cl.outer["designs"]["governor"].loop.ecu
    law = LimiterSelectionLaw(cl.outer["selection"], ecu.sample_time,
                              method=ecu.discretization)
    held = connect(parts, {"engine.fuel_flow": "fcu.fuel_flow",
                           "engine.igv_angle": "vanes.igv_angle",
                           "engine.pts_angle": "vanes.pts_angle",
                           "vanes.hp_speed": "engine.hp_speed", "vanes.T1": "engine.T1"},
                   inputs={"fuel_demand": "fcu.fuel_demand",
                           "load_torque": "engine.load_torque",
                           "ambient_pressure": "engine.ambient_pressure",
                           "ambient_temperature": "engine.ambient_temperature",
                           "igv_angle_trim": "vanes.igv_angle_trim",
                           "pts_angle_trim": "vanes.pts_angle_trim"},
                   outputs={**{n: f"engine.{n}" for n in cl.engine.output_names},
                            "igv_command": "vanes.igv_command",
                            "pts_command": "vanes.pts_command",
                            "corrected_hp_speed": "vanes.corrected_hp_speed"},
                   prefixes={k: "" for k in parts}, name="engine_sampled_loop")
    cache.update(held=held, law=law, ecu=ecu, delay=ecu.discrete_delay())
    return cache


#: integration of the sampled loop's ECU intervals: the compiled fixed-step RODAS3 fast
#: path (:func:`plants.integration.rosenbrock_integrator`, the step compiled to C and
#: cached), or ``"cvodes"`` (error-controlled, the reference); the agreement is tested in
#: tests/test_engine_sampled_fast.py
SAMPLED_METHOD = "rodas3"
#: RODAS3 steps per ECU interval (1 ms) on the fast path
SAMPLED_RODAS3_STEPS = 1
#: ECU samples per mapaccum call of the sampled loop's run
SAMPLED_CHUNK = 1000


def _sampled_step(cl: ClosedLoopEngine, rtol: float, atol: float, method: str) -> dict:
    """One ECU sample of the sampled loop as one CasADi function (measure, law, delay,
    integrate over the interval), built once per closed loop, tolerances and method (on
    the fast path compiled to C and cached on disk), and the law's measurement."""
    from plants.compiled import compiled_graph
    from plants.integration import RODAS3_METHOD, interval_integrator, scaled_ode
    from plants.simulation import interval_integrator_of

    parts = sampled_engine_loop(cl)
    key = ("step", rtol, atol, method, SAMPLED_RODAS3_STEPS)
    if key in parts:
        return parts[key]
    held, law, delay = parts["held"], parts["law"], parts["delay"]
    dt = law.sample_time
    P = cl.plant
    nq = law.nstates
    # the continuous part between samples: scaled states, inputs held
    scale = held.state_scales()
    z = ca.SX.sym("z", held.nstates)  # the scaled states
    if method == RODAS3_METHOD:
        zr, ode = scaled_ode(held.x, ca.substitute(held.f, held.p,
                                                   ca.DM(held.parameter_vector)), scale)
        ode = ca.substitute(ode, zr, z)
        integ = interval_integrator("engine_sampled_interval", z, ode, p=held.u,
                                    interval=dt, method=method,
                                    steps=SAMPLED_RODAS3_STEPS)
    else:
        # on the compiled continuous part where a C compiler is present (cached on disk)
        integ = interval_integrator_of(held, dt, rtol=rtol, atol=atol, max_steps=100000)
    h_held = ca.substitute(held.h, ca.vertcat(held.x, held.p),
                           ca.vertcat(z * ca.DM(scale), ca.DM(held.parameter_vector)))
    # one sample: measure, law, delay, integrate
    nd = delay.nstates
    ad, bd, cd, dd = (np.asarray(m_, dtype=float) for m_ in (delay.A, delay.B, delay.C,
                                                             delay.D))
    q = ca.SX.sym("q", nq)
    queue = ca.SX.sym("queue", nd)
    w = ca.SX.sym("w", P.ninputs)  # cl.plant's inputs at this sample
    wv = {name: w[k] for k, name in enumerate(P.input_names)}
    u_held = ca.vertcat(*[ca.SX(0) if name == "fuel_demand" else wv[name]
                          for name in held.input_names])
    y = ca.substitute(h_held, held.u, u_held)  # the measured outputs do not see the demand
    meas = {"pt_speed_reference": wv["pt_speed_reference"],
            **{name: wv[_LIMIT_INPUTS[name]] for name in law.input_names
               if name in _LIMIT_INPUTS},
            **{name: y[held.output_index(name)] for name in law.input_names
               if name != "pt_speed_reference" and name not in _LIMIT_INPUTS}}
    q_next, demand, selected = law.function()(q, ca.vertcat(*[meas[k]
                                                              for k in law.input_names]))
    applied = (ca.mtimes(ca.DM(cd.reshape(1, nd)), queue) if nd else 0) \
        + float(dd.reshape(-1)[0]) * demand
    queue_next = (ca.mtimes(ca.DM(ad.reshape(nd, nd)), queue)
                  + ca.DM(bd.reshape(nd, 1)) * demand) if nd else queue
    u_now = ca.vertcat(*[applied if name == "fuel_demand" else wv[name]
                         for name in held.input_names])
    if method == RODAS3_METHOD:
        z_next = integ(x0=z, p=u_now)["xf"]
    else:
        z_next = integ(x0=z, p=ca.vertcat(u_now, ca.DM(held.parameter_vector)))["xf"]
    carry = ca.vertcat(z, q, queue)
    step = ca.Function("engine_ecu_step", [carry, w],
                       [ca.vertcat(z_next, q_next, queue_next),
                        ca.vertcat(demand, selected, applied)])
    if method == RODAS3_METHOD:
        step = compiled_graph(step)  # the run maps the compiled step (any length)
    measure = ca.Function("engine_ecu_measure", [z, w],
                          [ca.vertcat(*[meas[k_] for k_ in law.input_names])])
    parts[key] = {"step": step, "measure": measure, "runs": {}}
    return parts[key]


#: samples per call of the compiled output maps (the last call padded)
_OUTPUT_CHUNK = 1001


def _held_output_map(cl: ClosedLoopEngine, domain_only: bool):
    """``(rows, compiled map)`` of :func:`_held_outputs`'s fast path, built once per
    closed loop."""
    from plants.compiled import compiled_graph

    parts = sampled_engine_loop(cl)
    held = parts["held"]
    key = "domain_map" if domain_only else "output_map"
    if key not in parts:
        rows = sorted({held.output_index(b.name) for b in held.domain
                       if b.name not in held.state_names}) if domain_only \
            else list(range(held.noutputs))
        fn = ca.Function("engine_sampled_" + key, [held.x, held.u, held.p], [held.h[rows]])
        parts[key] = (rows, compiled_graph(fn.map(f"engine_sampled_{key}s", "serial",
                                                  _OUTPUT_CHUNK, [2], [])))
    return parts[key]


def _held_outputs(cl: ClosedLoopEngine, x: np.ndarray, u: np.ndarray, method: str,
                  domain_only: bool = False) -> np.ndarray:
    """The continuous part's outputs at the samples (columns of ``x``, ``u``): on the fast
    path one compiled map of :data:`_OUTPUT_CHUNK` columns, chunk by chunk (the outputs
    hold the surge lines' Newton steps: interpreted, they cost more than the run).
    ``domain_only``: only the outputs the physical domain bounds, the other rows NaN (what
    :func:`plants.simulation.check_domain` reads, a sixth of the graph)."""
    from plants.compiled import evaluate

    parts = sampled_engine_loop(cl)
    held = parts["held"]
    if method != "rodas3":  # the reference path: the graph as it is
        return np.asarray(held.h_function.map(x.shape[1])(x, u, held.parameter_vector))
    width = _OUTPUT_CHUNK
    rows, fmap = _held_output_map(cl, domain_only)
    m = x.shape[1]
    ys = np.full((held.noutputs, m), np.nan)
    for k0 in range(0, m, width):
        k1 = min(k0 + width, m)
        xa = np.repeat(x[:, k1 - 1:k1], width, axis=1)  # padded with a physical point
        ua = np.repeat(u[:, k1 - 1:k1], width, axis=1)
        xa[:, :k1 - k0], ua[:, :k1 - k0] = x[:, k0:k1], u[:, k0:k1]
        # on numpy arrays (a FunctionBuffer): no conversion to and from DM per chunk
        ys[rows, k0:k1] = evaluate(fmap, [xa, ua, held.parameter_vector])[0][0][
            :, :k1 - k0]
    return ys


def _sampled_run(built: dict, n: int):
    """The step of :func:`_sampled_step` mapped over ``n`` samples (built once per
    length: a few tenths of a second)."""
    if n not in built["runs"]:
        built["runs"][n] = built["step"].mapaccum("engine_ecu_run", n)
    return built["runs"][n]


def simulate_sampled_engine(cl: ClosedLoopEngine, t, x0, inputs=None, *, rtol: float = 1e-6,
                            atol: float = 1e-8, method: str | None = None) -> dict:
    """The closed-loop engine with its ECU: the discrete governor/limiter law every
    sample, the continuous engine, FCU lag and vane loops between samples.

    Every ECU sample ``k`` (period ``T`` of the governor loop's ECU): read the engine
    outputs the law takes (PT speed, TIT, HP speed, P3, T1: its ``input_names``), run
    :class:`design.ecu_law.LimiterSelectionLaw` (sensors first), queue the demand
    through the ECU delay, integrate the continuous part over ``T`` with the applied
    demand and the other inputs held (their values at the interval's midpoint).

    Parameters
    ----------
    cl : ClosedLoopEngine
    t : array
        Output grid [s] from 0, on the ECU's sample grid.
    x0 : operating point
        A trimmed state of ``cl.plant`` (:meth:`ClosedLoopEngine.steady`): its
        continuous states start the continuous part, its integrals the law (the
        continuous loop's steady state is the sampled loop's).
    inputs : mapping, optional
        ``cl.plant`` inputs: constants or callables of time.
    rtol, atol : float
        CVODES tolerances (``method="cvodes"``).
    method : str, optional
        ``"rodas3"`` (the fast path: fixed-step RODAS3, :data:`SAMPLED_RODAS3_STEPS`
        steps per ECU interval, compiled) or ``"cvodes"``; default
        :data:`SAMPLED_METHOD`.

    Returns
    -------
    dict
        ``{"time": t, output name of cl.plant: array}`` (``fuel_demand`` and
        ``selected`` the law's at each sample).
    """
    from plants.errors import SimulationError
    from plants.integration import INTERVAL_METHODS
    from plants.simulation import check_domain, input_trajectory

    method = SAMPLED_METHOD if method is None else method
    if method not in INTERVAL_METHODS:
        raise SimulationError(f"sampled engine loop: unknown integration method "
                              f"{method!r} (use {', '.join(INTERVAL_METHODS)})")
    parts = sampled_engine_loop(cl)
    held, law = parts["held"], parts["law"]
    dt = law.sample_time
    t = np.asarray(t, dtype=float)
    n = int(round(t[-1] / dt))
    idx = np.rint(t / dt).astype(int)
    if abs(t[0]) > 1e-12 or np.any(np.abs(idx * dt - t) > 1e-9 * max(1.0, t[-1])):
        raise SimulationError(f"sampled engine loop: the output grid must lie on the ECU's "
                              f"{dt:g} s samples from 0")
    times = np.arange(n + 1) * dt
    P = cl.plant
    base = np.asarray(x0.inputs, dtype=float)
    u_at, u_mid = input_trajectory(P, times, dict(inputs or {}), base)
    nq = law.nstates
    xs0 = np.asarray(x0.states, dtype=float)
    nc = held.nstates
    if xs0.size != nc + nq:
        raise SimulationError("sampled engine loop: the initial state is not the "
                              "closed loop's")
    scale = held.state_scales()
    nd = parts["delay"].nstates
    built = _sampled_step(cl, rtol, atol, method)
    w0 = float(P.output(xs0, base)[P.output_index("fuel_demand")])
    carry0 = np.concatenate([xs0[:nc] / scale, xs0[nc:], np.full(nd, w0)])
    # in chunks of SAMPLED_CHUNK samples, one mapaccum each: the same steps in the same
    # order as one call over the run (the carry passes through numpy exactly), without
    # building a mapaccum of every run's length (0.3 s for 20,000 samples)
    carries, records, k0 = [carry0[:, None]], [], 0
    while k0 < n:
        m = min(SAMPLED_CHUNK, n - k0)
        c_k, r_k = run_samples(_sampled_run(built, m), carries[-1][:, -1],
                               u_mid[:, k0:k0 + m], times[k0:k0 + m + 1],
                               "sampled engine loop")
        carries.append(c_k[:, 1:])
        records.append(r_k)
        k0 += m
    carries, records = np.hstack(carries), np.hstack(records)
    xc = carries[:nc] * scale[:, None]
    # the held part's inputs at each sample: the applied demand, the others as sampled
    uh = np.empty((held.ninputs, n + 1))
    for k, name in enumerate(held.input_names):
        uh[k] = u_at[P.input_index(name)] if name != "fuel_demand" else \
            np.append(records[2], records[2, -1])
    if method == "rodas3":  # the bounded outputs at every sample, all at the grid's
        check_domain(held, times, xc, uh, _held_outputs(cl, xc, uh, method, True))
        yh = np.empty((held.noutputs, n + 1))
        yh[:, idx] = _held_outputs(cl, xc[:, idx], uh[:, idx], method)
    else:
        check_domain(held, times, xc, uh)  # nothing non-physical is returned
        yh = np.asarray(held.h_function.map(n + 1)(xc, uh, held.parameter_vector))
    # the law's outputs at the last sample, for a full record
    _, w_last, k_last = law.step(carries[nc:nc + nq, -1],
                                 np.asarray(built["measure"](carries[:nc, -1],
                                                             u_at[:, -1])).ravel())
    out = {"time": t}
    for k, name in enumerate(held.output_names):
        out[name] = yh[k][idx]
    out["fuel_demand"] = np.append(records[0], w_last)[idx]
    out["selected"] = np.append(records[1], k_last)[idx]
    return out


# ------------------------------------------------------------------ helpers
def _run(plant, t, x0, inputs) -> dict:
    """Simulate and return ``{"time": t, output name: array}``. A trajectory that leaves
    the physical domain raises :class:`plants.errors.SimulationError` (time, signal,
    bound), which :func:`engine_sections` turns into a failed check of the study."""
    r = plant.simulate(t, inputs=inputs, x0=x0)
    out = {n: np.asarray(r.outputs[k]) for k, n in enumerate(plant.output_names)}
    out["time"] = np.asarray(r.time)
    return out


def _run_sampled(cl: ClosedLoopEngine, t, x0, inputs) -> dict:
    """The closed loop as the ECU runs it (:func:`simulate_sampled_engine`): the discrete
    governor/limiter law, not the continuous selection block."""
    return simulate_sampled_engine(cl, t, x0, inputs)


def response_time(t, y, final: float, fraction: float = 0.632, start: float = 0.0) -> float:
    """First time after ``start`` at which ``y`` has covered ``fraction`` of the way from
    its value at ``start`` to ``final`` (inf if never) [s, from ``start``]."""
    t, y = np.asarray(t), np.asarray(y)
    k0 = int(np.searchsorted(t, start))
    d = final - y[k0]
    if d == 0 or not np.isfinite(d):
        return float("nan")
    hit = np.flatnonzero((y[k0:] - y[k0]) / d >= fraction)
    return float(t[k0 + hit[0]] - t[k0]) if hit.size else float("inf")


def _recovery_time(t, dev, start: float, end: float, band: float) -> float:
    """Time after ``start`` of the last sample in [start, end) outside ``+-band``
    (0 if none; inf if still outside at ``end``)."""
    m = (t >= start) & (t < end)
    tt, dd = t[m], np.abs(dev[m])
    out = np.flatnonzero(dd > band)
    if out.size == 0:
        return 0.0
    if out[-1] == dd.size - 1:
        return float("inf")
    return float(tt[out[-1] + 1] - start)


def _selected_fractions(sel) -> dict:
    sel = np.rint(np.asarray(sel)).astype(int)
    return {label: float(np.mean(sel == k)) for k, label in enumerate(_LOOP_LABELS)}


def _panels(t, panels, title, xlabel: str = "time [s]"):
    """A figure of stacked panels: ``[(ylabel, {label: (y, style)}), ...]`` over ``t``
    (``xlabel`` names its quantity and unit). A panel whose label starts with
    "selected" shows the limiter selection's loop index with the loops named on its
    axis (a flat line reads as "this loop throughout")."""
    def draw(fig):
        axes = []
        for k, (ylabel, lines) in enumerate(panels):
            ax = fig.add_subplot(len(panels), 1, k + 1, sharex=axes[0] if axes else None)
            for label, (y, style) in lines.items():
                ax.plot(t, y, style, label=label)
            if ylabel.startswith("selected"):
                ax.set_yticks(range(len(_LOOP_LABELS)), list(_LOOP_LABELS))
                ax.set_ylim(-0.4, len(_LOOP_LABELS) - 0.6)
                ylabel = "selected loop"
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
            if len(lines) > 1 or ylabel == "selected loop":
                ax.legend(loc="best", fontsize="small")
            axes.append(ax)
        axes[0].set_title(title)
        axes[-1].set_xlabel(xlabel)
    return draw


# ------------------------------------------------------------ (a) load acceptance
def load_acceptance(cl: ClosedLoopEngine | None = None, *, low: float = 0.5,
                    high: float = 1.0, t_up: float = 1.0, t_down: float = 11.0,
                    duration: float = 20.0, dt: float = 0.01,
                    max_deviation_pct: float = 10.0, recovery_limit_s: float = 8.0,
                    band_pct: float = 1.0, tit_limit: float | None = None,
                    hp_speed_limit: float | None = None,
                    key: str = "engine_load", title: str | None = None) -> Section:
    """Load acceptance: load torque ``low`` -> ``high`` of rated at ``t_up`` and back at
    ``t_down`` (PT speed reference constant, limiters active).

    Checks (limits as parameters): PT speed deviation within ``max_deviation_pct``;
    recovery to ``+-band_pct`` within ``recovery_limit_s`` after each step; TIT below the
    engine's TIT limit (the plant's ``tit_limit``, 2200 K); HP speed below the plant's
    ``hp_speed_limit``; no NaN; no surge flag. ``tit_limit``, ``hp_speed_limit``:
    override the controller's limits (default: the plant's).
    """
    cl = cl or closed_loop_engine()
    P = cl.plant
    extra = {k: float(v) for k, v in (("tit_limit", tit_limit),
                                      ("hp_speed_limit", hp_speed_limit)) if v is not None}
    lim_tit = float(cl.engine.params.tit_limit)
    lim_hp = float(cl.engine.params.hp_speed_limit)
    ctrl_tit = extra.get("tit_limit", float(P.signal("tit_limit").nominal))
    ctrl_hp = extra.get("hp_speed_limit", float(P.signal("hp_speed_limit").nominal))
    l_lo, l_hi = cl.load_torque_for(low), cl.load_torque_for(high)
    op = cl.steady(l_lo, **extra)
    ref = float(op.input("pt_speed_reference"))
    t = np.round(np.arange(0.0, duration + 0.5 * dt, dt), 9)
    y = _run_sampled(cl, t, op, {"load_torque": lambda s: l_hi if t_up <= s < t_down else l_lo,
                        **extra})
    dev = (y["pt_speed"] / ref - 1.0) * 100.0
    up = (t >= t_up) & (t < t_down)
    down = t >= t_down
    droop = float(-dev[up].min())
    over = float(dev[down].max())
    rec_up = _recovery_time(t, dev, t_up, t_down, band_pct)
    rec_down = _recovery_time(t, dev, t_down, t[-1] + dt, band_pct)
    fr = _selected_fractions(y["selected"])
    finite = all(np.all(np.isfinite(v)) for v in y.values())
    tit_max, hp_max = float(y["tit"].max()), float(y["hp_speed"].max())
    pct = f"{100 * low:.0f} % -> {100 * high:.0f} %"
    checks = [
        check_le(f"load {pct}: PT speed droop", droop, max_deviation_pct, "%",
                 f"minimum {100 - droop:.2f} % of the reference at t = "
                 f"{t[up][np.argmin(dev[up])]:.2f} s"),
        check_le(f"load {100 * high:.0f} % -> {100 * low:.0f} %: PT speed overshoot", over,
                 max_deviation_pct, "%"),
        check_le(f"load {pct}: recovery to +-{band_pct:g} %", rec_up, recovery_limit_s, "s"),
        check_le(f"load {100 * high:.0f} % -> {100 * low:.0f} %: recovery to "
                 f"+-{band_pct:g} %", rec_down, recovery_limit_s, "s"),
        check_le("TIT peak below the TIT limit", tit_max, lim_tit, "K",
                 f"design-point TIT {DESIGN_TIT:.0f} K; peak {tit_max - DESIGN_TIT:+.1f} K "
                 f"from it"),
        check_le("HP speed peak below the HP-speed limit", hp_max / RPM, lim_hp / RPM, "rpm"),
        check_true("no NaN in the closed-loop simulation", finite),
        check_le("surge flag (largest)", float(y["surge_flag"].max()), 0.5, "-"),
    ]
    k_up = np.argmin(dev[up])
    rows = [{"quantity": "PT speed droop after the load rise", "value": droop, "unit": "%"},
            {"quantity": "PT speed overshoot after the load drop", "value": over, "unit": "%"},
            {"quantity": f"recovery to +-{band_pct:g} % after the rise", "value": rec_up,
             "unit": "s"},
            {"quantity": f"recovery to +-{band_pct:g} % after the drop", "value": rec_down,
             "unit": "s"},
            {"quantity": "TIT peak", "value": tit_max, "unit": "K"},
            {"quantity": "TIT limit (engine)", "value": lim_tit, "unit": "K"},
            {"quantity": "TIT limit (controller)", "value": ctrl_tit, "unit": "K"},
            {"quantity": "design-point TIT", "value": DESIGN_TIT, "unit": "K"},
            {"quantity": "HP speed peak", "value": hp_max / RPM, "unit": "rpm"},
            {"quantity": "HP speed limit (engine)", "value": lim_hp / RPM, "unit": "rpm"},
            {"quantity": "HP speed limit (controller)", "value": ctrl_hp / RPM,
             "unit": "rpm"},
            {"quantity": "fuel flow peak", "value": float(y["fuel_flow"].max()) * 3600,
             "unit": "kg/h"},
            {"quantity": "fuel flow lowest", "value": float(y["fuel_flow"].min()) * 3600,
             "unit": "kg/h"},
            {"quantity": "shaft power at the droop", "value": float(
                y["shaft_power"][up][k_up]) / 1e3, "unit": "kW"},
            {"quantity": f"shaft power at {t_down - 1e-9:.0f} s", "value": float(
                y["shaft_power"][up][-1]) / 1e3, "unit": "kW"}]
    rows += [{"quantity": f"time fraction with the {k} selected", "value": 100 * v,
              "unit": "%"} for k, v in fr.items()]
    windows = []
    sel = np.rint(y["selected"]).astype(int)
    change = np.flatnonzero(np.diff(sel)) + 1
    edges = np.concatenate([[0], change, [len(t)]])
    for a, b in zip(edges[:-1], edges[1:]):
        windows.append({"from [s]": float(t[a]), "to [s]": float(t[b - 1]),
                        "selected": _LOOP_LABELS[sel[a]]})
    text = (f"Load torque {pct} of rated ({l_lo:.0f} -> {l_hi:.0f} N m at the output "
            f"shaft, i.e. {100 * low:.0f} -> {100 * high:.0f} % of 1118.5 kW at 3000 rpm) "
            f"at t = {t_up:g} s and back at t = {t_down:g} s; PT speed reference constant "
            f"at {ref / RPM:.0f} rpm; governor, TIT limiter (limit {ctrl_tit:.0f} K) and "
            f"HP-speed limiter ({ctrl_hp / RPM:.0f} rpm) active with min/max selection; "
            f"FCU loop as a {cl.fuel_bandwidth / (2 * math.pi):.0f} Hz lag; vanes "
            f"{'on their schedules' if cl.schedules else 'at nominal angles'} through "
            f"{cl.vane_bandwidth / (2 * math.pi):.0f} Hz position loops.")
    sec = Section(key, title or f"Load acceptance {pct} and back", text, checks=checks,
                  tables=[Table("Load acceptance", ["quantity", "value", "unit"], rows),
                          Table("Selected loop over time", ["from [s]", "to [s]",
                                                            "selected"], windows)])
    sec.curves.append(Curve(key, "time_s", t, {
        "pt_speed_pct_of_reference": 100 + dev, "tit_K": y["tit"],
        "hp_speed_rpm": y["hp_speed"] / RPM, "lp_speed_rpm": y["lp_speed"] / RPM,
        "fuel_flow_kg_h": y["fuel_flow"] * 3600, "shaft_power_kW": y["shaft_power"] / 1e3,
        "selected_loop": y["selected"], "igv_angle_deg": np.degrees(y["igv_command"]),
        "pts_angle_deg": np.degrees(y["pts_command"]), "surge_flag": y["surge_flag"]}))
    sec.figures.append(FigureSpec(key, f"Load acceptance {pct} and back", _panels(t, [
        ("PT speed [% ref]", {"PT speed": (100 + dev, "-")}),
        ("TIT [K]", {"TIT": (y["tit"], "-"), "limit": (np.full_like(t, lim_tit), "r--")}),
        ("speed [rpm]", {"HP": (y["hp_speed"] / RPM, "-"), "LP": (y["lp_speed"] / RPM,
                                                                 "-")}),
        ("fuel [kg/h]", {"fuel flow": (y["fuel_flow"] * 3600, "-")}),
        ("power [kW]", {"shaft power": (y["shaft_power"] / 1e3, "-")}),
        ("selected", {"selected loop": (y["selected"], "-")}),
    ], f"Load acceptance {pct} and back")))
    sec.result = {"droop_pct": droop, "overshoot_pct": over, "recovery_up_s": rec_up,
                  "recovery_down_s": rec_down, "tit_max": tit_max, "hp_max": hp_max,
                  "fractions": fr, "outputs": y}
    return sec


def limiter_engagement(cl: ClosedLoopEngine | None = None, *, margin: float = 15.0,
                       below: float = 50.0, tolerance: float = 2.0,
                       peak_tolerance: float = 40.0,
                       t_up: float = 1.0, t_down: float = 11.0,
                       duration: float = 20.0, dt: float = 0.01) -> Section:
    """The TIT limiter engaging on the 50 -> 100 % load step.

    Two cases, the controller's TIT limit lowered (the plant's 2200 K is never reached):

    1. ``limit = TIT(100 %) + margin``: the limiter must keep the TIT within
       ``peak_tolerance`` [K] of the limit during the acceleration and be selected part
       of the time;
    2. ``limit = TIT(100 %) - below``: the engine cannot carry the full load at rated
       speed; the limiter must hold the TIT at the limit (within ``tolerance`` [K] at the
       end of the high-load period, peak at most ``peak_tolerance`` above it) while the
       PT speed settles lower.

    The limiter sees the TIT through its thermocouple (0.5 s, compensated to 50 ms by
    the ECU: :data:`design.governor.SENSOR_COMPENSATION`); the combustor answers a fuel
    step within about 20 ms, so the first spike passes the limit before the sensed TIT
    reaches it (measured 11 K and 30 K over in the two cases; 0 K with an ideal
    sensor): ``peak_tolerance`` is that allowance, the hold within ``tolerance`` is the
    limiter's steady job.
    """
    cl = cl or closed_loop_engine()
    l_lo, l_hi = cl.load_torque_for(0.5), cl.load_torque_for(1.0)
    tit100 = float(cl.steady(l_hi).output("tit"))
    t = np.round(np.arange(0.0, duration + 0.5 * dt, dt), 9)
    up = (t >= t_up) & (t < t_down)
    sec = Section("engine_limiter", "Limiter engagement: TIT limit lowered",
                  f"The 50 -> 100 % load step of the load-acceptance study with the "
                  f"controller's TIT limit lowered: to {margin:g} K above the 100 % "
                  f"steady TIT ({tit100:.1f} K), and to {below:g} K below it.")
    curves, rows = {}, []
    for label, lim in (("above", tit100 + margin), ("below", tit100 - below)):
        op = cl.steady(l_lo, tit_limit=lim)
        y = _run_sampled(cl, t, op, {"load_torque": lambda s: l_hi if t_up <= s < t_down else l_lo,
                            "tit_limit": lim})
        fr = _selected_fractions(y["selected"])
        peak = float(y["tit"].max())
        end = int(np.flatnonzero(up)[-1])
        speed_end = float(y["pt_speed"][end] / op.input("pt_speed_reference") * 100)
        rows.append({"case": f"limit {lim:.1f} K ({label} the 100 % TIT)",
                     "TIT peak [K]": peak, "TIT at 11 s [K]": float(y["tit"][end]),
                     "PT speed at 11 s [%]": speed_end,
                     "TIT limiter selected [%]": 100 * fr["TIT limiter"],
                     "HP limiter selected [%]": 100 * fr["HP-speed limiter"]})
        if label == "above":
            sec.checks += [
                check_le(f"TIT limit {lim:.1f} K: TIT peak within {peak_tolerance:g} K of the "
                         f"limit (sensor lag)", peak - lim, peak_tolerance, "K"),
                check_between(f"TIT limit {lim:.1f} K: TIT limiter selected (time fraction)",
                              100 * fr["TIT limiter"], 1.0, 100.0, "%"),
            ]
        else:
            sec.checks += [
                check_le(f"TIT limit {lim:.1f} K: TIT peak above the limit", peak - lim,
                         peak_tolerance, "K"),
                check_le(f"TIT limit {lim:.1f} K: TIT held at the limit at the end of the "
                         f"high load", abs(float(y["tit"][end]) - lim), tolerance, "K"),
                check_true(f"TIT limit {lim:.1f} K: TIT limiter selected at the end of the "
                           f"high load", int(round(y["selected"][end])) == 1),
                check_le(f"TIT limit {lim:.1f} K: PT speed below the reference (power "
                         f"limited by TIT)", speed_end, 99.0, "%"),
            ]
        curves[label] = (lim, y)
    sec.tables.append(Table("Limiter engagement", list(rows[0]), rows))
    cols = {}
    for label, (_lim, y) in curves.items():
        cols[f"tit_K_limit_{label}"] = y["tit"]
        cols[f"selected_limit_{label}"] = y["selected"]
        cols[f"pt_speed_rpm_limit_{label}"] = y["pt_speed"] / RPM
        cols[f"fuel_flow_kg_h_limit_{label}"] = y["fuel_flow"] * 3600
    sec.curves.append(Curve("engine_limiter", "time_s", t, cols))
    (la, ya), (lb, yb) = curves["above"], curves["below"]
    sec.figures.append(FigureSpec("engine_limiter", "TIT limiter engaging (lowered limits)",
                                  _panels(t, [
        ("TIT [K]", {f"limit {la:.0f} K": (ya["tit"], "C0-"),
                     f"limit {lb:.0f} K": (yb["tit"], "C1-"),
                     "limit (above)": (np.full_like(t, la), "C0:"),
                     "limit (below)": (np.full_like(t, lb), "C1:")}),
        ("PT speed [rpm]", {"above": (ya["pt_speed"] / RPM, "C0-"),
                            "below": (yb["pt_speed"] / RPM, "C1-")}),
        ("selected", {"above": (ya["selected"], "C0-"), "below": (yb["selected"], "C1--")}),
    ], "TIT limiter: 50 -> 100 % load with lowered TIT limits")))
    return sec


# ------------------------------------------------- (b) effect of fuel flow
def _open_loop_grid(duration: float) -> np.ndarray:
    return np.unique(np.round(np.concatenate([np.linspace(0.0, 0.05, 251),
                                              np.linspace(0.05, 1.0, 191),
                                              np.linspace(1.0, duration, 200)]), 9))


_OL_SIGNALS = ("tit", "hp_speed", "lp_speed", "pt_speed", "shaft_power", "sfc", "air_flow")


def _open_loop_step(engine, name: str, value: float, duration: float):
    """Engine open loop from the design point, input ``name`` stepped to ``value`` at
    t = 0, the other inputs nominal; returns the outputs and the trimmed final state."""
    x0 = engine.nominal_state()
    t = _open_loop_grid(duration)
    y = _run(engine, t, x0, {name: value})
    final = trim(engine, fix={name: value}, initial=(x0, engine.input_vector({name: value})))
    return y, final


def fuel_flow_effect(engine=None, *, step: float = 0.10, duration: float = 20.0,
                     tit_time_limit: float = 0.02, spool_range: tuple = (0.1, 5.0)
                     ) -> Section:
    """Open-loop fuel steps of ``+-step`` from the design fuel flow at constant load
    torque, IGV and PTS at their nominal angles.

    Numbers: TIT response time (63 % of its initial peak change), spool-speed time
    constants (63 % of the trimmed final change), power and SFC changes. Checks: TIT,
    spool speeds, power rise with fuel (fall without); TIT responds within
    ``tit_time_limit`` [s]; HP, LP and PT time constants within ``spool_range`` [s].
    """
    engine = engine or engine_design()[0]
    wf0 = float(engine.nominal_inputs()[engine.input_index("fuel_flow")])
    y0 = engine.output(engine.nominal_state())
    rows, checks, runs = [], [], {}
    for sign in (+1, -1):
        y, final = _open_loop_step(engine, "fuel_flow", wf0 * (1 + sign * step), duration)
        t = y["time"]
        runs[sign] = y
        label = f"fuel {sign * step * 100:+.0f} %"
        dtit = y["tit"] - y0[engine.output_index("tit")]
        early = t <= 0.2
        k_peak = int(np.argmax(sign * dtit[early]))
        tit_time = response_time(t[:k_peak + 1], y["tit"][:k_peak + 1],
                                 float(y["tit"][k_peak]))
        row = {"case": label, "TIT response [ms]": 1e3 * tit_time,
               "TIT initial peak [K]": float(dtit[k_peak])}
        for n in ("hp_speed", "lp_speed", "pt_speed"):
            tau = response_time(t, y[n], float(final.output(n)))
            row[f"tau {n.split('_')[0].upper()} [s]"] = tau
            checks.append(check_between(f"{label}: {n.replace('_', ' ')} time constant", tau,
                                        *spool_range, "s"))
        for n, unit, scale in (("tit", "K", 1.0), ("hp_speed", "rpm", 1 / RPM),
                               ("lp_speed", "rpm", 1 / RPM), ("pt_speed", "rpm", 1 / RPM),
                               ("shaft_power", "kW", 1e-3), ("air_flow", "kg/s", 1.0)):
            d = float(final.output(n) - y0[engine.output_index(n)])
            row[f"d {n} [{unit}]"] = d * scale
            checks.append(check_true(f"{label}: {n.replace('_', ' ')} "
                                     f"{'rises' if sign > 0 else 'falls'}", sign * d > 0,
                                     f"change {d * scale:+.4g} {unit}"))
        sfc0 = y0[engine.output_index("sfc")]
        row["d sfc [%]"] = float(final.output("sfc") / sfc0 - 1) * 100
        row["d power [%]"] = float(final.output("shaft_power")
                                   / y0[engine.output_index("shaft_power")] - 1) * 100
        checks.append(check_le(f"{label}: TIT response time", tit_time, tit_time_limit, "s"))
        rows.append(row)
    t = runs[1]["time"]
    cols = {}
    for sign, y in runs.items():
        tag = "plus" if sign > 0 else "minus"
        for n in _OL_SIGNALS:
            cols[f"{n}_{tag}"] = y[n]
    text = (f"Engine open loop from the design point (TIT 1463 K, 1118.5 kW): fuel flow "
            f"stepped by +-{100 * step:g} % at t = 0, load torque, IGV, PTS and ambient "
            f"constant. The load is a pure torque, so the PT speed (and with it the power) "
            f"settles where the PT torque again equals the load. Time constants: time to "
            f"63 % of the change to the trimmed new steady state; TIT response time: time "
            f"to 63 % of its initial peak (the combustor's fast response, before the "
            f"spools follow).")
    sec = Section("engine_fuel", "Effect of fuel flow (open loop)", text, checks=checks,
                  tables=[Table("Fuel flow steps", list(rows[0]), rows)],
                  curves=[Curve("engine_fuel_steps", "time_s", t, cols)])
    p, m = runs[1], runs[-1]
    sec.figures.append(FigureSpec("engine_fuel_steps", "Open-loop fuel steps +-10 %", _panels(
        t, [("TIT [K]", {"fuel +10 %": (p["tit"], "C0-"), "fuel -10 %": (m["tit"], "C1--")}),
            ("HP speed [rpm]", {"fuel +10 %": (p["hp_speed"] / RPM, "C0-"),
                                "fuel -10 %": (m["hp_speed"] / RPM, "C1--")}),
            ("LP speed [rpm]", {"fuel +10 %": (p["lp_speed"] / RPM, "C0-"),
                                "fuel -10 %": (m["lp_speed"] / RPM, "C1--")}),
            ("PT speed [rpm]", {"fuel +10 %": (p["pt_speed"] / RPM, "C0-"),
                                "fuel -10 %": (m["pt_speed"] / RPM, "C1--")}),
            ("power [kW]", {"fuel +10 %": (p["shaft_power"] / 1e3, "C0-"),
                            "fuel -10 %": (m["shaft_power"] / 1e3, "C1--")})],
        "Open-loop fuel flow steps +-10 % (constant load torque)")))
    zoom = t <= 0.05
    sec.figures.append(FigureSpec("engine_fuel_tit_zoom", "TIT in the first 50 ms", _panels(
        t[zoom] * 1e3, [("TIT [K]", {"fuel +10 %": (p["tit"][zoom], "C0-"),
                                     "fuel -10 %": (m["tit"][zoom], "C1--")})],
        "TIT in the first 50 ms after the fuel steps", xlabel="time after the step [ms]")))
    sec.result = rows
    return sec


# ---------------------------------------------------- (c) effect of air flow
#: expected signs of the open-loop steady sensitivities (constant fuel and load torque):
#: ``(vane, output) -> sign`` with the reason (docs/plants/engine.md conventions)
EXPECTED_SIGNS = {
    ("igv", "air_flow"): (-1, "IGV + is swirl with the rotation: less LPC work, less air"),
    ("igv", "tit"): (+1, "less air for the same fuel: hotter"),
    ("pts", "air_flow"): (+1, "PTS + opens the PT stator: PT inlet pressure falls, the LPT "
                              "expands more, the LP spool and its air flow rise"),
    ("pts", "tit"): (-1, "more air for the same fuel: cooler"),
    ("pts", "shaft_power"): (-1, "less expansion left for the PT"),
    ("pts", "closed_fuel"): (+1, "the governor must add fuel to restore the PT power"),
}


def air_flow_effect(cl: ClosedLoopEngine | None = None, *, igv_step_deg: float = 5.0,
                    pts_step_deg: float = 5.0, duration: float = 20.0,
                    closed_duration: float = 15.0, dt: float = 0.01) -> Section:
    """Effect of air flow: IGV and PTS steps open loop (constant fuel flow and load
    torque) and closed loop (governor on, rated load), sensitivities with their
    expected signs (:data:`EXPECTED_SIGNS`)."""
    cl = cl or closed_loop_engine()
    engine, P = cl.engine, cl.plant
    u0 = engine.nominal_inputs()
    y0 = engine.output(engine.nominal_state())
    steps = {"igv": math.radians(igv_step_deg), "pts": math.radians(pts_step_deg)}
    l_hi = cl.load_torque_for(1.0)
    op = cl.steady(l_hi)
    yc0 = P.output(op.states, op.inputs)
    tc = np.round(np.arange(0.0, closed_duration + 0.5 * dt, dt), 9)
    rows, sens_rows, checks = [], [], []
    ol_runs, cl_runs, sens = {}, {}, {}
    for vane, size in steps.items():
        name = f"{vane}_angle"
        finals, closed_finals = {}, {}
        for sign in (+1, -1):
            value = float(u0[engine.input_index(name)] + sign * size)
            y, final = _open_loop_step(engine, name, value, duration)
            ol_runs[(vane, sign)] = y
            finals[sign] = final
            yc = _run_sampled(cl, tc, op, {f"{vane}_angle_trim": lambda s, a=sign * size:
                                  a if s >= 1.0 else 0.0})
            cl_runs[(vane, sign)] = yc
            closed_finals[sign] = {n: float(yc[n][-1]) for n in yc}
            dev = (yc["pt_speed"] / op.input("pt_speed_reference") - 1) * 100
            label = f"{vane.upper()} {sign * math.degrees(size):+.0f} deg"
            row = {"case": label}
            for n, unit, sc in (("air_flow", "kg/s", 1.0), ("tit", "K", 1.0),
                                ("hp_speed", "rpm", 1 / RPM), ("lp_speed", "rpm", 1 / RPM),
                                ("pt_speed", "rpm", 1 / RPM), ("shaft_power", "kW", 1e-3)):
                row[f"open: d {n} [{unit}]"] = float(final.output(n)
                                                     - y0[engine.output_index(n)]) * sc
            row["open: surge flag max"] = float(y["surge_flag"].max())
            for n, key, sc in (("fuel_flow", "d fuel [kg/h]", 3600.0),
                               ("tit", "d TIT [K]", 1.0),
                               ("air_flow", "d air flow [kg/s]", 1.0),
                               ("shaft_power", "d power [kW]", 1e-3)):
                row[f"closed: {key}"] = float(closed_finals[sign][n]
                                              - yc0[P.output_index(n)]) * sc
            row["closed: peak PT speed deviation [%]"] = float(dev[np.argmax(np.abs(dev))])
            row["closed: surge flag max"] = float(yc["surge_flag"].max())
            rows.append(row)
            checks.append(check_le(f"{label}: no surge flag (open and closed loop)",
                                   max(row["open: surge flag max"],
                                       row["closed: surge flag max"]), 0.5, "-"))
        two = 2 * math.degrees(size)
        s = {n: float(finals[1].output(n) - finals[-1].output(n)) / two
             for n in ("air_flow", "tit", "shaft_power", "hp_speed", "lp_speed", "sfc")}
        for n in ("fuel_flow", "tit", "shaft_power", "air_flow"):
            s[f"closed_{n}"] = (closed_finals[1][n] - closed_finals[-1][n]) / two
        s["closed_fuel"] = s["closed_fuel_flow"]
        sens[vane] = s
        sens_rows.append({
            "vane": vane.upper(),
            "d air / d angle [kg/s/deg]": s["air_flow"],
            "d TIT / d angle [K/deg]": s["tit"],
            "d power / d angle [kW/deg]": s["shaft_power"] / 1e3,
            "d N_HP / d angle [rpm/deg]": s["hp_speed"] / RPM,
            "d N_LP / d angle [rpm/deg]": s["lp_speed"] / RPM,
            "closed: d fuel / d angle [kg/h/deg]": s["closed_fuel_flow"] * 3600,
            "closed: d TIT / d angle [K/deg]": s["closed_tit"],
            "closed: d power / d angle [kW/deg]": s["closed_shaft_power"] / 1e3})
    for (vane, out), (sign, why) in EXPECTED_SIGNS.items():
        v = sens[vane][out]
        checks.append(check_true(f"sign of d {out.replace('closed_', 'closed-loop ')} / d "
                                 f"{vane.upper()} angle is {'+' if sign > 0 else '-'}",
                                 sign * v > 0, f"{v:+.4g} per deg: {why}"))
    checks.append(check_le("closed loop: power held by the governor (largest change)",
                           max(abs(r["closed: d power [kW]"]) for r in rows),
                           0.01 * RATED_POWER / 1e3, "kW"))
    text = (f"IGV and PTS stepped by +-{igv_step_deg:g} / +-{pts_step_deg:g} deg at the "
            f"design point. Open loop: the engine plant with the fuel flow and the load "
            f"torque constant (the power changes with the PT speed). Closed loop: the "
            f"closed-loop engine at rated load, the angle trims stepped at t = 1 s through "
            f"the vane position loops; the governor holds the PT speed, so the power returns "
            f"to the load's and the fuel flow and TIT show the cost. Sensitivities: central "
            f"differences of the new steady states [per deg]. Sign conventions "
            f"(docs/plants/engine.md): IGV angle from axial, + = swirl with the rotation; "
            f"PTS stagger change, + opens.")
    sec = Section("engine_air", "Effect of air flow: IGV and PTS", text, checks=checks,
                  tables=[Table("Sensitivities (steady, per deg)", list(sens_rows[0]),
                                sens_rows),
                          Table("Vane steps", list(rows[0]), rows)])
    t = ol_runs[("igv", 1)]["time"]
    cols, ccols = {}, {}
    for (vane, sign), y in ol_runs.items():
        tag = f"{vane}_{'plus' if sign > 0 else 'minus'}"
        for n in ("air_flow", "tit", "hp_speed", "lp_speed", "pt_speed", "shaft_power"):
            cols[f"{n}_{tag}"] = y[n]
        yc = cl_runs[(vane, sign)]
        for n in ("fuel_flow", "tit", "pt_speed", "shaft_power", "air_flow"):
            ccols[f"{n}_{tag}"] = yc[n]
    sec.curves += [Curve("engine_vanes_open_loop", "time_s", t, cols),
                   Curve("engine_vanes_closed_loop", "time_s", tc, ccols)]

    def lines(runs, n, sc=1.0):
        return {f"{v.upper()} {'+' if s > 0 else '-'}": (y[n] * sc, f"C{k}-")
                for k, ((v, s), y) in enumerate(runs.items())}

    sec.figures += [
        FigureSpec("engine_vanes_open_loop", "Open-loop vane steps (constant fuel)", _panels(
            t, [("air flow [kg/s]", lines(ol_runs, "air_flow")),
                ("TIT [K]", lines(ol_runs, "tit")),
                ("LP speed [rpm]", lines(ol_runs, "lp_speed", 1 / RPM)),
                ("power [kW]", lines(ol_runs, "shaft_power", 1e-3))],
            "Open-loop IGV and PTS steps (fuel and load torque constant)")),
        FigureSpec("engine_vanes_closed_loop", "Closed-loop vane steps (governor on)", _panels(
            tc, [("fuel [kg/h]", lines(cl_runs, "fuel_flow", 3600)),
                 ("TIT [K]", lines(cl_runs, "tit")),
                 ("PT speed [rpm]", lines(cl_runs, "pt_speed", 1 / RPM)),
                 ("power [kW]", lines(cl_runs, "shaft_power", 1e-3))],
            "Closed-loop IGV and PTS steps at rated load (governor holds the PT speed)"))]
    sec.result = sens
    return sec


# ------------------------------------------------------------ (d) protection
def protection_transients(cl: ClosedLoopEngine | None = None, *, duration: float = 20.0,
                          dt: float = 0.01, t_step: float = 1.0,
                          pt_peak_limit: float | None = None) -> Section:
    """Acceleration, deceleration and load dump on the vehicle load, with the
    acceleration and deceleration schedules and the PT top-speed limiter active.

    Cases (the drivetrain load ``load_demand``, ``load_torque`` 0; ISA sea level):

    1. idle -> maximum: from ground idle (:meth:`ClosedLoopEngine.idle_inputs`) the PT
       speed reference steps to rated and the drivetrain demand to 1 at ``t_step``;
    2. maximum -> idle: the reverse from the rated steady state;
    3. full load dump: at rated, the drivetrain demand steps to 0.

    Checks: the delivered fuel flow within the acceleration schedule (2 % for the
    sensors); the HPC surge margin at or above the schedules' design minimum during the
    acceleration, the LPC's wherever the steady operating line has it (above the
    corrected speed :meth:`design.protection.EngineSchedules.lpc_kept_from`; below, the
    assumed vane schedules leave the steady line itself short of it: reported); TIT below
    its limit; no flameout (fuel-air ratio above the flameout limit, flag below 0.01) and
    no reverse rotation in the deceleration and the dump; PT speed peak in the dump
    below ``pt_peak_limit`` (default the engine's ``pt_speed_limit``, 110 %); the PT
    speed back within 1 % of its reference at the end of the dump.
    """
    cl = cl or closed_loop_engine()
    eng = cl.engine
    sched = cl.outer["selection"].schedules
    if sched is None:
        raise DesignError("protection transients: the selection has no schedules")
    prm = eng.params
    pt_limit = float(prm.pt_speed_limit) if pt_peak_limit is None else float(pt_peak_limit)
    far_out = float(prm.flameout_fuel_air_ratio)
    design = sched.design
    hpc_min = float(design.get("hpc_surge_margin_min", 0.10))
    lpc_min = float(design.get("lpc_surge_margin_min", 0.08))
    n_lpc = sched.lpc_kept_from()
    idle = cl.idle_inputs()
    rated = cl.steady_at({"load_torque": 0.0, "load_demand": 1.0}, steps=4)
    idle_op = cl.steady_at(idle, steps=12, start=rated)
    r_rated = float(rated.input("pt_speed_reference"))
    t = np.round(np.arange(0.0, duration + 0.5 * dt, dt), 9)
    after = t >= t_step

    def step(a, b):
        return lambda s: b if s >= t_step else a

    runs = {
        "accel": simulate_sampled_engine(cl, t, idle_op, {
            "pt_speed_reference": step(idle["pt_speed_reference"], r_rated),
            "load_demand": step(idle["load_demand"], 1.0)}),
        "decel": simulate_sampled_engine(cl, t, rated, {
            "pt_speed_reference": step(r_rated, idle["pt_speed_reference"]),
            "load_demand": step(1.0, idle["load_demand"])}),
        "dump": simulate_sampled_engine(cl, t, rated, {"load_demand": step(1.0, 0.0)}),
    }
    checks, rows = [], []
    hp_design = float(eng.output(eng.nominal_state())[eng.output_index("hp_speed")])
    for case, y in runs.items():
        n_c = np.asarray(corrected_speed(y["hp_speed"], y["T1"]))
        accel_fuel = sched.fuel_limit("accel", n_c, y["p3"], y["T1"])
        sel = np.rint(y["selected"]).astype(int)
        power = y["shaft_power"]
        k95 = np.flatnonzero(after & (power >= 0.95 * RATED_POWER))
        kept = after & (n_c >= n_lpc)
        row = {"case": case,
               "HPC surge margin min [%]": 100 * float(y["hpc_surge_margin"][after].min()),
               "LPC surge margin min [%]": 100 * float(y["lpc_surge_margin"][after].min()),
               "LPC margin min where kept [%]": 100 * float(
                   y["lpc_surge_margin"][kept].min()) if kept.any() else float("nan"),
               **{f"{c.upper()} margin excess min [%]": 100 * float(np.min(
                   (y[f"{c}_surge_margin"] - sched.required_margin(
                       c, n_c, m_min, SURGE_ALLOWANCE))[after]))
                  for c, m_min in (("hpc", hpc_min), ("lpc", lpc_min))},
               "TIT peak [K]": float(y["tit"].max()),
               "fuel over accel schedule max [%]": 100 * float(np.max(
                   y["fuel_flow"] / accel_fuel - 1)),
               "fuel-air ratio min": float(y["fuel_air_ratio"].min()),
               "flameout flag max": float(y["flameout"].max()),
               "PT speed peak [% rated]": 100 * float(y["pt_speed"].max()) / r_rated,
               "PT speed min [% rated]": 100 * float(y["pt_speed"].min()) / r_rated,
               "HP speed min [%]": 100 * float(y["hp_speed"].min()) / hp_design,
               "time to 95 % power [s]": float(t[k95[0]] - t_step) if k95.size else
               float("inf"),
               "accel schedule selected [%]": 100 * float(np.mean(
                   sel[after] == _index_of(cl, "acceleration schedule"))),
               "decel schedule selected [%]": 100 * float(np.mean(
                   sel[after] == _index_of(cl, "deceleration schedule"))),
               "PT limiter selected [%]": 100 * float(np.mean(
                   sel[after] == _index_of(cl, "PT-speed limiter")))}
        rows.append(row)
        checks.append(check_le(f"{case}: fuel flow within the acceleration schedule",
                               row["fuel over accel schedule max [%]"], 2.0, "%",
                               "delivered / (Wf/P3)_acc(N_c) P3 - 1, largest"))
        checks.append(check_le(f"{case}: TIT peak below the TIT limit", row["TIT peak [K]"],
                               float(prm.tit_limit), "K"))
        checks.append(check_true(f"{case}: no NaN", all(np.all(np.isfinite(v))
                                                         for v in y.values())))
        if case == "accel":
            checks += [
                check_ge("accel: HPC surge margin above its requirement (smallest excess)",
                         row["HPC margin excess min [%]"], 0.0, "%",
                         f"required {100 * hpc_min:g} %, or the steady line's margin less "
                         f"{100 * SURGE_ALLOWANCE:g} point where it lacks that"),
                check_ge("accel: LPC surge margin above its requirement (smallest excess)",
                         row["LPC margin excess min [%]"], 0.0, "%",
                         f"required {100 * lpc_min:g} % above {n_lpc / RPM:.0f} rpm corrected,"
                         f" below it the steady line's margin less {100 * SURGE_ALLOWANCE:g}"
                         f" point; lowest margin {row['LPC surge margin min [%]']:.1f} %"),
                check_between("accel: acceleration schedule selected (time fraction)",
                              row["accel schedule selected [%]"], 1.0, 100.0, "%"),
                check_le("accel: time to 95 % rated power", row["time to 95 % power [s]"],
                         duration - t_step, "s"),
            ]
        else:
            checks += [
                check_ge(f"{case}: fuel-air ratio above flameout", row["fuel-air ratio min"],
                         far_out, "", f"flameout limit {far_out:g}; the deceleration "
                         f"schedule keeps {1 + float(design.get('flameout_margin', 0)):g} x"),
                check_le(f"{case}: flameout flag", row["flameout flag max"], 0.01, "-"),
                check_ge(f"{case}: no reverse rotation (PT speed min)",
                         row["PT speed min [% rated]"], 0.0, "%"),
            ]
        if case == "decel":
            checks += [check_between("decel: deceleration schedule selected (time "
                                     "fraction)", row["decel schedule selected [%]"], 1.0,
                                     100.0, "%"),
                       check_ge("decel: HP speed stays above 95 % of its idle",
                                row["HP speed min [%]"],
                                95.0 * float(prm.hp_speed_idle) / hp_design, "%")]
        if case == "dump":
            checks += [check_le("dump: PT speed peak below the overspeed limit",
                                row["PT speed peak [% rated]"], 100 * pt_limit / r_rated,
                                "%", f"limit {pt_limit / RPM:.0f} rpm"),
                       check_le("dump: PT speed back within 1 % of its reference",
                                100 * abs(float(y["pt_speed"][-1]) / r_rated - 1), 1.0,
                                "%")]
    text = (f"The closed-loop engine (FCU and vane loops as lags, the discrete ECU law) on "
            f"the vehicle drivetrain load, ISA sea level. Acceleration: from ground idle "
            f"(PT reference {idle['pt_speed_reference'] / RPM:.0f} rpm, drivetrain demand "
            f"{idle['load_demand']:.3f}) the reference steps to rated and the demand to 1 "
            f"at t = {t_step:g} s; deceleration: the reverse from rated; load dump: the "
            f"demand steps from 1 to 0 at rated. Acceleration schedule designed for HPC "
            f"{100 * hpc_min:g} % / LPC {100 * lpc_min:g} % surge margin "
            f"(design/data/engine_schedules.toml), deceleration schedule at "
            f"{1 + float(design.get('flameout_margin', 0)):g} x the flameout fuel-air "
            f"ratio, PT top-speed limiter at "
            f"{cl.outer['limits']['pt_speed_limiter'] / r_rated * 100:.0f} % of rated.")
    sec = Section("engine_protection", "Limiters and protection: acceleration, "
                  "deceleration, load dump", text, checks=checks,
                  tables=[Table("Protection transients", list(rows[0]), rows)])
    cols = {}
    for case, y in runs.items():
        for n in ("hp_speed", "pt_speed", "fuel_flow", "tit", "hpc_surge_margin",
                  "lpc_surge_margin", "fuel_air_ratio", "shaft_power", "selected"):
            cols[f"{n}_{case}"] = y[n]
    sec.curves.append(Curve("engine_protection", "time_s", t, cols))
    for case, y in runs.items():
        n_c = np.asarray(corrected_speed(y["hp_speed"], y["T1"]))
        sec.figures.append(FigureSpec(f"engine_protection_{case}", f"Protection: {case}",
                                      _panels(t, [
            ("speed [% rated]", {"HP": (100 * y["hp_speed"] / hp_design, "C0-"),
                                 "PT": (100 * y["pt_speed"] / r_rated, "C1-")}),
            ("fuel [kg/h]", {"fuel": (3600 * y["fuel_flow"], "C0-"),
                             "accel schedule": (3600 * sched.fuel_limit("accel", n_c, y["p3"],
                                                                         y["T1"]), "r--"),
                             "decel schedule": (3600 * sched.fuel_limit("decel", n_c, y["p3"],
                                                                         y["T1"]), "b--")}),
            ("surge margin [%]", {"HPC": (100 * y["hpc_surge_margin"], "C0-"),
                                  "LPC": (100 * y["lpc_surge_margin"], "C1-")}),
            ("TIT [K]", {"TIT": (y["tit"], "-")}),
            ("selected", {"selected loop": (y["selected"], "-")}),
        ], f"Protection transient: {case}")))
    sec.result = {"rows": {r["case"]: r for r in rows}, "outputs": runs,
                  "lpc_kept_from": n_lpc}
    return sec


# ---------------------------------------------------------------- the report part
def engine_sections(quick: bool = False, progress=None) -> list[Section]:
    """The engine studies in closed loop, each guarded (a failure becomes a failed
    check). ``quick``: the same studies, shorter open-loop runs. ``progress(message)``
    is called after each study."""
    out = []
    holder = {}

    def model():
        if "cl" not in holder:
            holder["cl"] = closed_loop_engine()
        return holder["cl"]

    duration = 20.0  # the closed-loop runs are cheap; quick shortens the open-loop ones
    studies = [
        ("engine_load", "load acceptance",
         lambda: load_acceptance(model(), duration=duration)),
        ("engine_load_no_limiters", "load acceptance without limiters",
         lambda: _without_limiters(model(), duration)),
        ("engine_limiter", "limiter engagement",
         lambda: limiter_engagement(model(), duration=duration)),
        ("engine_protection", "protection transients",
         lambda: protection_transients(model(), duration=duration)),
        ("engine_fuel", "effect of fuel flow",
         lambda: fuel_flow_effect(model().engine, duration=10.0 if quick else 20.0)),
        ("engine_air", "effect of air flow",
         lambda: air_flow_effect(model(), duration=10.0 if quick else 20.0,
                                 closed_duration=10.0 if quick else 15.0)),
    ]
    for key, title, fn in studies:
        out.extend(guarded(key, f"engine {title}", fn))
        if progress:
            progress(f"engine {title}")
    return out


def _without_limiters(cl: ClosedLoopEngine, duration: float) -> Section:
    """The load acceptance with the limiters' limits raised out of reach (governor only):
    shows what the limiters cost in droop and recovery."""
    sec = load_acceptance(cl, duration=duration, key="engine_load_no_limiters",
                          title="Load acceptance, limiters out of reach (comparison)",
                          tit_limit=1e4, hp_speed_limit=1e5)
    return sec
