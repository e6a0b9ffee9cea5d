"""Replay: a recorded drive played back as a scenario, so that a drive recorded once can be
repeated against a new firmware. Plain Python, no ROS import.

A scenario with ``replay:`` drives with a :class:`ReplayDriver` instead of the operator model
(``operator.make_driver`` picks it); the driver has the :class:`~.operator.ScenarioDriver`
interface (``step(t, state) -> DriverStep``, ``status``, ``stops``), so the offline runner and
the live driver node play it back alike. Two sources:

* ``replay: {recording: PATH}``: the operator input and the work environment (the scenario
  faults ``WorkEnvironment.faults`` with it) of a recording: a rosbag2 folder or MCAP file of
  the graph (its ``operator_input`` and ``work_environment`` messages, each played at its stamp
  since the first ``machine_state``: in the lockstep the answer to the state of t_k is stamped
  t_k), or a time series CSV (``mwm-sim run --out``'s or ``mwm-analyze``'s
  ``timeseries.csv``: the ``op_*``/``env_*`` columns of row k at its ``t`` since the first row;
  in mwm-analyze's, whose rows have ``stamp_ns``, row k holds the last answer the recorder had
  received before state k, normally the answer to state k-1, so it is played one row earlier;
  for a replay exact to the tick use the recording itself). Each input holds until the next.
* ``replay: {can_log: PATH}``: the OPI1 (operator inputs) frames of a CAN log in one of
  python-can's formats (``.asc``, ``.blf``, ``.csv``, ``.trc``, ``.log``; ``can.LogReader``),
  decoded with the project's DBC (``mwm_can_bridge/dbc/mwm_j1939.dbc``) into operator inputs,
  at their time stamps since the first OPI1 frame. A CAN log has no environment: the scenario's
  ``surface``/``rolling_resistance`` and its time-based ``events`` make it.

The replay ends (status ``completed``) after the last recorded input. The recorded scenario
faults (``env_faults``) are played back with the environment; the runner and the driver node
add the scenario's own ``faults:`` as for any driver. ``segments`` may be left out: the
scenario gets one placeholder neutral segment. A relative PATH is relative to the scenario file.
"""

from __future__ import annotations

import bisect
import importlib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mwm_common.messages import OperatorInput, WorkEnvironment

if TYPE_CHECKING:
    from .operator import DriverStep, StopRecord
    from .scenario import Scenario

REPLAY_KEYS: dict[str, str] = {
    "recording": "rosbag2 folder / MCAP file of the graph, or a time series CSV",
    "can_log": "CAN log (asc, blf, csv, trc, log): its OPI1 frames are the operator input",
}
CAN_LOG_SUFFIXES = (".asc", ".blf", ".csv", ".trc", ".log")


class ReplayError(ValueError):
    """A replay source that cannot be read; the message names the file."""


@dataclass(frozen=True)
class ReplaySource:
    kind: str  # recording | can_log
    path: str
    line: int = 0

    def segments(self, top: Any) -> Any:
        """The placeholder segment list of a replay scenario without ``segments``."""
        from .scenario import LDict, LList

        seg = LDict(name="replay", duration_s=float(top.get("time_limit_s", 900.0)))
        seg["direction"] = "neutral"
        seg.line, seg.source = self.line, top.source
        seg.lines = {k: self.line for k in seg}
        seg.key_sources = {}
        out = LList([seg])
        out.line, out.source, out.lines = self.line, top.source, [self.line]
        return out


def parse_replay(ctx: Any, top: Any) -> ReplaySource | None:
    """The ``replay:`` mapping of a scenario (None when absent); the path must exist."""
    if "replay" not in top:
        return None
    d = ctx.mapping(top["replay"], top.where("replay"), "'replay'")
    ctx.known(d, REPLAY_KEYS, "replay")
    if len(d) != 1:
        raise ctx.fail(top, "replay", "'replay' needs exactly one of: recording, can_log")
    kind = next(iter(d))
    raw = ctx.text(d, kind, "")
    p = Path(raw)
    if not p.is_absolute():
        src, _ = d.where(kind)
        base = Path(src).parent if src and not src.startswith("<") else Path.cwd()
        p = base / p
    if not p.exists():
        raise ctx.fail(d, kind, f"'{kind}': {raw} does not exist")
    if kind == "can_log" and p.suffix.lower() not in CAN_LOG_SUFFIXES:
        raise ctx.fail(d, kind, f"'can_log': {raw}: not a CAN log ({', '.join(CAN_LOG_SUFFIXES)})")
    return ReplaySource(kind, str(p), d.line)


