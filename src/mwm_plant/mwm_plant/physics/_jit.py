"""numba decorators with a pure-Python fallback (set MWM_NO_JIT=1 or NUMBA_DISABLE_JIT=1).

Compiled kernels are cached on disk. numba keys a cache entry on the file of the decorated
function only, so an edit in a module the kernel calls (tyre.py, hst.py, ...) would leave a
stale kernel in the cache. The cache directory is therefore named after a hash of all the
physics sources: ``$MWM_NUMBA_CACHE`` (default ``~/.cache/mwm_plant/numba``) ``/<hash>``.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar, cast

F = TypeVar("F", bound=Callable[..., Any])

try:  # pragma: no cover - exercised implicitly
    if os.environ.get("MWM_NO_JIT") == "1":
        raise ImportError("disabled by MWM_NO_JIT")
    import numba

    _src = Path(__file__).resolve().parent
    _digest = hashlib.sha256()
    for _f in sorted(_src.glob("*.py")):
        _digest.update(_f.name.encode() + _f.read_bytes())
    _base = os.environ.get("MWM_NUMBA_CACHE") or str(Path.home() / ".cache" / "mwm_plant" / "numba")
    numba.config.CACHE_DIR = str(Path(_base) / _digest.hexdigest()[:16])  # type: ignore[attr-defined]

    def njit(fn: F) -> F:
        return cast(F, numba.njit(cache=True, nogil=True)(fn))

    def njit_parallel(fn: F) -> F:
        return cast(F, numba.njit(cache=True, nogil=True, parallel=True)(fn))

    prange: Any = numba.prange
    JIT = True
except ImportError:  # pragma: no cover

    def njit(fn: F) -> F:
        return fn

    njit_parallel = njit
    prange = range
    JIT = False
