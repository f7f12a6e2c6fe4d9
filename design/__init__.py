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

from plants.lazy import lazy_exports

# The names below load their modules on first use (PEP 562), so that importing the
# registries (design.registry, design.structures) for the command line's --help does not
# import the numerical stack.
_LAZY = {
    "FastLoopEvaluator": "analysis",
    "loop_metrics": "analysis",
    "ANTI_WINDUP_MODES": "blocks",
    "ControllerBlock": "blocks",
    "closed_loop_ode": "blocks",
    "controller_block": "blocks",
    "simulate_closed_loop": "blocks",
    "STRUCTURES": "controllers",
    "Controller": "controllers",
    "Ecu": "ecu",
    "Lvdt": "ecu",
    "LimiterSelection": "governor",
    "VaneSchedule": "governor",
    "coupled_governor_loop": "governor",
    "coupled_governor_schedule": "governor",
    "default_vane_schedules": "governor",
    "engine_linearization": "governor",
    "engine_outer_loop": "governor",
    "fuel_actuator": "governor",
    "governor_loop": "governor",
    "governor_loop_from_plant": "governor",
    "governor_schedule": "governor",
    "limiter_loop": "governor",
    "FeedbackLoop": "loops",
    "plant_sign": "loops",
    "LOOP_NAMES": "plant_loops",
    "build_loop": "plant_loops",
    "design_named_loop": "plant_loops",
    "ehsa_loop": "plant_loops",
    "fcu_loop": "plant_loops",
    "loops_from_model_set": "plant_loops",
    "GainSchedule": "scheduling",
    "ScheduleClampWarning": "scheduling",
    "schedule": "scheduling",
    "schedule_from_models": "scheduling",
    "design_to_dict": "serialize",
    "ss_from_dict": "serialize",
    "ss_to_dict": "serialize",
    "SPEC_KEYS": "specs",
    "LoopSpec": "specs",
    "default_spec": "registry",
    "parse_spec": "specs",
    "AUTO_ORDER": "tuning",
    "Design": "tuning",
    "SpecCheck": "tuning",
    "spec_table": "tuning",
    "tune": "tuning",
    "EcuLaw": "ecu_law",
    "loop_definition": "registry",
    "loop_names": "registry",
    "register_loop": "registry",
    "LoopDefinition": "registry",
    "register_structure": "structures",
    "structure_names": "structures",
    "ControllerStructure": "structures",
}


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())


__all__ = [
    "ANTI_WINDUP_MODES", "AUTO_ORDER", "LOOP_NAMES", "SPEC_KEYS",
    "STRUCTURES", "build_loop", "closed_loop_ode", "Controller", "controller_block",
    "ControllerBlock", "coupled_governor_loop", "coupled_governor_schedule", "default_spec",
    "default_vane_schedules", "Design", "design_named_loop", "design_to_dict", "Ecu",
    "ehsa_loop", "engine_linearization", "engine_outer_loop", "FastLoopEvaluator", "fcu_loop",
    "FeedbackLoop", "fuel_actuator", "GainSchedule", "governor_loop",
    "governor_loop_from_plant", "governor_schedule", "limiter_loop", "LimiterSelection",
    "loop_metrics", "loops_from_model_set", "LoopSpec", "Lvdt", "parse_spec", "plant_sign",
    "schedule", "schedule_from_models", "ScheduleClampWarning", "simulate_closed_loop",
    "spec_table", "SpecCheck", "ss_from_dict", "ss_to_dict", "tune", "VaneSchedule",
    "EcuLaw", "loop_definition", "loop_names", "register_loop", "LoopDefinition",
    "register_structure", "structure_names", "ControllerStructure",
]
