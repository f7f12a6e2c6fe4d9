"""The shipped plants. Each plant module exposes ``register_plants(register)``; a new
plant module adds its name to :data:`PLANT_MODULES`."""

import importlib
import importlib.util

from .registry import register

PLANT_MODULES = ["plants.ehsa", "plants.fcu", "plants.engine", "plants.turboshaft"]

for _name in PLANT_MODULES:
    if importlib.util.find_spec(_name) is not None:
        _module = importlib.import_module(_name)
        if hasattr(_module, "register_plants"):
            _module.register_plants(register)
