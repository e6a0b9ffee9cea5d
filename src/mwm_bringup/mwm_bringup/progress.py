"""`mwm-graph`'s progress line while a scenario runs (no ROS import here).

Every :data:`PROGRESS_S` seconds of wall time ``mwm-graph`` prints one line from the scenario
driver's latest diagnostics (``<node>: scenario driver``, 1 Hz; ``src/mwm_cycles/README.md``)::

    mwm-graph: 10 s: machine time 21.3 s (2.1 x real time), segment 2/4 '3 reverse with the
    load' (drive), route 18.4 m

(one line on the console). Before the driver's first step it says what it waits for.

The rate is the machine time gained since the previous line over the wall time between them.
"""

from __future__ import annotations

from collections.abc import Mapping

PROGRESS_S = 5.0  # wall time between two progress lines
DRIVER_STATUS_SUFFIX = ": scenario driver"  # name of the driver's diagnostic status


class ProgressLine:
    """The progress lines of one run: ``line(values, wall_s)`` for the driver's diagnostic values
    (None: none yet) at ``wall_s`` seconds of wall time since the start."""

    def __init__(self) -> None:
        self._prev: tuple[float, float] | None = None  # (wall_s, machine time) of the last line

    def line(self, values: Mapping[str, str] | None, wall_s: float) -> str:
        try:
            machine_s = float((values or {}).get("machine_time_s") or "nan")
        except ValueError:
            machine_s = float("nan")
        if values is None or machine_s != machine_s:  # nothing from the driver yet
            return (
                f"mwm-graph: {wall_s:.0f} s: waiting for the first machine state (the nodes start;"
                " a first run compiles the plant's kernel)"
            )
        text = f"mwm-graph: {wall_s:.0f} s: machine time {machine_s:.1f} s"
        if self._prev is not None and wall_s > self._prev[0]:
            rate = (machine_s - self._prev[1]) / (wall_s - self._prev[0])
            text += f" ({rate:.1f} x real time)"
        self._prev = (wall_s, machine_s)
        seg, n = values.get("segment", ""), values.get("segments", "")
        if seg and n:
            text += f", segment {seg}/{n}"
            if values.get("segment_name"):
                text += f" '{values['segment_name']}'"
            if values.get("phase"):
                text += f" ({values['phase']})"
        if values.get("route_m"):
            text += f", route {values['route_m']} m"
        return text
