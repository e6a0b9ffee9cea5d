"""numba decorators with a pure-Python fallback (set MWM_NO_JIT=1 or NUMBA_DISABLE_JIT=1)."""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any, TypeVar, cast

F = TypeVar("F", bound=Callable[..., Any])

try:  # pragma: no cover - exercised implicitly
    if os.environ.get("MWM_NO_JIT") == "1":
        raise ImportError("disabled by MWM_NO_JIT")
    import numba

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