# ---------------------------------------------------------------------------------------------
# the recorded track: times, operator inputs, environments
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Track:
    t: tuple[float, ...]  # [s] since the first input
    op: tuple[OperatorInput, ...]
    env: tuple[WorkEnvironment, ...] | None  # None: from the scenario (CAN log)

    @property
    def duration_s(self) -> float:
        return self.t[-1] if self.t else 0.0


def _csv_columns(path: Path) -> Mapping[str, Sequence[Any]]:
    import pandas as pd

    df = pd.read_csv(path, keep_default_na=False)
    return {str(k): list(df[k].tolist()) for k in df.columns}


def track_from_recording(path: Path) -> Track:
    """The operator inputs and environments of a recording of the graph, at their stamps.

    In the lockstep the driver stamps its answer to the state of machine time t_k with t_k, so
    each input is played at its stamp since the first state (in real time: since the first
    state too, the stamps then being the machine clock). Read by stamp, not by arrival: the
    recorder may receive an answer after the next state."""
    try:  # mwm_bringup reads recordings (it depends on this package, not the other way)
        bagcheck = importlib.import_module("mwm_bringup.bagcheck")
        bagio = importlib.import_module("mwm_bringup.bagio")
    except ImportError as exc:  # pragma: no cover - part of the workspace
        raise ReplayError(f"{path}: reading a recording needs mwm_bringup ({exc})") from None
    from mwm_common.ros_messages import msg_to_dict

    try:
        rec = bagcheck.open_recording(path)
        ts = bagio.typestore()
        t0: int | None = None
        ops: dict[int, OperatorInput] = {}
        envs: dict[int, WorkEnvironment] = {}
        for topic, _t, raw in rec.messages:
            base = topic.rsplit("/", 1)[-1]
            if base not in ("machine_state", "operator_input", "work_environment"):
                continue
            msg = ts.deserialize_cdr(raw, rec.types[topic])
            stamp = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
            if base == "machine_state":
                t0 = stamp if t0 is None else min(t0, stamp)
            elif base == "operator_input":
                ops.setdefault(stamp, OperatorInput.from_dict(msg_to_dict(msg)))
            else:
                envs.setdefault(stamp, WorkEnvironment.from_dict(msg_to_dict(msg)))
    except Exception as exc:  # noqa: BLE001 - every reader error becomes one line
        raise ReplayError(
            f"{path}: cannot read the recording: {' '.join(str(exc).split())}"
        ) from None
    if t0 is None or not ops:
        raise ReplayError(f"{path}: no machine_state and operator_input in the recording")
    times = sorted(ops)
    env_times = sorted(envs)
    out_env: list[WorkEnvironment] = []
    j, cur = 0, envs[env_times[0]] if env_times else WorkEnvironment()
    for s_ns in times:  # the environment in force at each input's stamp
        while j < len(env_times) and env_times[j] <= s_ns:
            cur = envs[env_times[j]]
            j += 1
        out_env.append(cur)
    return Track(
        tuple((s_ns - t0) * 1e-9 for s_ns in times),
        tuple(ops[s_ns] for s_ns in times),
        tuple(out_env),
    )


def track_from_columns(cols: Mapping[str, Sequence[Any]], source: str = "") -> Track:
    """The replay track of a time series (mwm-sim's columns, or mwm-analyze's)."""
    if not cols.get("t") or "op_direction" not in cols:
        raise ReplayError(f"{source}: no operator input in this time series (op_* columns)")
    n = len(cols["t"])
    shift = 1 if "stamp_ns" in cols else 0  # mwm-analyze: a row has the answer to the last state
    t0 = float(cols["t"][0])
    ts, ops, envs = [], [], []
    op_keys = [k for k in OperatorInput.keys("op_", stamp=False) if k in cols]
    env_keys = [k for k in WorkEnvironment.keys("env_", stamp=False) if k in cols]
    for i in range(n - shift):
        j = i + shift
        row_op = {k: cols[k][j] for k in op_keys}
        row_env = {k: cols[k][j] for k in env_keys}
        if "env_surface" in row_env and not isinstance(row_env["env_surface"], str):
            row_env["env_surface"] = ""  # not received yet (load_columns fills 0.0)
        if "env_faults" in row_env and not isinstance(row_env["env_faults"], str):
            row_env["env_faults"] = ""
        ts.append(float(cols["t"][i]) - t0)
        ops.append(OperatorInput.from_dict(row_op, "op_"))
        envs.append(WorkEnvironment.from_dict(row_env, "env_"))
    return Track(tuple(ts), tuple(ops), tuple(envs))


