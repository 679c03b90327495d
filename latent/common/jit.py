"""The one place compiled code gets its decorator: numba's ``njit``, with an on-disk cache that can
never serve stale machine code.

Numba keys a cached function on its own source file only, so editing a helper in another file
(an agent module the runner's loop inlines, a constant in :mod:`latent.common.constants`) would
leave the old compiled loop in use. Here the cache folder is named by a hash of every source file
the compiled code can depend on (the static import closure of :mod:`latent.run.compiled`, which
imports the loop and every agent family: :mod:`latent.common.closure`), so any edit there compiles
afresh and an unchanged tree loads from the cache.
It is ``latent/__pycache__/numba-<hash>`` beside the package, or, where the package folder is not
writable, ``$XDG_CACHE_HOME/latent-numba/<hash>``. A ``NUMBA_CACHE_DIR`` set by the user is left
alone (their choice, their staleness).
"""

from __future__ import annotations

import hashlib
import os
from functools import cache
from pathlib import Path

import numba
from numba import njit

from latent.common.closure import import_closure

__all__ = ["njit", "source_hash"]

_PACKAGE = Path(__file__).resolve().parents[1]
COMPILED_ROOT = "latent.run.compiled"  # imports the loop and every agent family


@cache
def source_hash() -> str:
    """SHA-256 (16 hex digits) of numba's version and the sources compiled code may depend on."""
    h = hashlib.sha256(numba.__version__.encode())
    for path in import_closure([COMPILED_ROOT], packages=("latent",), roots={"latent": _PACKAGE.parent}):
        h.update(path.relative_to(_PACKAGE).as_posix().encode() + b"\0" + path.read_bytes())
    return h.hexdigest()[:16]


def _cache_folder() -> Path:
    name = f"numba-{source_hash()}"
    local = _PACKAGE / "__pycache__"
    if os.access(_PACKAGE, os.W_OK) and (not local.exists() or os.access(local, os.W_OK)):
        return local / name
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "latent-numba" / source_hash()


if not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = str(_cache_folder())
