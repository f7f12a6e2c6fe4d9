"""turboctl plants: nonlinear physics, written once in CasADi.

>>> import plants
>>> igv = plants.load("igv")
>>> igv.state_names[:3]
['solenoid_force', 'core_position', 'core_velocity']

The names below load their modules on first use (PEP 562): ``import plants`` (and any
``plants.errors``, ``plants.units`` or ``plants.limits`` the command line's parser needs)
imports neither CasADi nor numpy nor pint, so ``turboctl --help`` stays instant.
"""

from .lazy import lazy_exports

#: name -> the module of this package that defines it (``None``: the name is a module)
_LAZY = {
    "elements": None,
    "limits": None,
    "ranges": None,
    "ParameterError": "errors",
    "SignalError": "errors",
    "SimulationError": "errors",
    "SteadyStateError": "errors",
    "TurboctlError": "errors",
    "UnknownPlantError": "errors",
    "ModelBuilder": "model",
    "Plant": "model",
    "Signal": "model",
    "ParameterSet": "parameters",
    "parameter": "parameters",
    "available": "registry",
    "default_parameters": "registry",
    "load": "registry",
}


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())


__all__ = [
    "ModelBuilder",
    "ParameterError",
    "ParameterSet",
    "Plant",
    "Signal",
    "SignalError",
    "SimulationError",
    "SteadyStateError",
    "TurboctlError",
    "UnknownPlantError",
    "available",
    "default_parameters",
    "elements",
    "limits",
    "load",
    "parameter",
    "ranges",
]
