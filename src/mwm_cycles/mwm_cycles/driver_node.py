"""ROS 2 node shell around the scenario driver (:class:`mwm_cycles.cycles.operator.ScenarioDriver`):
drives a working cycle live, the same operator and scenario code as ``mwm-sim run``.

Topics (relative names: ``--ros-args -r __ns:=/machine2`` drives a second machine):
  subscribes machine_state     mwm_interfaces/MachineState (reliable)
  publishes  work_environment  mwm_interfaces/WorkEnvironment (reliable)
             operator_input    mwm_interfaces/OperatorInput (reliable)
             diagnostics       diagnostic_msgs/DiagnosticArray (1 Hz wall clock)

Parameters: ``mwm_cycles.driver_params.SCHEMA`` (``--help`` lists them; all start-up only):
scenario, drive_mode, scenario_set, lockstep, rate_hz, summary_file, final_hold_s,
stall_timeout_s.

Faults: the scenario's ``faults`` list is evaluated on each state stepped
(``scenario_faults.FaultSchedule``, as the offline runner does) and sent in
``work_environment.faults``.

Lockstep: for every machine_state stamped t_k the node publishes work_environment stamped t_k
first, then operator_input stamped t_k, both computed from that state only. A state with the
stamp of the last one (the plant asking again) is answered with the same two messages.
Real time: the driver steps on each new machine state (machine time ``sim_time``) and both
messages go out at ``rate_hz`` from the latest step.

At the end of the scenario the node gives the final input (neutral, lever released, brake pedal
down) for ``final_hold_s`` (machine time), writes the summary, logs it and exits: code 0 when
the cycle was completed, 1 when it failed (engine stall, time limit) or was aborted, 2 on a bad
parameter or scenario file (one line on stderr naming the parameter); stopped by SIGINT or
SIGTERM before the end: no summary, one line saying so, exit 0 (as every node).

Aborted runs (one line ``driver_node: run aborted: ...`` on stderr, exit 1, no summary): a
machine_state older than the last one (machine time went backwards: the plant was restarted or
reset, its new run begins at t = 0, and the cycle so far cannot continue on it), or no new
machine time for ``stall_timeout_s`` of wall time (the plant is gone).

Diagnostics (``<node>: scenario driver``, every second of wall time, and once more on the state
the scenario ends on): scenario, drive mode, status, machine time, states stepped, and per
subscribed topic the messages received and lost before the callback (publication sequence
gaps: a DDS queue overflowed); WARN for a second after a loss, ERROR when the run was aborted;
``cycle_start_sim_time_s`` / ``cycle_end_sim_time_s``: the ``sim_time`` of the first state and
of the state the scenario ended on (empty until then), so that ``mwm-analyze`` measures the
same cycle as the summary (without the final hold).
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy

from mwm_common.counters import SequenceGaps
from mwm_common.diagnostics import ERROR, WARN, Status, topic_counts
from mwm_common.errors import UserError
from mwm_common.lockstep import Responder, ns_of, ns_to_seconds
from mwm_common.node_main import check_declared, counting, run_node, stopping
from mwm_common.ros_diagnostics import publish_diagnostics
from mwm_common.ros_messages import msg_to_dict, to_msg
from mwm_common.ros_params import declare
from mwm_cycles.cycles.metrics import json_safe, summarize
from mwm_cycles.cycles.operator import DriverStep, make_driver
from mwm_cycles.cycles.runner import Recorder, with_faults
from mwm_cycles.cycles.scenario import Scenario, ScenarioError, load_scenario, parse_set
from mwm_cycles.cycles.scenario_faults import FaultSchedule
from mwm_cycles.driver_params import NODE_NAME, SCHEMA, help_text
from mwm_interfaces.msg import MachineState, OperatorInput, WorkEnvironment


def state_from_msg(msg: MachineState) -> dict[str, Any]:
    """MachineState -> the dict ``Plant.state()`` gives (same names, Python types)."""
    return msg_to_dict(msg, stamp=False, nested=True)


def load_driver_scenario(name: str, drive_mode: str, scenario_set: str) -> Scenario:
    """The scenario of the parameters (drive_mode checked by the schema); UserError naming the
    parameter otherwise."""
    try:
        sets = parse_set([s for s in scenario_set.split(",") if s.strip()]) or None
    except ValueError as exc:
        raise UserError(f"scenario_set: {exc}") from None
    try:
        scenario = load_scenario(name, sets)
    except (ScenarioError, OSError, ValueError) as exc:
        raise UserError(f"scenario: {exc}") from None
    return scenario.with_drive_mode(drive_mode or None)


class DriverNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)  # kwargs: rclpy's (a composed process's cli_args)
        values = declare(self, SCHEMA)
        self.scenario = load_driver_scenario(
            values["scenario"], values["drive_mode"], values["scenario_set"]
        )
        self.scenario_set = values["scenario_set"]
        self.lockstep = values["lockstep"]
        self.rate_hz = values["rate_hz"]
        self.summary_file = values["summary_file"]
        if self.summary_file:  # found out now, not after the whole cycle
            folder = Path(self.summary_file).parent
            try:
                folder.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise UserError(f"summary_file: cannot create {folder}: {exc.strerror}") from None
            if not os.access(folder, os.W_OK) or Path(self.summary_file).is_dir():
                raise UserError(f"summary_file: {self.summary_file} cannot be written")
        self.final_hold_s = values["final_hold_s"]
        self.stall_timeout_s = values["stall_timeout_s"]

        self.driver = make_driver(
            self.scenario, dt=1.0 / self.rate_hz if not self.lockstep else 0.01
        )
        self.faults = FaultSchedule(self.scenario.faults)
        self.rec = Recorder()
        self.first: dict[str, Any] | None = None
        self.last: dict[str, Any] | None = None
        self.last_stamp: Any = None
        self.last_key: int | None = None  # ns of the last state stepped
        self.step: DriverStep | None = None
        self.done_t: float | None = None
        self.end_state: dict[str, Any] | None = None
        self.finished = False
        self.exit_code = 0
        self.states = 0
        # one step per machine time; a state with the stamp of the last one (the plant asked
        # again) gets the same answer; machine time going backwards aborts the run
        self.responder: Responder[DriverStep] = Responder(
            ("state",), self._step, on_backwards=self._time_went_backwards
        )
        self.abort_reason = ""
        self.gaps = SequenceGaps()
        self._last_progress = time.monotonic()  # wall time of the last new machine time
        self._lost_reported = 0
        self._loss_warn_until = -1.0

        qos = QoSProfile(depth=50, reliability=QoSReliabilityPolicy.RELIABLE)
        self.pub_env = self.create_publisher(WorkEnvironment, "work_environment", qos)
        self.pub_op = self.create_publisher(OperatorInput, "operator_input", qos)
        self.pub_diag = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        self.sub = self.create_subscription(
            MachineState,
            "machine_state",
            counting(self.gaps, self._on_state, lambda: self.sub.get_publisher_count()),
            qos,
        )
        self.msg_env = WorkEnvironment()
        self.msg_op = OperatorInput()
        if not self.lockstep:
            self.create_timer(1.0 / self.rate_hz, self._publish_latest)
        check_declared(self)  # a misspelt parameter: refused before "ready"
        self.get_logger().info(
            f"driver_node ready: scenario {self.scenario.name} ({self.scenario.drive_mode} mode, "
            f"{len(self.scenario.segments)} segments), "
            f"{'lockstep' if self.lockstep else f'real time {self.rate_hz:g} Hz'}"
        )

    # -- states ---------------------------------------------------------------------------------

    @property
    def repeats(self) -> int:
        """States with the stamp of the last one (the plant asked again)."""
        return self.responder.repeats

    def _on_state(self, msg: MachineState) -> None:
        if self.finished:
            return
        # lockstep: the stamp is the machine time; real time: the state's own sim_time
        key = ns_of(msg.header.stamp) if self.lockstep else round(float(msg.sim_time) * 1e9)
        step = self.responder.offer("state", key, msg)
        if step is not None and self.lockstep:
            self._publish(msg.header.stamp)  # a new state, or the plant asks again

    def _time_went_backwards(self, last: int, key: int) -> bool:
        self.abort(
            f"machine time went backwards from {ns_to_seconds(last):.3f} s to "
            f"{ns_to_seconds(key):.3f} s (plant restarted or reset); the cycle cannot continue"
        )
        return False

    def _step(self, key: int, inputs: dict[str, Any]) -> DriverStep:
        """The driver's step on the state of a new machine time."""
        msg: MachineState = inputs["state"]
        t = ns_to_seconds(key) if self.lockstep else float(msg.sim_time)
        self.last_key = key
        self._last_progress = time.monotonic()
        self.states += 1
        st = state_from_msg(msg)
        if self.first is None:
            self.first = st
        if self.done_t is None:
            step = with_faults(self.faults, self.driver.step(t, st), st)
            if step.done:
                self.done_t = t
                self.end_state = st
                self.rec.add(st, step, None)
                self.get_logger().info(
                    f"scenario {self.scenario.name} {self.driver.status} at t = {step.t:.2f} s"
                )
                self.publish_diagnostics()  # the cycle's end, for the recording's analysis
            else:
                self.rec.add(st, step, None)
            self.step = step
        else:
            self.step = with_faults(self.faults, self.driver.step(t, st), st)  # the final input
            if t - self.done_t >= self.final_hold_s - 1e-9:
                self._finish()
        self.last = st
        self.last_stamp = msg.header.stamp
        return self.step

    def _publish(self, stamp: Any) -> None:
        if self.step is None:
            return
        env = to_msg(self.step.env, self.msg_env)
        env.header.stamp = stamp
        self.pub_env.publish(env)
        op = to_msg(self.step.op, self.msg_op)
        op.header.stamp = stamp
        self.pub_op.publish(op)

    def _publish_latest(self) -> None:
        if self.finished or self.step is None:
            return
        self._publish(self.get_clock().now().to_msg())
        if self.done_t is not None and self.last is not None:
            # real time: hold the final input for final_hold_s of wall time as well
            if not hasattr(self, "_wall_done"):
                self._wall_done = time.monotonic()
            if time.monotonic() - self._wall_done >= self.final_hold_s:
                self._finish()

    # -- watchdog and diagnostics ---------------------------------------------------------------

    def check_stall(self) -> None:
        """Abort when no new machine time came for ``stall_timeout_s`` of wall time."""
        if self.finished or self.last_key is None or self.stall_timeout_s <= 0.0:
            return
        idle = time.monotonic() - self._last_progress
        if idle > self.stall_timeout_s:
            self.abort(
                f"no new machine_state for {idle:.1f} s of wall time (stall_timeout_s "
                f"{self.stall_timeout_s:g}) after t = {self.last_key * 1e-9:.3f} s: "
                "is the plant gone?"
            )

    def publish_diagnostics(self) -> None:
        wall = time.monotonic()
        if self.gaps.lost > self._lost_reported:
            self._lost_reported = self.gaps.lost
            self._loss_warn_until = wall + 1.0
        diag = Status(
            f"{self.get_fully_qualified_name()}: scenario driver", hardware_id="mwm_cycles"
        )
        if self.abort_reason:
            diag.level, diag.message = ERROR, "run aborted: " + self.abort_reason
        elif wall < self._loss_warn_until:
            diag.level = WARN
            diag.message = (
                f"messages lost before the callback (overload): machine_state {self.gaps.lost}"
            )
        n_segments = len(self.scenario.segments)
        seg = None
        if self.step is not None and n_segments:
            seg = self.scenario.segments[min(self.step.segment, n_segments - 1)]
        diag.values = {
            "scenario": self.scenario.name,
            "drive_mode": self.scenario.drive_mode,
            # what a recording needs to name and redraw the run (mwm-analyze's figures)
            "title": self.scenario.title,
            "scenario_file": self.scenario.source,
            "scenario_set": self.scenario_set,
            "status": self.driver.status,
            "machine_time_s": "" if self.last_key is None else f"{self.last_key * 1e-9:.3f}",
            # where the cycle is (mwm-graph's progress line)
            "segment": "" if self.step is None else str(min(self.step.segment + 1, n_segments)),
            "segments": str(n_segments),
            "segment_name": "" if seg is None else seg.name,
            "phase": "" if self.step is None else self.step.phase,
            "route_m": "" if self.step is None else f"{self.step.route_s:.1f}",
            "states": str(self.states),
            "repeated_states": str(self.repeats),
            **topic_counts({"machine_state": self.gaps}, sep="_"),
            "finished": str(self.finished),
            # the cycle: from the first state to the one the driver was done on (the final
            # hold after it is not part of it); machine times exactly (repr of the float)
            "cycle_start_sim_time_s": repr(float(self.first["sim_time"])) if self.first else "",
            "cycle_end_sim_time_s": (
                repr(float(self.end_state["sim_time"])) if self.end_state else ""
            ),
        }
        publish_diagnostics(self, self.pub_diag, [diag])

    # -- the end --------------------------------------------------------------------------------

    def abort(self, reason: str) -> None:
        """End the run without a summary: one line on stderr, exit code 1."""
        if self.finished:
            return
        self.finished = True
        self.abort_reason = reason
        self.exit_code = 1
        print(f"{NODE_NAME}: run aborted: {reason}", file=sys.stderr, flush=True)

    def summary(self) -> dict[str, Any]:
        assert self.first is not None and self.end_state is not None
        s = summarize(
            self.scenario,
            self.driver.status,
            self.first,
            self.end_state,
            self.rec.columns,
            self.driver.stops,
        )
        s["live"] = {"lockstep": self.lockstep, "states": self.states}
        return s

    def _finish(self) -> None:
        if self.finished:
            return
        self.finished = True
        s = self.summary()
        text = json.dumps(json_safe(s), indent=2)
        written = False
        if self.summary_file:
            try:
                path = Path(self.summary_file)
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(text + "\n", encoding="utf-8")
                written = True
            except OSError as exc:
                print(
                    f"{NODE_NAME}: summary_file: cannot write {self.summary_file}: {exc.strerror}",
                    file=sys.stderr,
                    flush=True,
                )
        self.get_logger().info(
            f"summary: fuel {s['fuel_l']:.4f} l, time {s['cycle_time_s']:.2f} s, "
            f"distance {s['distance_m']:.2f} m, status {s['status']}"
            + (f" (written to {self.summary_file})" if written else "")
        )
        self.exit_code = 0 if s["completed"] and written == bool(self.summary_file) else 1


