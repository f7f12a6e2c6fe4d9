"""One module a command; each has ``register(subparsers)`` setting ``func``.

A new command adds its module name to :data:`COMMANDS`.
"""

COMMANDS = ["params", "simulate", "report", "trim", "linearize", "bode", "step", "static",
            "modelset", "design", "schedule", "compare", "fit", "transient", "export",
            "validate", "robust"]
