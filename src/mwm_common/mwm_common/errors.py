"""User errors: one console line naming the key or value and what is allowed, exit code 2.

Plain Python (no ROS import): used by the node shells, the command-line tools and the cores.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable
from typing import Any

EXIT_USER_ERROR = 2


class UserError(Exception):
    """A configuration or input error of the user (not a bug): reported as one line, exit 2."""


def check_number(key: str, value: Any, lo: float | None = None, hi: float | None = None) -> float:
    """``value`` as a finite float within [lo, hi], else UserError naming ``key`` and the range."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise UserError(f"{key}: must be a number{_range_text(lo, hi)}, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or (lo is not None and v < lo) or (hi is not None and v > hi):
        raise UserError(f"{key}: {value!r} is out of range{_range_text(lo, hi)}")
    return v


def check_choice(key: str, value: Any, allowed: Iterable[Any]) -> Any:
    """``value`` if it is one of ``allowed``, else UserError listing them."""
    allowed = list(allowed)
    if value not in allowed:
        raise UserError(
            f"{key}: {value!r} is not allowed (allowed: {', '.join(map(str, allowed))})"
        )
    return value


def unknown_keys_message(what: str, unknown: Iterable[str], known: Iterable[str]) -> str:
    """'unknown parameter 'lockstp' (did you mean 'lockstep'?)' for one or several keys."""
    known = sorted(set(known))
    parts = []
    for key in sorted(set(unknown)):
        close = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
        parts.append(f"'{key}'" + (f" (did you mean '{close[0]}'?)" if close else ""))
    noun = what if len(parts) == 1 else what + "s"
    return f"unknown {noun} " + ", ".join(parts)


def _range_text(lo: float | None, hi: float | None) -> str:
    if lo is not None and hi is not None:
        return f" in [{lo:g}, {hi:g}]"
    if lo is not None:
        return f" >= {lo:g}"
    if hi is not None:
        return f" <= {hi:g}"
    return ""
