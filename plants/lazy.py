"""Packages whose public names load their modules on first use (PEP 562), so that the
command line's parser imports neither CasADi nor numpy nor pint."""

from __future__ import annotations

from collections.abc import Mapping
from importlib import import_module

__all__ = ["lazy_exports"]


def lazy_exports(package: str, table: Mapping[str, str | None], namespace: dict):
    """``(__getattr__, __dir__)`` for ``package``: ``table`` maps each public name to the
    submodule that defines it (``None``: the name is itself a submodule); a name is
    imported on first use and kept in the package's ``namespace`` (its ``globals()``)."""

    def __getattr__(name):
        if name in table:
            module = table[name]
            value = (import_module(f"{package}.{name}") if module is None
                     else getattr(import_module(f"{package}.{module}"), name))
            namespace[name] = value
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted(set(namespace) | set(table))

    return __getattr__, __dir__
