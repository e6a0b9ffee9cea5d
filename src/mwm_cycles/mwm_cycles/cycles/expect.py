"""Verdicts: the ``expect:`` list of a scenario, parsed with line numbers and evaluated on a run.

Plain Python, no ROS import. An expectation is a condition on one column of a run's time series
(the offline runner's ``RunResult.columns`` or a recording's, ``mwm_bringup.analysis``) over a
time window that starts at an *anchor* (the start, a fault's start or end, read from the
recorded ``active_faults`` column). The vocabulary is documented key by key in ``ENTRY_KEYS``,
``CONDITIONS`` and ``ANCHORS`` below (and in the package README, "Scenario format"), which the
parser enforces.

Windows (``A`` = the anchor's time, ``E`` = ``until``'s time, else the end of the run; ``for_s``
shortens the window to ``for_s`` seconds after its start):

* no ``within_s`` / ``seen_within_s``: the condition holds at **every** sample in ``[A, E]``
  (``[A, E)`` with ``until``: the anchor's sample is the first after the window);
* ``within_s: D``: the condition **reaches and stays**: it holds from some time
  ``t1 <= A + D`` on, at every sample up to ``E`` (with ``for_s: F``: up to ``t1 + F``);
* ``seen_within_s: D``: the condition holds **at some time**: at one sample or more in
  ``[A, A + D]``.

A failure says what was expected, what was seen, and when::

    pump_displacement_ratio: expected within 0.02 of 0 from 0.5 s after edc_a.open started
    (t = 5.50 s); was 0.31 at t = 5.50 s, reached it at t = 6.10 s
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

from mwm_common.faults import FaultError, parse_fault, parse_faults
from mwm_common.messages import (
    ActuatorCommand,
    ControllerStatus,
    MachineState,
    OperatorInput,
    WorkEnvironment,
)

# ---------------------------------------------------------------------------------------------
# the vocabulary (the parser enforces it; the README documents it)
# ---------------------------------------------------------------------------------------------

ENTRY_KEYS: dict[str, str] = {
    "name": "label of the test step (default: SIGNAL CONDITION)",
    "signal": "column of the time series (MachineState field, op_*, cmd_*, ctl_*, env_*, dtc)",
    "abs": "compare |signal| instead of the signal (default false)",
    "after": "anchor where the window starts (default start; the anchors below)",
    "until": "anchor where the window ends, its sample excluded (default, or when it never "
    "comes: the end of the run)",
    "within_s": "[s] reaches and stays: holds from some time <= anchor + within_s to the end",
    "seen_within_s": "[s] at some time: holds at one sample or more in [anchor, + this]",
    "for_s": "[s] the window lasts this long (from the anchor, or from when it was reached)",
}
CONDITIONS: dict[str, str] = {
    "within": "{of: X | start, tol: T}: |signal - X| <= T (start: its value at the window's start)",
    "below": "X: signal < X",
    "above": "X: signal > X",
    "never_above": "X: signal <= X (at every sample of the window)",
    "never_below": "X: signal >= X (at every sample of the window)",
    "equals": "X (a number or true/false): signal == X",
    "at_rest": "true: |velocity| < operator.standstill_speed_m_s (signal: velocity)",
    "dtc": "{spn: N, fmi: N}: a DM1 active DTC with this SPN and FMI (signal: dtc)",
    "status": "completed | failed | stalled: how the run ended (no signal)",
}
ANCHORS: dict[str, str] = {
    "start": "the start of the run (t of its first sample)",
    "fault_start": "the first sample with any fault active (active_faults not empty)",
    "fault_end": "the first sample after fault_start with no fault active",
    "TARGET.MODE": "the first sample where that fault is active (e.g. edc_a.open)",
    "TARGET.MODE:end": "the first sample after its start where that fault is no longer active",
    "NAME / NAME:end": "the same for the fault the scenario's faults: list names NAME",
}
STATUSES = ("completed", "failed", "stalled")
ALWAYS = ("never_above", "never_below")  # conditions that hold at every sample by definition
DTC_COLUMN = "dtc"  # 'SPN:FMI' of the active DTCs, joined by ';' (recordings with the bus)


def known_columns() -> list[str]:
    """Every numeric or flag column a run's time series has (offline and recorded), plus
    ``dtc`` (text columns, such as ``active_faults``, are no signals)."""
    text = {
        prefix + f.name
        for prefix, cls in (("", MachineState), ("env_", WorkEnvironment))
        for f in dataclasses.fields(cls)
        if f.type in (str, "str")
    }
    cols = (
        ["t"]
        + MachineState.keys(stamp=False)
        + OperatorInput.keys("op_", stamp=False)
        + WorkEnvironment.keys("env_", stamp=False)
        + ActuatorCommand.keys("cmd_", stamp=False)
        + ControllerStatus.keys("ctl_", stamp=False)
        + ["route_s", DTC_COLUMN]
    )
    return [c for c in cols if c not in text]


# ---------------------------------------------------------------------------------------------
# the model
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Expectation:
    name: str
    kind: str  # a key of CONDITIONS
    signal: str  # '' for status
    value: float = 0.0  # the bound; `of` for within
    of_start: bool = False  # within: of the signal's value at the window's start
    tol: float = 0.0
    spn: int = 0
    fmi: int = 0
    status: str = ""
    use_abs: bool = False
    after: str = "start"
    until: str = ""
    within_s: float | None = None
    seen_within_s: float | None = None
    for_s: float | None = None
    source: str = "<string>"
    line: int = 0

    def condition_text(self, standstill: float = 0.03) -> str:
        v = self.value
        of = "its value at the start" if self.of_start else f"{v:g}"
        return {
            "within": f"within {self.tol:g} of {of}",
            "below": f"below {v:g}",
            "above": f"above {v:g}",
            "never_above": f"never above {v:g}",
            "never_below": f"never below {v:g}",
            "equals": f"equal to {v:g}",
            "at_rest": f"at rest (|velocity| < {standstill:g} m/s)",
            "dtc": f"DTC SPN {self.spn} FMI {self.fmi} active",
            "status": f"the run {self.status}",
        }[self.kind]

    @property
    def where(self) -> str:
        return f"{self.source}:{self.line}"


class _Ctx(Protocol):  # scenario._Ctx (kept structural: scenario.py imports this module)
    def fail(self, d: Any, key: str | None, msg: str) -> Exception: ...
    def number(
        self, d: Any, key: str, default: float | None, lo: float = ..., hi: float = ...
    ) -> float: ...
    def text(self, d: Any, key: str, default: str) -> str: ...
    def boolean(self, d: Any, key: str, default: bool) -> bool: ...
    def choice(self, d: Any, key: str, default: str, choices: Sequence[str]) -> str: ...
    def known(self, d: Any, keys: Mapping[str, str], what: str) -> None: ...
    def value(self, d: Any, key: str) -> Any: ...


def _anchor(ctx: _Ctx, d: Any, key: str, default: str) -> str:
    a = ctx.text(d, key, default).strip()
    if a in ("start", "fault_start", "fault_end"):
        return a
    base = a[: -len(":end")] if a.endswith(":end") else a
    if not base:
        raise ctx.fail(d, key, f"'{key}': empty anchor")
    if "." in base:  # a fault TARGET.MODE
        try:
            f = parse_fault(base)
        except FaultError as exc:
            raise ctx.fail(d, key, f"'{key}': {exc}") from None
        if "=" in base:
            raise ctx.fail(d, key, f"'{key}': name the fault without its value ({f.key})")
    return a


def _expectation(ctx: _Ctx, d: Any, i: int, columns: set[str]) -> Expectation:
    keys = {**ENTRY_KEYS, **CONDITIONS}
    ctx.known(d, keys, f"expect entry {i + 1}")
    conds = [k for k in CONDITIONS if k in d]
    if len(conds) != 1:
        raise ctx.fail(
            d,
            None,
            f"expect entry {i + 1}: give exactly one condition of: {', '.join(CONDITIONS)}"
            + (f" (got {', '.join(conds)})" if conds else ""),
        )
    kind = conds[0]
    kw: dict[str, Any] = {}
    default_signal = {"at_rest": "velocity", "dtc": DTC_COLUMN, "status": ""}.get(kind)
    if kind == "status":
        if "signal" in d:
            raise ctx.fail(d, "signal", "'status' takes no signal")
        kw["status"] = ctx.choice(d, "status", "completed", STATUSES)
        signal = ""
    else:
        if "signal" not in d and default_signal is None:
            raise ctx.fail(d, None, f"expect entry {i + 1}: missing key 'signal'")
        signal = ctx.text(d, "signal", default_signal or "")
        if signal not in columns:
            raise ctx.fail(
                d,
                "signal",
                f"unknown signal '{signal}' (a MachineState field like velocity, an op_*, "
                "cmd_*, ctl_* or env_* column, route_s, or dtc)",
            )
        if kind == "dtc" and signal != DTC_COLUMN:
            raise ctx.fail(d, "signal", "'dtc' reads the signal dtc")
    if kind == "within":
        w = d["within"]
        if not hasattr(w, "where"):
            raise ctx.fail(d, "within", "'within' must be a mapping {of: X, tol: T}")
        ctx.known(w, {"of": "", "tol": ""}, "within")
        if ctx.value(w, "of") == "start":
            kw["of_start"] = True
        else:
            kw["value"] = ctx.number(w, "of", None)
        kw["tol"] = ctx.number(w, "tol", None, 0.0)
    elif kind == "dtc":
        w = d["dtc"]
        if not hasattr(w, "where"):
            raise ctx.fail(d, "dtc", "'dtc' must be a mapping {spn: N, fmi: N}")
        ctx.known(w, {"spn": "", "fmi": ""}, "dtc")
        kw["spn"] = int(ctx.number(w, "spn", None, 0, 524287))
        kw["fmi"] = int(ctx.number(w, "fmi", None, 0, 31))
    elif kind == "at_rest":
        if ctx.value(d, "at_rest") is not True:
            raise ctx.fail(d, "at_rest", "'at_rest' must be true")
    elif kind == "equals":
        v = ctx.value(d, "equals")
        kw["value"] = float(v) if isinstance(v, bool) else ctx.number(d, "equals", None)
    elif kind != "status":
        kw["value"] = ctx.number(d, kind, None)
    within = ctx.number(d, "within_s", None, 0.0) if "within_s" in d else None
    seen = ctx.number(d, "seen_within_s", None, 0.0) if "seen_within_s" in d else None
    if within is not None and seen is not None:
        raise ctx.fail(d, "seen_within_s", "give 'within_s' or 'seen_within_s', not both")
    if kind in ALWAYS and (within is not None or seen is not None):
        raise ctx.fail(
            d, None, f"'{kind}' holds at every sample of its window: no within_s/seen_within_s"
        )
    if kind == "status" and any(k in d for k in ENTRY_KEYS if k != "name"):
        raise ctx.fail(d, None, "'status' is about the whole run: no signal, window or abs")
    expect = Expectation(
        name="",
        kind=kind,
        signal=signal,
        use_abs=ctx.boolean(d, "abs", False),
        after=_anchor(ctx, d, "after", "start"),
        until=_anchor(ctx, d, "until", "") if "until" in d else "",
        within_s=within,
        seen_within_s=seen,
        for_s=ctx.number(d, "for_s", None, 0.0) if "for_s" in d else None,
        source=getattr(d, "source", "<string>"),
        line=getattr(d, "line", 0),
        **kw,
    )
    label = f"{'|' + signal + '|' if expect.use_abs else signal} {expect.condition_text()}"
    return replace(expect, name=ctx.text(d, "name", label.strip()))


def parse_expect(ctx: _Ctx, top: Any) -> tuple[Expectation, ...]:
    """The ``expect:`` list of a scenario document (``()`` when absent)."""
    if "expect" not in top or top["expect"] is None:
        return ()
    items = top["expect"]
    if not isinstance(items, list):
        raise ctx.fail(top, "expect", "'expect' must be a list of expectations")
    columns = set(known_columns())
    out = []
    for i, d in enumerate(items):
        if not hasattr(d, "where"):
            line = items.lines[i] if hasattr(items, "lines") else 0
            raise ctx.fail(
                type("_At", (), {"source": getattr(items, "source", ""), "line": line})(),
                None,
                f"expect entry {i + 1} must be a mapping (key: value)",
            )
        out.append(_expectation(ctx, d, i, columns))
    return tuple(out)


# ---------------------------------------------------------------------------------------------
# evaluation
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Outcome:
    """The verdict of one expectation; ``t_start``/``t_end``: its window (for the plots)."""

    expectation: Expectation
    passed: bool
    message: str  # '' when passed
    t_start: float | None = None
    t_end: float | None = None
    t_fail: float | None = None


class Timeline:
    """Anchor times of one run: from the ``t`` and ``active_faults`` columns."""

    def __init__(
        self, columns: Mapping[str, Sequence[Any]], fault_names: Mapping[str, str] | None = None
    ) -> None:
        self.t = [float(x) for x in columns.get("t", ())]
        self.fault_names = dict(fault_names or {})
        faults = columns.get("active_faults")
        self.sets: list[frozenset[str]] = []
        if faults is not None:
            cache: dict[str, frozenset[str]] = {}
            for s in faults:
                text = s if isinstance(s, str) else ""
                if text not in cache:
                    cache[text] = frozenset(f.key for f in parse_faults(text))
                self.sets.append(cache[text])
        else:
            self.sets = [frozenset()] * len(self.t)

    def fault_windows(self) -> list[tuple[str, float, float]]:
        """(fault key, start, end) of every span a fault was active (end: the run's end)."""
        out: list[tuple[str, float, float]] = []
        open_: dict[str, float] = {}
        for t, s in zip(self.t, self.sets, strict=False):
            for k in s:
                open_.setdefault(k, t)
            for k in [k for k in open_ if k not in s]:
                out.append((k, open_.pop(k), t))
        out += [(k, t0, self.t[-1]) for k, t0 in open_.items()]
        return sorted(out, key=lambda w: w[1])

    def when(self, anchor: str) -> tuple[float | None, str]:
        """(time, text) of an anchor; time None when it never happened (text says why)."""
        if not self.t:
            return None, "the run has no samples"
        if anchor == "start":
            return self.t[0], f"the start (t = {self.t[0]:.2f} s)"
        if anchor in ("fault_start", "fault_end"):
            i0 = next((i for i, s in enumerate(self.sets) if s), None)
            if i0 is None:
                return None, "no fault was ever active (active_faults always empty)"
            if anchor == "fault_start":
                return self.t[i0], f"the first fault started (t = {self.t[i0]:.2f} s)"
            i1 = next((i for i in range(i0, len(self.sets)) if not self.sets[i]), None)
            if i1 is None:
                return None, f"the faults never ended (active from t = {self.t[i0]:.2f} s on)"
            return self.t[i1], f"the faults ended (t = {self.t[i1]:.2f} s)"
        end = anchor.endswith(":end")
        base = anchor[: -len(":end")] if end else anchor
        key = self.fault_names.get(base, base)
        if "." not in key:
            names = ", ".join(self.fault_names) or "none"
            return None, f"no fault named '{base}' in the scenario (named: {names})"
        label = base if key == base else f"{base} ({key})"
        i0 = next((i for i, s in enumerate(self.sets) if key in s), None)
        if i0 is None:
            return None, f"{label} was never active"
        if not end:
            return self.t[i0], f"{label} started (t = {self.t[i0]:.2f} s)"
        i1 = next((i for i in range(i0, len(self.sets)) if key not in self.sets[i]), None)
        if i1 is None:
            return None, f"{label} never ended (active from t = {self.t[i0]:.2f} s on)"
        return self.t[i1], f"{label} ended (t = {self.t[i1]:.2f} s)"


def _series(e: Expectation, columns: Mapping[str, Sequence[Any]]) -> list[Any]:
    raw = columns[e.signal]
    if e.kind == "dtc":
        return [str(x) if isinstance(x, str) else "" for x in raw]
    out = [float(x) for x in raw]
    return [abs(x) for x in out] if e.use_abs or e.kind == "at_rest" else out


def _predicate(e: Expectation, standstill: float) -> Any:
    v, tol = e.value, e.tol
    if e.kind == "within":
        return lambda x: abs(x - v) <= tol
    if e.kind == "below":
        return lambda x: x < v
    if e.kind == "above":
        return lambda x: x > v
    if e.kind == "never_above":
        return lambda x: x <= v
    if e.kind == "never_below":
        return lambda x: x >= v
    if e.kind == "equals":
        return lambda x: x == v
    if e.kind == "at_rest":
        return lambda x: x < standstill
    code = f"{e.spn}:{e.fmi}"
    return lambda x: code in x.split(";")


def _fmt(x: Any) -> str:
    if isinstance(x, str):
        return f"'{x}'" if x else "no DTC"
    return f"{x:.4g}"


def status_holds(want: str, status: str) -> bool:
    if want == "completed":
        return status == "completed"
    if want == "stalled":
        return "stalled" in status
    return status.startswith("failed")


def evaluate_one(
    e: Expectation,
    columns: Mapping[str, Sequence[Any]],
    timeline: Timeline,
    *,
    status: str = "completed",
    standstill: float = 0.03,
) -> Outcome:
    if e.kind == "status":
        ok = status_holds(e.status, status)
        return Outcome(e, ok, "" if ok else f"expected the run {e.status}; it was {status}")
    sig = f"|{e.signal}|" if e.use_abs else e.signal
    if e.signal not in columns:
        return Outcome(e, False, f"{sig}: no such column in this run's time series")
    a, a_text = timeline.when(e.after)
    if a is None:
        return Outcome(e, False, f"{sig}: the window's start never came: {a_text}")
    t = timeline.t
    t_last = t[-1]
    stop, s_text = (t_last, "the end") if not e.until else timeline.when(e.until)
    if stop is None:
        stop, s_text = t_last, "the end"
    eps = 1e-9
    xs = _series(e, columns)
    # the window: [A, E] to the end of the run, [A, E) to an `until` anchor (its first sample
    # is the first without the fault)
    hi_t = stop - eps if e.until else stop + eps
    idx = [i for i, ti in enumerate(t) if a - eps <= ti <= hi_t]
    if not idx:
        return Outcome(e, False, f"{sig}: no sample between {a_text} and {s_text}", a, stop)
    ref = ""
    if e.of_start:  # the value at the window's start becomes the reference
        e = replace(e, value=float(xs[idx[0]]), of_start=False)
        ref = f" (its value at t = {t[idx[0]]:.2f} s)"
    ok_at = _predicate(e, standstill)
    cond = e.condition_text(standstill) + ref
    if e.seen_within_s is not None:
        d = e.seen_within_s
        hi = min(a + d, stop)
        win = [i for i in idx if t[i] <= hi + eps]
        hit = next((i for i in win if ok_at(xs[i])), None)
        if hit is not None:
            return Outcome(e, True, "", a, hi)
        last = win[-1] if win else idx[0]
        best = ""
        if e.kind in ("below", "above", "within", "at_rest") and win:
            key = (lambda i: abs(xs[i] - e.value)) if e.kind == "within" else (lambda i: xs[i])
            j = (max if e.kind == "above" else min)(win, key=key)
            best = f"; closest {_fmt(xs[j])} at t = {t[j]:.2f} s"
        return Outcome(
            e,
            False,
            f"{sig}: expected {cond} at some time within {d:g} s after {a_text}; "
            f"never: was {_fmt(xs[last])} at t = {t[last]:.2f} s{best}",
            a,
            hi,
            t[last],
        )
    if e.within_s is None:
        hi = min(stop, a + e.for_s) if e.for_s is not None else stop
        bad = next((i for i in idx if t[i] <= hi + eps and not ok_at(xs[i])), None)
        if bad is None:
            return Outcome(e, True, "", a, hi)
        span = f"from {a_text} to {s_text if hi == stop else f't = {hi:.2f} s'}"
        return Outcome(
            e,
            False,
            f"{sig}: expected {cond} {span}; was {_fmt(xs[bad])} at t = {t[bad]:.2f} s",
            a,
            hi,
            t[bad],
        )
    # reaches (by a + D) and stays (to the end of the window)
    d = e.within_s
    deadline = a + d
    good = [ok_at(xs[i]) for i in idx]
    run_start: int | None = None  # position in idx of the start of the current true run
    for p, g in enumerate(good):
        if not g:
            run_start = None
            continue
        if run_start is None:
            run_start = p
            if t[idx[p]] > deadline + eps:
                break  # reached too late
        t1 = t[idx[run_start]]
        hi = min(stop, t1 + e.for_s) if e.for_s is not None else stop
        if t[idx[p]] >= hi - eps:
            return Outcome(e, True, "", a, hi)
    else:
        if run_start is not None and t[idx[run_start]] <= deadline + eps:
            hi = stop
            return Outcome(e, True, "", a, hi)
    # failed: what it was at the deadline, and when (if ever) it got there
    at = next((i for i in idx if t[i] >= deadline - eps), idx[-1])
    bads = [p for p in range(len(idx)) if not good[p]]
    if not any(good):
        seen = f"never reached it (was {_fmt(xs[idx[-1]])} at t = {t[idx[-1]]:.2f} s)"
    elif bads and bads[-1] + 1 < len(idx):
        seen = f"reached it at t = {t[idx[bads[-1] + 1]]:.2f} s"
    else:
        seen = f"did not stay (was {_fmt(xs[idx[bads[-1]]])} at t = {t[idx[bads[-1]]]:.2f} s)"
    span = f"for {e.for_s:g} s" if e.for_s is not None else f"to {s_text}"
    # the sample that shows it: at the deadline when it was not there yet, else the last miss
    shown = at if not ok_at(xs[at]) or not bads else idx[bads[-1]]
    return Outcome(
        e,
        False,
        f"{sig}: expected {cond} from {d:g} s after {a_text}, t = {deadline:.2f} s, "
        f"{span}; was {_fmt(xs[at])} at t = {t[at]:.2f} s, {seen}",
        a,
        stop,
        t[shown],
    )


def evaluate(
    expectations: Sequence[Expectation],
    columns: Mapping[str, Sequence[Any]],
    *,
    status: str = "completed",
    standstill: float = 0.03,
    fault_names: Mapping[str, str] | None = None,
) -> list[Outcome]:
    """The verdict of every expectation on one run's time series. Without a ``status``
    expectation, the run must have completed (an extra outcome says so when it did not)."""
    timeline = Timeline(columns, fault_names)
    out = [
        evaluate_one(e, columns, timeline, status=status, standstill=standstill)
        for e in expectations
    ]
    if not any(e.kind == "status" for e in expectations) and status != "completed":
        implicit = Expectation(
            name="the run completed", kind="status", signal="", status="completed"
        )
        out.append(Outcome(implicit, False, f"expected the run completed; it was {status}"))
    return out


def fault_names_of(scenario: Any) -> dict[str, str]:
    """{name: TARGET.MODE} of the faults a scenario's ``faults:`` list names."""
    out: dict[str, str] = {}
    for sf in getattr(scenario, "faults", ()) or ():
        name = getattr(sf, "name", "")
        fault = getattr(sf, "fault", None)
        if name and fault is not None:
            out[name] = fault.key
    return out


def markdown_keys() -> str:
    """The vocabulary as Markdown tables (the package README, generated)."""
    rows = ["| key | meaning |", "|---|---|"]
    rows += [f"| `{k}` | {v.replace('|', chr(92) + '|')} |" for k, v in ENTRY_KEYS.items()]
    rows += ["", "| condition (exactly one) | meaning |", "|---|---|"]
    rows += [f"| `{k}` | {v.replace('|', chr(92) + '|')} |" for k, v in CONDITIONS.items()]
    rows += ["", "| anchor (`after`, `until`) | time |", "|---|---|"]
    rows += [f"| `{k}` | {v} |" for k, v in ANCHORS.items()]
    return "\n".join(rows)
