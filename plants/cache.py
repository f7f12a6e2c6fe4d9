"""turboctl's disk cache folder, without importing anything heavy.

``$TURBOCTL_CACHE``, else ``$XDG_CACHE_HOME/turboctl``, else ``~/.cache/turboctl``: the
compiled CasADi functions (:mod:`plants.compiled`) and pint's parsed unit definitions
(:mod:`plants.units`) live there.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["cache_folder"]


def cache_folder() -> Path:
    """The cache folder (not created here; each user creates what it writes)."""
    env = os.environ.get("TURBOCTL_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "turboctl"
