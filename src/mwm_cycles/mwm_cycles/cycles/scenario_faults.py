"""The ``faults:`` list of a scenario: faults by time, path position or trigger.

Plain Python, no ROS import. Each entry becomes an ``mwm_common.faults.ScheduledFault``; the
driver (``driver_node``) and the offline runner evaluate them as one
``mwm_common.faults.Schedule`` on the state they answer (:func:`environment_with_faults`) and
send the active set in ``WorkEnvironment.faults``; the plant applies it (README "Fault
injection"). Keys (:data:`FAULT_KEYS`):

.. code-block:: yaml

    faults:
      - {fault: edc_a.open, from_s: 5, to_s: 8}              # time window [s since the start]
      - {fault: leakage.factor, value: 5, from_m: 20}        # path window [m driven]
      - fault: engine_speed.not_available                    # a trigger
        when: {signal: velocity, above: 1.5}
        duration_s: 2

Times are seconds since the scenario start, positions the path driven since the start (the
driver's ``distance`` at its first step subtracted). An entry with no window and no trigger is
active from the start.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import fields, replace
from typing import Any

from mwm_common.faults import (
    FaultError,
    Schedule,
    ScheduledFault,
    Trigger,
    make_fault,
    mode_of,
)
from mwm_common.messages import MachineState, WorkEnvironment

FAULT_KEYS: dict[str, str] = {
    "name": "label of the fault (default 'fault N')",
    "fault": "TARGET.MODE from the catalogue (README 'Fault injection'), e.g. edc_a.open; "
    "'TARGET.MODE=VALUE' is accepted too",
    "value": "VALUE of the mode in SI units (default: the catalogue's); not with modes "
    "without a value",
    "from_s": "[s] machine time since the start where the fault starts",
    "to_s": "[s] where it ends (default: never)",
    "from_m": "[m] or: path position (driven since the start) where it starts",
    "to_m": "[m] path position where it ends (default: never)",
    "when": "or: {signal: <MachineState field>, above: X | below: X}: starts the first time "
    "the condition holds",
    "duration_s": "[s] the fault ends this long after its start (any start; default: never)",
}
WHEN_KEYS = ("signal", "above", "below")

# the MachineState fields a trigger can watch (numbers and flags)
SIGNALS: tuple[str, ...] = tuple(
    f.name
    for f in fields(MachineState)
    if str(f.type) in ("float", "int", "bool") and f.name != "stamp_ns"
)


def parse_faults_list(ctx: Any, top: Any) -> tuple[ScheduledFault, ...]:
    """The ``faults`` entry of a scenario (``ctx``: scenario._Ctx, ``top``: its LDict)."""
    if "faults" not in top or top["faults"] is None:
        return ()
    items = top["faults"]
    if not isinstance(items, list):
        raise ctx.fail(top, "faults", "'faults' must be a list of mappings")
    lines = getattr(items, "lines", [])
    out = []
    for i, item in enumerate(items):
        where = (getattr(items, "source", ctx.source), lines[i] if i < len(lines) else 0)
        d = ctx.mapping(item, where, f"fault {i + 1}")
        out.append(_entry(ctx, d, i))
    return tuple(out)


def _entry(ctx: Any, d: Any, i: int) -> ScheduledFault:
    what = f"fault {i + 1}"
    ctx.known(d, FAULT_KEYS, what)
    if "fault" not in d:
        raise ctx.fail(d, None, f"{what}: missing key 'fault' (TARGET.MODE, e.g. edc_a.open)")
    text = ctx.text(d, "fault", "").strip()
    name, eq, inline = text.partition("=")
    target, _, mode = name.strip().rpartition(".")
    try:
        if not target:
            raise FaultError(f"'{text}' is not TARGET.MODE (e.g. edc_a.open)")
        m = mode_of(target, mode)
        value: float | None = None
        if eq:
            if "value" in d:
                raise FaultError("give the value in 'fault' (=VALUE) or in 'value', not both")
            try:
                value = float(inline)
            except ValueError:
                raise FaultError(f"value '{inline.strip()}' is not a number") from None
        elif "value" in d:
            if not m.takes_value:
                raise FaultError(f"'{name}' takes no value")
            value = ctx.number(d, "value", None)
        fault = make_fault(target, mode, value)
    except FaultError as exc:
        key = "value" if "value" in d and "takes no value" in str(exc) else "fault"
        raise ctx.fail(d, key, f"{what}: {exc}") from None
    time_w = "from_s" in d or "to_s" in d
    path_w = "from_m" in d or "to_m" in d
    trig = "when" in d
    if time_w + path_w + trig > 1:
        raise ctx.fail(
            d,
            None,
            f"{what}: give one start: a time window (from_s/to_s), a path window "
            "(from_m/to_m) or a trigger (when)",
        )
    duration = ctx.number(d, "duration_s", math.inf, 0.0, math.inf, lo_open=True)
    label = ctx.text(d, "name", f"fault {i + 1}")
    if trig:
        return ScheduledFault(
            label, fault, "trigger", duration_s=duration, trigger=_when(ctx, d, what), line=d.line
        )
    basis, (a, b) = ("path", ("from_m", "to_m")) if path_w else ("time", ("from_s", "to_s"))
    start = ctx.number(d, a, 0.0, 0.0, 1.0e7)
    end = ctx.number(d, b, math.inf, 0.0, math.inf) if b in d else math.inf
    if end <= start:
        raise ctx.fail(d, b, f"{what}: '{b}' ({end:g}) must be after '{a}' ({start:g})")
    return ScheduledFault(label, fault, basis, start, end, duration, line=d.line)


def _when(ctx: Any, d: Any, what: str) -> Trigger:
    w = ctx.mapping(d["when"], d.where("when"), f"{what}: 'when'")
    ctx.known(w, dict.fromkeys(WHEN_KEYS, ""), f"{what}: 'when'")
    signal = ctx.text(w, "signal", "")
    if signal not in SIGNALS:
        raise ctx.fail(
            w,
            "signal" if "signal" in w else None,
            f"{what}: 'when' needs 'signal', a MachineState field (one of: {', '.join(SIGNALS)})"
            + (f", got '{signal}'" if signal else ""),
        )
    if ("above" in w) == ("below" in w):
        raise ctx.fail(w, None, f"{what}: 'when' needs exactly one of 'above' or 'below'")
    above = ctx.number(w, "above", None) if "above" in w else None
    below = ctx.number(w, "below", None) if "below" in w else None
    return Trigger(signal, above, below)


class FaultSchedule:
    """A scenario's fault schedule on the driver's clock (scenario time and path since the
    start): what the driver and the runner put into ``WorkEnvironment.faults``."""

    def __init__(self, faults: tuple[ScheduledFault, ...]) -> None:
        self.schedule = Schedule(faults)
        self.d0: float | None = None

    def environment(
        self, t: float, state: Mapping[str, Any], env: WorkEnvironment
    ) -> WorkEnvironment:
        """``env`` with the faults active at scenario time ``t`` in ``state``."""
        if not self.schedule.faults:
            return env
        if self.d0 is None:
            self.d0 = float(state["distance"])
        view = {**state, "distance": float(state["distance"]) - self.d0}
        text = self.schedule.active(t, view)
        return env if text == env.faults else replace(env, faults=text)


def markdown_keys() -> str:
    """The keys of a ``faults`` entry as a Markdown table (README "Scenario format")."""
    rows = ["| key | meaning |", "|---|---|"]
    rows += [f"| `{k}` | {v} |" for k, v in FAULT_KEYS.items()]
    return "\n".join(rows)