def track_from_can_log(path: Path, dbc: str = "") -> Track:
    """The OPI1 frames of a CAN log as operator inputs (time since the first OPI1 frame)."""
    import can

    from mwm_can_bridge.j1939 import find_default_dbc
    from mwm_can_bridge.j1939.codec import CodecError, J1939Codec
    from mwm_can_bridge.j1939.mapping import operator_from_signals

    codec = J1939Codec(dbc or find_default_dbc())
    pgn = codec.message("OPI1").pgn
    ts: list[float] = []
    ops: list[OperatorInput] = []
    t_first = 0.0
    try:
        reader = can.LogReader(str(path))
        for msg in reader:
            if not msg.is_extended_id or msg.is_error_frame or msg.is_remote_frame:
                continue
            try:
                d = codec.decode(msg.arbitration_id, bytes(msg.data))
            except CodecError:  # not a frame of the DBC (another PGN, a bad length)
                continue
            if d.name != "OPI1":
                continue
            if not ts:
                t_first = msg.timestamp
            elif msg.timestamp - t_first < ts[-1]:
                continue  # out of order: keep the track monotonic
            ts.append(msg.timestamp - t_first)
            ops.append(operator_from_signals(d))
    except (OSError, ValueError) as exc:
        raise ReplayError(f"{path}: cannot read the CAN log: {exc}") from None
    if not ts:
        raise ReplayError(f"{path}: no OPI1 frame (PGN {pgn}) in the CAN log")
    return Track(tuple(ts), tuple(ops), None)


def load_track(src: ReplaySource) -> Track:
    p = Path(src.path)
    if src.kind == "can_log":
        return track_from_can_log(p)
    if p.suffix.lower() == ".csv":
        return track_from_columns(_csv_columns(p), str(p))
    return track_from_recording(p)


# ---------------------------------------------------------------------------------------------
# the driver
# ---------------------------------------------------------------------------------------------


@dataclass
class ReplayDriver:
    """Plays a :class:`Track` back; the interface of :class:`~.operator.ScenarioDriver`."""

    scenario: Scenario
    dt: float = 0.01
    track: Track | None = None
    stops: list[StopRecord] = field(default_factory=list)
    status: str = "running"
    t0: float | None = None
    d0: float = 0.0

    def __post_init__(self) -> None:
        if self.track is None:
            assert self.scenario.replay is not None
            self.track = load_track(self.scenario.replay)

    @property
    def done(self) -> bool:
        return self.status != "running"

    def _index(self, t: float) -> int:
        assert self.track is not None
        return max(bisect.bisect_right(self.track.t, t + 1e-9) - 1, 0)

    def _environment(self, i: int, t: float, route_s: float) -> WorkEnvironment:
        assert self.track is not None
        seg = self.scenario.segments[0]
        if self.track.env is not None:
            env = self.track.env[i]
        else:
            force = sum(ev.loading_force_n for ev in self.scenario.events if ev.active(route_s, t))
            mass = sum(ev.payload_kg for ev in self.scenario.events if ev.active(route_s, t))
            env = WorkEnvironment(
                slope=seg.slope_rad,
                surface=seg.surface,
                rolling_resistance=seg.rolling_resistance,
                loading_force=force,
                payload_mass=mass,
            )
        return env

    def final_input(self) -> OperatorInput:
        assert self.track is not None
        last = self.track.op[-1] if self.track.op else OperatorInput()
        return OperatorInput(drive_mode=last.drive_mode, direction=0, brake_pedal=1.0)

    def step(self, t_abs: float, state: Mapping[str, Any]) -> DriverStep:
        from .operator import DriverStep

        assert self.track is not None
        if self.t0 is None:
            self.t0 = t_abs
            self.d0 = float(state["distance"])
        t = t_abs - self.t0
        route_s = float(state["distance"]) - self.d0
        if not self.done and bool(state.get("engine_stalled", False)):
            self.status = f"failed: engine stalled at t = {t:.2f} s"
        elif not self.done and t > self.scenario.time_limit_s:
            self.status = f"failed: time limit {self.scenario.time_limit_s:g} s reached"
        elif not self.done and t > self.track.duration_s + 1e-9:
            self.status = "completed"
        i = self._index(min(t, self.track.duration_s))
        env = self._environment(i, t, route_s)
        if self.done:
            n = len(self.scenario.segments)
            return DriverStep(
                self.final_input(), env, t, route_s, n, "done", 0.0, True, self.status
            )
        return DriverStep(
            self.track.op[i], env, t, route_s, 0, "replay", math.inf, False, "running"
        )


def markdown_keys() -> str:
    """The ``replay:`` keys as a Markdown table (the package README, generated)."""
    rows = ["| key (exactly one) | meaning |", "|---|---|"]
    rows += [f"| `{k}` | {v} |" for k, v in REPLAY_KEYS.items()]
    return "\n".join(rows)
