"""Exceptions of the plants stage, and the base of every turboctl error.

Each later stage defines its own errors in its ``errors`` module (``linearize.errors``,
``design.errors``, ``validation.errors``), all subclasses of :class:`TurboctlError`, so
that the command line can turn any of them into one line and exit status 2. Each
subclasses the builtin that fits, python-control style, so ``except ValueError`` still
catches a bad parameter.
"""

__all__ = [
    "TurboctlError",
    "ParameterError",
    "UnknownPlantError",
    "SignalError",
    "SimulationError",
    "SteadyStateError",
    "ArgumentTypeError",
    "ExportError",
]


class TurboctlError(Exception):
    """Base class of every error turboctl raises on purpose."""


class ParameterError(TurboctlError, ValueError):
    """A parameter file or override is wrong: unknown key, wrong unit, out of range."""


class UnknownPlantError(TurboctlError, KeyError):
    """A plant name that is not registered."""

    def __str__(self):  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class SignalError(TurboctlError, ValueError):
    """An unknown state, input or output name, or a signal of the wrong shape or value."""


class SimulationError(TurboctlError, RuntimeError):
    """The integrator failed; the message gives the time reached and the state there."""


class SteadyStateError(TurboctlError, RuntimeError):
    """A plant's nominal steady state (the Newton solve of ``plant.nominal_state()``) did
    not converge; :class:`linearize.errors.TrimError` subclasses it."""


class ArgumentTypeError(TurboctlError, TypeError):
    """An argument of the Python API of the wrong type (a list where a name is expected,
    a number where a mapping is); the message names the argument and what it takes."""


class ExportError(TurboctlError, RuntimeError):
    """An export could not be written: an unwritable or wrong target, no C compiler, a
    compilation that failed; the message names the target or the tool."""
