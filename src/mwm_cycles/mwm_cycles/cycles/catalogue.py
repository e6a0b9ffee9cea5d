"""The thesis' test catalogue (chapter 6) among the shipped scenarios, in the thesis' order, and
the two drive modes each runs in: what the catalogue tests and the benchmark run."""

from __future__ import annotations

CATALOGUE: tuple[str, ...] = (
    "kick_down",
    "accel_decel",
    "max_speed",
    "tinker_fwd_rev",
    "mode_a_1500",
    "mode_a_1800",
    "mode_a_2000",
    "mode_a_2200",
    "mode_b",
)
MODES: tuple[str, ...] = ("normal", "optimal")
