"""The health verdict of a run: 'ok' or 'degraded', with its reasons. No ROS import.

A degraded run looks like a good one in its figures (fuel, pressures, cycle time) unless its
health is judged: a loaded machine overruns the plant's ticks, loses messages, lets the
commanders' watchdogs expire and the bridge's command streams time out. :class:`Health` reads
the nodes' ``diagnostics`` (live in ``mwm-graph`` through :mod:`mwm_bringup.monitor`, or from a
recording in ``mwm-analyze``) and judges them against :data:`BOUNDS`, the one table of the
criteria and their limits (the README table is generated from it: :func:`markdown_table`).

Counters are cumulative in the nodes; the verdict takes each node's last diagnostics sent at
least :data:`END_MARGIN_S` before the end of the run (the driver's or the ECU's exit, or the
last state of a recording): the end itself stops the commanders, and its timeouts are no
degradation. A bound given as a share is that share of the machine states the plant published
(``states_published``; for ``state_gaps`` of the states recorded), rounded up (a short run may
have one); the real-time factor is the
plant's machine time over wall time between its first and its last diagnostics (at least 2 s
apart), in real time only.

Exit codes of ``mwm-graph`` and ``mwm-analyze``: 0 ok, :data:`EXIT_DEGRADED` (3) degraded,
1 a failed run (a node failed, a timeout), 2 a user error.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

EXIT_DEGRADED = 3
END_MARGIN_S = 1.5
MIN_RTF_SPAN_S = 2.0
OK, DEGRADED = "ok", "degraded"


@dataclass(frozen=True)
class Bound:
    """One criterion: ``limit`` is the most allowed (a count, or with ``share`` a share of the
    states published); for ``real_time_factor`` the largest deviation from 1."""

    key: str
    what: str
    limit: float
    share: bool = False
    real_time: bool = True  # judged in real-time runs
    lockstep: bool = True  # judged in lockstep runs

    def allowed(self, states: int) -> float:
        return math.ceil(self.limit * states - 1e-9) if self.share else self.limit

    def limit_text(self) -> str:
        if self.key == "real_time_factor":
            return f"1 +- {self.limit:g}"
        if self.share:
            return f"{100 * self.limit:g} % of the states"
        return f"{self.limit:g}"


BOUNDS: tuple[Bound, ...] = (
    Bound(
        "overruns",
        "plant ticks later than 1.5 periods (plant diagnostics `overruns`)",
        0.01,
        share=True,
        lockstep=False,
    ),
    Bound(
        "messages_lost",
        "messages lost before a node's callback (DDS queues; every node's `*_lost` / `*.lost` "
        "counters, from publication sequence numbers); in lockstep a lost message is asked for "
        "again and the run stays exact, what the recording lost counts as `state_gaps`",
        0.001,
        share=True,
        lockstep=False,
    ),
    Bound(
        "state_gaps",
        "gaps in machine time between recorded states, longer than 1.5 ticks (recordings)",
        0.005,
        share=True,
    ),
    Bound(
        "states_missing",
        "states missing in the gaps between recorded states (a gap's machine time over the tick, "
        "less one; recordings): a few long gaps lose more than many short ones",
        0.005,
        share=True,
    ),
    Bound(
        "watchdog_timeouts",
        "plant command watchdog expiries: no valid actuator_command for command_timeout_s "
        "(plant `command_timeouts`)",
        0,
    ),
    Bound(
        "lockstep_timeouts",
        "lockstep ticks that went on without an answer (plant `lockstep_timeouts`)",
        0,
        real_time=False,
    ),
    Bound(
        "bridge_command_timeouts",
        "ECU command streams (TSC1, HCMD1, TC1, HCMD2) that timed out in the CAN bridge "
        "(`<PGN>.timeouts`)",
        0,
    ),
    Bound(
        "bridge_frames_dropped",
        "CAN frames the bridge lost at the bus (`can bus`: `rx_kernel_dropped`, the kernel's "
        "receive drops on SocketCAN; `tx_dropped_full`, transmit queue full; `tx_dropped_down`, "
        "bus lost) and bus losses (`bus_lost`)",
        0,
    ),
    Bound(
        "bridge_tx_late",
        "periodic CAN frames the bridge sent more than a period late (its timer thread starved; "
        "`transmit schedule` `tx_late`)",
        0.01,
        share=True,
        lockstep=False,
    ),
    Bound(
        "controller_input_timeouts",
        "operator_input timeouts of the controller (`operator_input_timeout` turning True)",
        0,
    ),
    Bound(
        "real_time_factor",
        "machine time over wall time of the run (plant `sim_time_s` between its diagnostics)",
        0.05,
        lockstep=False,
    ),
)
_BY_KEY = {b.key: b for b in BOUNDS}
# the bridge's `can bus` counters summed in bridge_frames_dropped
_BUS_DROPS = ("rx_kernel_dropped", "tx_dropped_full", "tx_dropped_down", "bus_lost")


def _int(values: Mapping[str, str], key: str) -> int:
    try:
        return int(float(values.get(key, "0")))
    except ValueError:
        return 0


@dataclass
class _Sample:
    wall: float
    values: dict[str, str]


@dataclass
class Health:
    """Collects diagnostics (:meth:`add`) and judges them (:meth:`verdict`)."""

    lockstep: bool
    samples: dict[str, list[_Sample]] = field(default_factory=dict)  # status name -> samples
    state_gaps: int | None = None  # from a recording; None live
    states_missing: int | None = None  # the states those gaps lack; None live
    recorded_states: int = 0  # the states of a recording: the base of state_gaps

    def add(self, wall: float, name: str, values: Mapping[str, str]) -> None:
        """One DiagnosticStatus (its name and key/values) received at wall time ``wall`` [s]."""
        self.samples.setdefault(name, []).append(_Sample(wall, dict(values)))

    def add_statuses(self, wall: float, statuses: Iterable[tuple[str, Mapping[str, str]]]) -> None:
        for name, values in statuses:
            self.add(wall, name, values)

    def figures(self, end: float | None = None) -> dict[str, Any]:
        """The measured value of every criterion (None: not measured), and ``states``."""
        cut = math.inf if end is None else end - END_MARGIN_S
        last: dict[str, dict[str, str]] = {}
        plant: list[_Sample] = []
        input_timeouts = 0
        for name, samples in self.samples.items():
            kept = [s for s in samples if s.wall <= cut] or samples[:1]
            last[name] = kept[-1].values
            if name.endswith(": plant"):
                plant = kept
            if name.endswith(": HST controller"):
                before = "True"  # a controller before its first operator input is no timeout
                for s in kept:
                    now = s.values.get("operator_input_timeout", "False")
                    if now == "True" and before == "False":
                        input_timeouts += 1
                    # "True"/"False", or the count of operator inputs received (the
                    # controller's per-topic counter has the same key): any input yet
                    if s.values.get("operator_input_received", "False") not in ("False", "0"):
                        before = now
        pv = plant[-1].values if plant else {}
        lost = 0
        bridge = 0
        tx_late = 0
        bus = 0
        for name, values in last.items():
            if name.endswith(": transmit schedule"):
                tx_late += _int(values, "tx_late")
            if name.endswith(": can bus"):
                for k in _BUS_DROPS:
                    bus += _int(values, k)  # "n/a" (the hub: no kernel counter) counts 0
            for k in values:
                if k.endswith("_lost") or k.endswith(".lost"):
                    lost += _int(values, k)
                if k.endswith(".timeouts") and f"{k[: -len('.timeouts')]}.timeout_ms" in values:
                    bridge += _int(values, k)
        rtf = None
        if len(plant) >= 2 and plant[-1].wall - plant[0].wall >= MIN_RTF_SPAN_S:
            d_sim = float(plant[-1].values.get("sim_time_s", 0)) - float(
                plant[0].values.get("sim_time_s", 0)
            )
            rtf = d_sim / (plant[-1].wall - plant[0].wall)
        has_plant = bool(plant)
        return {
            "states": _int(pv, "states_published") or self.recorded_states,
            "recorded_states": self.recorded_states,
            "overruns": _int(pv, "overruns") if has_plant else None,
            "messages_lost": lost if last else None,
            "state_gaps": self.state_gaps,
            "states_missing": self.states_missing,
            "watchdog_timeouts": _int(pv, "command_timeouts") if has_plant else None,
            "lockstep_timeouts": _int(pv, "lockstep_timeouts") if has_plant else None,
            "bridge_command_timeouts": bridge
            if any(n.endswith(": command timeout") for n in last)
            else None,
            "bridge_frames_dropped": bus if any(n.endswith(": can bus") for n in last) else None,
            "bridge_tx_late": tx_late
            if any(n.endswith(": transmit schedule") for n in last)
            else None,
            "controller_input_timeouts": input_timeouts
            if any(n.endswith(": HST controller") for n in last)
            else None,
            "real_time_factor": None if rtf is None else round(rtf, 4),
        }

    def verdict(self, end: float | None = None) -> dict[str, Any]:
        """``{"verdict": "ok" | "degraded", "reasons": [...], "criteria": {...}, ...}``."""
        return judge(self.figures(end), self.lockstep)


def judge(fig: Mapping[str, Any], lockstep: bool) -> dict[str, Any]:
    """The verdict of measured figures (:meth:`Health.figures`) against :data:`BOUNDS`."""
    states = int(fig.get("states") or 0)
    reasons: list[str] = []
    criteria: dict[str, Any] = {}
    for b in BOUNDS:
        applies = b.lockstep if lockstep else b.real_time
        value = fig.get(b.key)
        if not applies or value is None:
            criteria[b.key] = {"value": value, "limit": b.limit_text(), "judged": False}
            continue
        if b.key == "real_time_factor":
            ok = abs(value - 1.0) <= b.limit
            text = f"real-time factor {value:.3f} outside {b.limit_text()}"
        else:
            # gaps between recorded states: a share of the recorded states
            recorded = b.key in ("state_gaps", "states_missing")
            base = int(fig.get("recorded_states") or states) if recorded else states
            allowed = b.allowed(base)
            ok = value <= allowed
            of = f" ({b.limit_text()} = {allowed:g} of {base})" if b.share else ""
            text = f"{b.key.replace('_', ' ')} {value:g} > {allowed:g}{of}"
        criteria[b.key] = {"value": value, "limit": b.limit_text(), "judged": True, "ok": ok}
        if not ok:
            reasons.append(text)
    return {
        "verdict": DEGRADED if reasons else OK,
        "reasons": reasons,
        "mode": "lockstep" if lockstep else "real time",
        "states": states,
        "criteria": criteria,
    }


def exit_code(verdict: Mapping[str, Any]) -> int:
    return EXIT_DEGRADED if verdict.get("verdict") == DEGRADED else 0


def format_verdict(v: Mapping[str, Any]) -> str:
    """One line: ``health ok (real time: ...)`` or ``health DEGRADED: reason; reason``."""
    if v["verdict"] == OK:
        judged = [f"{k} {c['value']:g}" for k, c in v["criteria"].items() if c.get("judged")]
        return f"health ok ({v['mode']}: {', '.join(judged)})"
    return f"health DEGRADED ({v['mode']}): " + "; ".join(v["reasons"])


def markdown_table() -> str:
    """:data:`BOUNDS` as a Markdown table (README)."""
    rows = [
        "| criterion | what | limit | real time | lockstep |",
        "|---|---|---|---|---|",
    ]
    for b in BOUNDS:
        yes = ("judged", "-")
        rows.append(
            f"| `{b.key}` | {b.what} | {b.limit_text()} | {yes[0 if b.real_time else 1]} "
            f"| {yes[0 if b.lockstep else 1]} |"
        )
    return "\n".join(rows)
