"""turboctl stage: design — ECU/LVDT position loops, spec-driven tuning, discrete ECU,
anti-windup, gain scheduling, engine governor.

Quick use::

    from design import build_loop, default_spec, tune
    loop = build_loop("igv", {"supply_pressure": 37e5, "stroke_fraction": 0.5})
    d = tune(loop, default_spec("igv"))          # structure="auto": P first (eq 70)
    d.metrics["phase_margin_deg"], d.met, d.table
    L, S, T = d.loop.loop_transfer(), d.loop.sensitivity(), d.loop.complementary_sensitivity()

See ``docs/design.md``.
"""

from .analysis import FastLoopEvaluator, loop_metrics
from .blocks import (
    ANTI_WINDUP_MODES,
    ControllerBlock,
    closed_loop_ode,
    controller_block,
    simulate_closed_loop,
)
from .controllers import STRUCTURES, Controller
from .ecu import Ecu, Lvdt
from .governor import (
    LimiterSelection,
    VaneSchedule,
    coupled_governor_loop,
    coupled_governor_schedule,
    default_vane_schedules,
    engine_linearization,
    engine_outer_loop,
    fuel_actuator,
    governor_loop,
    governor_loop_from_plant,
    governor_schedule,
    limiter_loop,
)
from .loops import FeedbackLoop, plant_sign
from .plant_loops import (
    LOOP_NAMES,
    SCHEDULING_VARIABLES,
    build_loop,
    design_named_loop,
    ehsa_loop,
    fcu_loop,
    loops_from_model_set,
)
from .scheduling import GainSchedule, ScheduleClampWarning, schedule, schedule_from_models
from .serialize import design_to_dict, ss_from_dict, ss_to_dict
from .specs import SPEC_KEYS, LoopSpec, default_spec, parse_spec
from .tuning import AUTO_ORDER, Design, SpecCheck, spec_table, tune

__all__ = [
    "ANTI_WINDUP_MODES", "AUTO_ORDER", "LOOP_NAMES", "SCHEDULING_VARIABLES", "SPEC_KEYS",
    "STRUCTURES", "build_loop", "closed_loop_ode", "Controller", "controller_block",
    "ControllerBlock", "coupled_governor_loop", "coupled_governor_schedule", "default_spec",
    "default_vane_schedules", "Design", "design_named_loop", "design_to_dict", "Ecu",
    "ehsa_loop", "engine_linearization", "engine_outer_loop", "FastLoopEvaluator", "fcu_loop",
    "FeedbackLoop", "fuel_actuator", "GainSchedule", "governor_loop",
    "governor_loop_from_plant", "governor_schedule", "limiter_loop", "LimiterSelection",
    "loop_metrics", "loops_from_model_set", "LoopSpec", "Lvdt", "parse_spec", "plant_sign",
    "schedule", "schedule_from_models", "ScheduleClampWarning", "simulate_closed_loop",
    "spec_table", "SpecCheck", "ss_from_dict", "ss_to_dict", "tune", "VaneSchedule",
]