def spin(node: Node, executor: Executor | None = None) -> None:
    """Spin until the run is over; ``SystemExit`` with the run's exit code. Stopped by a signal
    before the end: returns (exit 0, no summary). ``executor``: one that spins this node with
    others (a composed process, ``mwm_bringup.compose``); default rclpy's global one."""
    assert isinstance(node, DriverNode)

    def spin_once(timeout_sec: float) -> None:
        if executor is None:
            rclpy.spin_once(node, timeout_sec=timeout_sec)
        else:
            executor.spin_once(timeout_sec=timeout_sec)

    next_diag = time.monotonic()
    try:
        while not stopping() and not node.finished:
            spin_once(0.1)
            node.check_stall()
            if time.monotonic() >= next_diag:
                node.publish_diagnostics()
                next_diag += 1.0
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    if not node.finished:
        print(f"{NODE_NAME}: stopped before the end of the run: no summary", file=sys.stderr)
        return
    node.publish_diagnostics()
    # let the last messages go out before the node goes away
    end = time.monotonic() + 0.2
    while not stopping() and time.monotonic() < end:
        spin_once(0.05)
    raise SystemExit(node.exit_code)


def main(args: list[str] | None = None) -> int:
    """Entry point ``driver_node``: a bad parameter or scenario is one line, exit code 2."""
    return run_node(NODE_NAME, DriverNode, args, spin=spin, help_text=help_text)


if __name__ == "__main__":
    sys.exit(main())
