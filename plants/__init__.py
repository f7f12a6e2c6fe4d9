"""turboctl plants: nonlinear physics, written once in CasADi.

>>> import plants
>>> igv = plants.load("igv")
>>> igv.state_names[:3]
['solenoid_force', 'core_position', 'core_velocity']

The names below load their modules on first use (PEP 562): ``import plants`` (and any
``plants.errors``, ``plants.units`` or ``plants.limits`` the command line's parser needs)
imports neither CasADi nor numpy nor pint, so ``turboctl --help`` stays instant.
"""

from importlib import import_module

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


def __getattr__(name):
    if name in _LAZY:
        module = _LAZY[name]
        value = (import_module(f"{__name__}.{name}") if module is None
                 else getattr(import_module(f"{__name__}.{module}"), name))
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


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
