"""Helpers shared by the mwm_plant tests (not a conftest: its name must be unique)."""

from __future__ import annotations

import math

RPM = math.pi / 30.0


def edc_current(ratio: float) -> float:
    """EDC current for a pump displacement ratio 0..1 (Table 5.1: 350 .. 820 mA)."""
    return 0.350 + ratio * (0.820 - 0.350)


def d8_current(ratio: float, zmin: float = 0.4) -> float:
    """D8 current for a motor displacement ratio zmin..1 (Table 5.2: 320 mA = max .. 594 = min)."""
    return 0.320 + (1.0 - ratio) / (1.0 - zmin) * (0.594 - 0.320)
