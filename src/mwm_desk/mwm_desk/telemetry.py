"""What the desk shows, gathered from the graph's messages (no ROS).

The node hands every message over as it came (:meth:`add`, from its ROS thread: an rclpy
message or an ``mwm_common.messages`` dataclass, which have the same field names; it is read
only when sampled, so a message costs the callback nothing more) and every diagnostics status
as (name, level, message, values) (:meth:`add_status`); the page reads copies
(:meth:`values`, :meth:`plot_data`, :meth:`history`) from its own thread.

- the latest message of each topic (the live values);
- the plotted signals sampled at ``rate_hz`` of machine time over the last ``window_s`` (the
  scrolling plots), in display units;
- the whole run's velocity, distance, fuel used and engine speed at :data:`HISTORY_HZ`
  (the plot of the current run against a reference run);
- each node's last diagnostics level and message, and the run's health figures
  (``mwm_bringup.health.Health``: real-time factor, overruns, watchdog and command timeouts).
"""

from __future__ import annotations

import bisect
import threading
import time
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from mwm_bringup.health import Health

from .catalogue import PLOTS, PLOTTED, PRIMARY, TOPICS, values_of

HISTORY_HZ = 2.0
HISTORY_KEYS = ("velocity", "distance", "fuel_used", "engine_speed")
LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}
MAX_DIAG_SAMPLES = 600  # per status name kept for the health figures (10 min at 1 Hz)


@dataclass
class NodeStatus:
    name: str
    level: int
    message: str
    wall: float


@dataclass
class Telemetry:
    window_s: float = 30.0
    rate_hz: float = 10.0
    lockstep: bool = False
    latest: dict[str, Any] = field(default_factory=dict)
    statuses: dict[str, NodeStatus] = field(default_factory=dict)
    received: dict[str, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._lock = threading.Lock()
        n = int(round(self.window_s * self.rate_hz)) + 1
        self._t: deque[float] = deque(maxlen=n)
        self._series: dict[str, deque[float | None]] = {s.key: deque(maxlen=n) for s in PLOTTED}
        self._next_sample = -1.0
        self._history: dict[str, list[float]] = {k: [] for k in ("t", *HISTORY_KEYS)}
        self._next_history = -1.0
        self.health = Health(lockstep=self.lockstep)
        self.latest = {t: None for t in TOPICS}
        self.received = dict.fromkeys(TOPICS, 0)

    # ------------------------------------------------------------------ input
    def add(self, topic: str, msg: Any) -> None:
        """The latest message of ``topic``; a MachineState is sampled into the plots when it
        is ``1 / rate_hz`` of machine time after the last sample (a full-rate stream)."""
        with self._lock:
            self._take(topic, msg)
            if topic == PRIMARY:
                self._sample(float(msg.sim_time), grid=True)

    def update(self, latest: Mapping[str, Any]) -> None:
        """The latest message of each topic in ``latest`` at once, and one sample of the plots
        (the caller calls this ``rate_hz`` times a second: desk_node's timer); a machine state
        with the machine time of the last sample is not sampled again."""
        with self._lock:
            for topic, msg in latest.items():
                self._take(topic, msg)
            state = latest.get(PRIMARY)
            if state is not None:
                self._sample(float(state.sim_time), grid=False)

    def _take(self, topic: str, msg: Any) -> None:
        self.latest[topic] = msg
        self.received[topic] = self.received.get(topic, 0) + 1

    def _sample(self, t: float, grid: bool) -> None:
        msg = self.latest[PRIMARY]
        if t < self._next_sample - 1.0 / self.rate_hz:  # machine time went back: a reset
            self._t.clear()
            for d in self._series.values():
                d.clear()
            self._history = {k: [] for k in self._history}
            self._next_sample = self._next_history = -1.0
        last = self._t[-1] if self._t else None
        if (t >= self._next_sample) if grid else (t != last):
            self._next_sample = max(t, self._next_sample) + 1.0 / self.rate_hz - 1e-9
            self._t.append(t)
            for s in PLOTTED:
                m = self.latest.get(s.topic)
                self._series[s.key].append(
                    None if m is None else round(s.display(getattr(m, s.field)), 4)
                )
        if t >= self._next_history:
            self._next_history = max(t, self._next_history) + 1.0 / HISTORY_HZ - 1e-9
            self._history["t"].append(t)
            for k in HISTORY_KEYS:
                self._history[k].append(float(getattr(msg, k)))

    def add_status(
        self, name: str, level: int, message: str, values: Mapping[str, str], wall: float
    ) -> None:
        with self._lock:
            self.statuses[name] = NodeStatus(name, int(level), message, wall)
            self.health.add(wall, name, values)
            samples = self.health.samples[name]
            if len(samples) > MAX_DIAG_SAMPLES:
                del samples[: len(samples) - MAX_DIAG_SAMPLES]

    # ------------------------------------------------------------------ output
    def values(self) -> dict[str, Any]:
        with self._lock:
            return values_of(self.latest)

    def plot_data(self, title: str) -> list[list[float | None]]:
        """uPlot's data of one plot: [machine times, series...] over the window."""
        with self._lock:
            return [list(self._t), *(list(self._series[s.key]) for s in PLOTS[title])]

    def plot_since(self, title: str, after: float | None) -> list[list[float | None]]:
        """The samples of one plot later than machine time ``after`` (all of them after a
        reset: machine time went back below ``after``): what a page appends to its plot."""
        with self._lock:
            ts = list(self._t)
            k = 0
            if after is not None and ts and ts[-1] >= after:
                k = bisect.bisect_right(ts, after)
            times: list[float | None] = list(ts[k:])
            return [times, *(list(self._series[s.key])[k:] for s in PLOTS[title])]

    def history(self) -> dict[str, list[float]]:
        with self._lock:
            return {k: list(v) for k, v in self._history.items()}

    def node_levels(self, now: float | None = None, stale_s: float = 5.0) -> list[NodeStatus]:
        """Each status's last level (STALE, 3, when none came for ``stale_s``)."""
        now = time.monotonic() if now is None else now
        with self._lock:
            out = []
            for st in sorted(self.statuses.values(), key=lambda s: s.name):
                if now - st.wall > stale_s:
                    st = NodeStatus(
                        st.name, 3, f"no diagnostics for {now - st.wall:.0f} s", st.wall
                    )
                out.append(st)
            return out

    def health_figures(self) -> dict[str, Any]:
        with self._lock:
            return self.health.verdict()
