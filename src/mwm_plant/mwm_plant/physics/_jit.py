"""numba decorators with a pure-Python fallback (set MWM_NO_JIT=1 or NUMBA_DISABLE_JIT=1)."""

from __future__ import annotations

import os
from typing import Any, Callable, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

try:  # pragma: no cover - exercised implicitly
    if os.environ.get("MWM_NO_JIT") == "1":
        raise ImportError("disabled by MWM_NO_JIT")
    import numba

    def njit(fn: F) -> F:
        return numba.njit(cache=True, nogil=True)(fn)  # type: ignore[no-any-return]

    def njit_parallel(fn: F) -> F:
        return numba.njit(cache=True, nogil=True, parallel=True)(fn)  # type: ignore[no-any-return]

    prange: Any = numba.prange
    JIT = True
except ImportError:  # pragma: no cover
    def njit(fn: F) -> F:
        return fn

    njit_parallel = njit
    prange = range
    JIT = False
