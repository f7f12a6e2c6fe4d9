"""turboctl stage: linearize — operating-point specs and trim, exact linearization,
model sets over grids, static characteristics.

The names below load their modules on first use (PEP 562): ``from linearize import
trim`` imports the trim (CasADi, scipy.optimize) without python-control and its
plotting stack, which only the linear models need.
"""

import sys
import types

from plants.lazy import lazy_exports

_LAZY = {
    "jacobians": "linear",
    "linearize": "linear",
    "minimal_realization": "linear",
    "remove_states": "linear",
    "ModelSet": "model_set",
    "model_set": "model_set",
    "text_progress": "model_set",
    "OperatingPoint": "operating_point",
    "ReductionReport": "reduction",
    "reduce_model": "reduction",
    "OperatingPointSpec": "spec",
    "StaticCharacteristic": "static",
    "static_characteristic": "static",
    "balancing_inputs": "trim",
    "deliver_flow": "trim",
    "ground_idle": "trim",
    "hold_stroke": "trim",
    "match_outputs": "trim",
    "nominal_operating_point": "trim",
    "operating_point_at": "trim",
    "output_power": "trim",
    "solve_spec": "trim",
    "trim": "trim",
}


#: names that are a function here and a module of the same name (``linearize.trim``)
_FUNCTIONS_OVER_MODULES = frozenset({"trim", "model_set"})


class _Package(types.ModuleType):
    """This package's module type: the import system sets each submodule it loads as an
    attribute of the package (``linearize.trim`` = the module); for the names that are
    also functions the package keeps the function, as it did when it imported them
    eagerly (the module stays in ``sys.modules``)."""

    def __setattr__(self, name, value):
        if name in _FUNCTIONS_OVER_MODULES and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())


__all__ = [
    "balancing_inputs",
    "ModelSet",
    "StaticCharacteristic",
    "model_set",
    "static_characteristic",
    "text_progress",
    "ReductionReport",
    "jacobians",
    "linearize",
    "minimal_realization",
    "reduce_model",
    "remove_states",
    "OperatingPoint",
    "OperatingPointSpec",
    "deliver_flow",
    "ground_idle",
    "hold_stroke",
    "match_outputs",
    "nominal_operating_point",
    "operating_point_at",
    "output_power",
    "solve_spec",
    "trim",
]
