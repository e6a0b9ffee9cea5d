"""The reference run the desk plots the current run against (no ROS).

A result folder of ``mwm-sim run``, ``mwm-analyze`` or ``run_cycle.sh``, found as ``mwm-plot
overlay`` finds it (``mwm_cycles.cycles.plotcli.load_run``): its velocity over distance, at most
:data:`REFERENCE_POINTS` points.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from mwm_common.errors import UserError

REFERENCE_POINTS = 2000


@dataclass
class Reference:
    """A reference run: its label and velocity [m/s] over distance [m]."""

    label: str
    distance: list[float]
    velocity: list[float]


def load_reference(folder: str) -> Reference:
    """A result folder's velocity over distance; UserError naming what is wrong."""
    from mwm_cycles.cycles.plotcli import load_run

    run = load_run(Path(folder))
    d = [float(x) for x in run.columns.get("distance", [])]
    v = [float(x) for x in run.columns.get("velocity", [])]
    if not d or len(d) != len(v):
        raise UserError(f"{folder}: its time series has no distance and velocity columns")
    step = max(1, -(-len(d) // REFERENCE_POINTS))
    return Reference(f"{folder}: {run.label}", d[::step], v[::step])
