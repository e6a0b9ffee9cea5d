"""A node's diagnostics as plain data (no ROS import); `mwm_common.ros_diagnostics` makes the
``diagnostic_msgs/DiagnosticArray`` of it.

    status = Status("driver_node: scenario driver", OK, "ok", {"states": "120"})
    warn = losses.since_last(gaps)  # {"machine_state": 3}: lost since the last report

Levels are those of ``diagnostic_msgs/DiagnosticStatus``. Every node reports per subscribed
topic the messages received and lost before its callback (`topic_counts`, from
`mwm_common.counters.SequenceGaps`) and WARNs while it loses some (`LossReport`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from .counters import SequenceGaps

OK, WARN, ERROR, STALE = 0, 1, 2, 3


@dataclass
class Status:
    """One ``DiagnosticStatus``: name, level, message, key/values (in order), hardware id."""

    name: str
    level: int = OK
    message: str = "ok"
    values: dict[str, str] = field(default_factory=dict)
    hardware_id: str = ""


def topic_counts(gaps: Mapping[str, SequenceGaps], sep: str = ".") -> dict[str, str]:
    """``{topic}{sep}received`` and ``{topic}{sep}lost`` of each topic, as strings."""
    values: dict[str, str] = {}
    for topic, g in gaps.items():
        values[f"{topic}{sep}received"] = str(g.received)
        values[f"{topic}{sep}lost"] = str(g.lost)
    return values


class LossReport:
    """Messages lost per topic since the previous report: what a WARN names."""

    def __init__(self) -> None:
        self._reported: dict[str, int] = {}

    def since_last(self, gaps: Mapping[str, SequenceGaps]) -> dict[str, int]:
        """Topics that lost messages since the last call, with how many; books them."""
        new: dict[str, int] = {}
        for topic, g in gaps.items():
            lost = g.lost - self._reported.get(topic, 0)
            if lost > 0:
                new[topic] = lost
            self._reported[topic] = g.lost
        return new
