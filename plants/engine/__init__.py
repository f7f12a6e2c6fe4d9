"""The turboshaft engine of the seed (sec. 3), one element per module.

- :mod:`.thermo` gas properties and isentropic relations
- :mod:`.compressor_stage` velocity triangles, Euler work, incidence and friction losses
- :mod:`.compressor` stage stacking and the compressor duct inertia
- :mod:`.combustor` heat release and the combustor gas (eqs 16-19)
- :mod:`.turbine` flow capacity, blade-speed work, variable stator
- :mod:`.recuperator`, :mod:`.duct`, :mod:`.volume`, :mod:`.shaft`, :mod:`.gearbox`,
  :mod:`.performance`
- :mod:`.assembly` :class:`EngineParameters`, :func:`build_engine`,
  :func:`engine_equations`
- :mod:`.sizing` the design-point calibration that writes ``plants/data/engine.toml``
"""

from .assembly import (
    HPC_AXIAL_STAGES,
    LPC_STAGES,
    EngineParameters,
    build_engine,
    engine_equations,
)

__all__ = ["EngineParameters", "build_engine", "engine_equations", "register_plants",
           "LPC_STAGES", "HPC_AXIAL_STAGES"]


def register_plants(register) -> None:
    """Register the engine plant."""
    register("engine", "free-power-turbine turboshaft engine (seed sec. 3)",
             EngineParameters, build_engine, "engine.toml")
