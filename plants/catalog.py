"""The shipped plants. Each plant module exposes ``register_plants(register)``; a new
plant module adds its name to :data:`PLANT_MODULES`."""

import importlib

from .registry import register

PLANT_MODULES = ["plants.ehsa", "plants.fcu", "plants.engine", "plants.turboshaft"]

for _name in PLANT_MODULES:
    importlib.import_module(_name).register_plants(register)
