"""ROS 2 node around :class:`mwm_plant.physics.Plant`: the emulated machine in real time.

Topics (all names relative, so ``--ros-args -r __ns:=/machine2`` runs a second machine):
  publishes  machine_state     mwm_interfaces/MachineState   every 1/publish_rate_hz
             diagnostics       diagnostic_msgs/DiagnosticArray at 1 Hz
             /clock            rosgraph_msgs/Clock (lockstep mode only; global unless remapped:
                               mwm-graph / the launch file use <namespace>/clock)
  subscribes actuator_command  mwm_interfaces/ActuatorCommand
             work_environment  mwm_interfaces/WorkEnvironment (its ``faults``: the scenario's)
             inject_fault      std_msgs/String: runtime faults to add ('TARGET.MODE[=VALUE]'
                               joined by ';'), '-TARGET.MODE' clears one, 'clear' clears all
Services:    ~/reset           std_srvs/Trigger: machine back to rest at the origin, engine idling
                               (node-private: ``/<ns>/plant_node/reset``)
             ~/inject_fault    mwm_interfaces/InjectFault: add / clear runtime faults

Faults: the scenario's (work_environment) and the runtime ones (service, topic) are merged in
the plant (``Plant.active_faults``), applied from the next tick on (in lockstep: the next
tick, so a run stays deterministic) and published in every MachineState.active_faults. A bad
fault text is refused with the reason (service response, a warning) and counted
(diagnostics rejected_faults), never applied in part.

Real-time mode (default): a tick thread wakes at absolute deadlines every 1/``rate_hz`` on
CLOCK_MONOTONIC (``mwm_common.realtime.Deadlines``: no drift, a late wake-up skips the missed
deadlines, counted as ``deadlines_missed``), advances the physics by the monotonic time elapsed
since the last tick (fixed internal step, remainder carried), so the machine never drifts from
wall time, and publishes the state at once; ticks later than 1.5 periods count as overruns; the
real-time factor is machine time over wall time. The garbage collector runs between ticks
only (start-up objects frozen). ``realtime_priority`` (SCHED_FIFO for the node's threads) and
``cpu_affinity`` (the process's CPUs) are off by default; refused (no right), they cost one
warning line and the node goes on with normal scheduling. The executor thread only hands the
inputs over (a lock keeps the plant whole between the two threads).

Lockstep mode (``lockstep: true``): deterministic, as fast as the graph allows. For k = 0, 1, ...
the node publishes /clock = t_k and machine_state stamped t_k, waits for actuator_command
stamped t_k (and work_environment stamped t_k with ``lockstep_wait_environment``), applies them
and advances one tick. A missing answer is asked for again (state re-published) every
``lockstep_retry_s``; after ``lockstep_timeout_s`` the tick proceeds without it (counted), the
command watchdog then acting in machine time. The rules: ``mwm_common.lockstep.PlantClock``.

Command watchdog: with no valid actuator_command for ``command_timeout_s`` (wall time, or
machine time in lockstep), and before the first one, the solenoid currents fall to zero (pump to
neutral as a real EDC does; D8 unpowered = maximum displacement), the engine request to idle and
the park brake is applied (release pressure off); service brake torques keep their last value.
Command fields outside their physical range are saturated (``limits.clamp_command``, counted
per field); a command with a NaN / infinite field is rejected and counted, the last good one
kept until the timeout.

Parameters (``mwm_plant.node_params``, one schema; ``--help`` lists them): the node settings
(read-only at run time), the environment (settable at run time) and the physics parameters of
``mwm_plant/config/plant.yaml`` with their dotted names (``engine.max_power_kw``, ...), defaults
from that file or from ``params_file``; ``--ros-args --params-file`` overrides them. Changes at
run time are validated as a set and rejected with the reason when invalid.
"""

from __future__ import annotations

import functools
import os
import sys
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any, TypeVar

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from std_srvs.srv import Trigger

from mwm_common.counters import SequenceGaps
from mwm_common.lockstep import Advance, PlantClock, Publish, Watchdog, ns_of, ns_to_sec_nsec
from mwm_common.messages import MachineState as MachineStateData
from mwm_common.node_main import check_declared, counting, run_node
from mwm_common.realtime import (
    Deadlines,
    GcBetweenTicks,
    set_affinity,
    set_fifo_priority,
    short_gil_switch,
)
from mwm_common.ros_messages import msg_to_dict, to_msg
from mwm_common.ros_params import changed_values, declare
from mwm_interfaces.msg import ActuatorCommand, MachineState, WorkEnvironment
from mwm_interfaces.srv import InjectFault
from mwm_plant.node_params import ENVIRONMENT, NODE, NODE_NAME, PHYSICS, help_text, physics
from mwm_plant.physics import ParameterError, Plant, load_params, pack
from mwm_plant.physics.limits import RANGED_FIELDS, clamp_command, overspeed
from mwm_plant.physics.params import validate

F = TypeVar("F", bound=Callable[..., Any])


def serialized(method: F) -> F:
    """A callback of the executor thread that touches the plant: under the plant lock, so the
    real-time tick thread never sees it half done (uncontended in lockstep)."""

    @functools.wraps(method)
    def locked(self: PlantNode, *args: Any, **kwargs: Any) -> Any:
        with self.plant_lock:
            return method(self, *args, **kwargs)

    return locked  # type: ignore[return-value]


def state_to_msg(st: dict[str, Any], msg: MachineState) -> MachineState:
    """``Plant.state()`` into a MachineState message (``msg`` is filled and returned)."""
    return to_msg(MachineStateData.from_dict(st), msg)


class PlantNode(Node):
    # lockstep_duration_s over: SystemExit(0) from the callback (the process ends); a composed
    # process (mwm_bringup.compose) that watches ``clock.done`` itself sets it False
    exit_when_done = True

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)  # kwargs: rclpy's (a composed process's cli_args)
        self.plant_lock = threading.RLock()  # the real-time tick thread vs. the callbacks
        # every parameter checked (names, types, ranges) before the node says anything or
        # starts anything: a bad one is the only line (run_node: exit 2)
        node_values = declare(self, NODE)
        self.env_params = declare(self, ENVIRONMENT)
        params_file = node_values["params_file"]
        base = load_params(params_file) if params_file else load_params()
        values = validate(declare(self, physics(base)), source="ROS parameters")
        check_declared(self)  # a misspelt parameter: refused before "ready"
        node_values = self._check_node_params(node_values)
        self.rate_hz = node_values["rate_hz"]
        self.publish_every = max(1, round(self.rate_hz / node_values["publish_rate_hz"]))
        self.command_timeout = node_values["command_timeout_s"]
        self.lockstep = node_values["lockstep"]
        self.lockstep_timeout = node_values["lockstep_timeout_s"]
        self.lockstep_retry = node_values["lockstep_retry_s"]
        self.lockstep_min_subs = node_values["lockstep_min_subscribers"]
        self.lockstep_wait_env = node_values["lockstep_wait_environment"]
        self.lockstep_duration = node_values["lockstep_duration_s"]
        self.max_catch_up = node_values["max_catch_up_s"]
        self.rt_priority = node_values["realtime_priority"]
        self.rt_cpu = node_values["cpu_affinity"]
        self.tick = 1.0 / self.rate_hz

        self.plant = Plant(values)
        self._set_env_params(self.env_params)  # ValueError -> main() reports and exits
        for name, value in {**node_values, **self.env_params}.items():
            self.get_logger().info(f"param {name} = {value!r}")
        for key, value in values.items():
            self.get_logger().debug(f"param {key} = {value!r}")
        self.get_logger().info(
            f"{len(PHYSICS)} physics parameters loaded (step {values['sim.step_s'] * 1e3:.2f} ms)"
        )
        self.add_on_set_parameters_callback(self._on_params)

        reliable = QoSProfile(depth=50, reliability=QoSReliabilityPolicy.RELIABLE)
        self.pub_state = self.create_publisher(MachineState, "machine_state", reliable)
        self.pub_diag = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        self.pub_clock = None
        if self.lockstep:
            clock_qos = QoSProfile(
                depth=10,
                reliability=QoSReliabilityPolicy.RELIABLE,
                durability=QoSDurabilityPolicy.VOLATILE,
            )
            self.pub_clock = self.create_publisher(Clock, "/clock", clock_qos)
        # messages lost before the callbacks (DDS queues under a flood), per topic
        self.gaps_cmd = SequenceGaps()
        self.gaps_env = SequenceGaps()
        self.sub_cmd = self.create_subscription(
            ActuatorCommand,
            "actuator_command",
            counting(self.gaps_cmd, self._on_command, lambda: self.sub_cmd.get_publisher_count()),
            reliable,
        )
        env_publishers = lambda: self.sub_env.get_publisher_count()  # noqa: E731
        self.sub_env = self.create_subscription(
            WorkEnvironment,
            "work_environment",
            counting(self.gaps_env, self._on_environment, env_publishers),
            reliable,
        )
        self.lost_reported = (0, 0)
        self.srv_reset = self.create_service(Trigger, "~/reset", self._on_reset)
        self.srv_fault = self.create_service(InjectFault, "~/inject_fault", self._on_inject_fault)
        self.sub_fault = self.create_subscription(String, "inject_fault", self._on_fault_topic, 10)
        self.fault_requests = 0  # accepted runtime fault requests (service + topic)
        self.rejected_faults = 0
        self.rejected_faults_reported = 0

        # counters and watchdog
        self.states_published = 0
        self.rejected_commands = 0
        self.rejected_environment = 0
        self.clamped = dict.fromkeys((*RANGED_FIELDS, "gear_request"), 0)
        self.clamped_reported = 0
        self.rejected_reported = (0, 0)
        self.commands = 0
        self.overruns = 0
        self.ticks = 0
        self.numeric_faults = 0  # FloatingPointError in the kernel: plant reset
        # no valid command for command_timeout_s: wall time, machine time in lockstep
        self.watchdog = Watchdog(self.command_timeout)
        self.periods: deque[float] = deque(maxlen=6000)  # tick periods of the last minute [s]
        self.kernel_time = 0.0
        self.kernel_ticks = 0
        self.rtf_wall0 = time.monotonic()
        self.rtf_sim0 = 0.0
        self.rtf = 0.0
        self.msg = MachineState()
        self._apply_timeout()  # start in the safe state

        self.create_timer(1.0, self._publish_diagnostics)
        self.clock: PlantClock[ActuatorCommand, WorkEnvironment] = PlantClock(
            self.tick,
            retry_s=self.lockstep_retry,
            timeout_s=self.lockstep_timeout,
            wait_environment=self.lockstep_wait_env,
            duration_s=self.lockstep_duration,
            ready=self._graph_connected,
        )
        if self.lockstep:
            self.create_timer(0.01, self._lockstep_watch)
        else:
            self._start_realtime()
        self.get_logger().info(
            f"plant_node ready ({'lockstep' if self.lockstep else 'real time'}, "
            f"{self.rate_hz:g} Hz tick)"
        )

    def _check_node_params(self, values: dict[str, Any]) -> dict[str, Any]:
        """The node settings (checked against NODE by ``declare``), publish_rate_hz capped."""
        if values["publish_rate_hz"] > values["rate_hz"]:
            # e.g. -p rate_hz:=10 alone: the state cannot come faster than the ticks
            self.get_logger().warning(
                f"publish_rate_hz {values['publish_rate_hz']:g} is above rate_hz"
                f" {values['rate_hz']:g}: machine_state is published every tick"
            )
            values["publish_rate_hz"] = values["rate_hz"]
        cpus = sorted(os.sched_getaffinity(0))
        if values["cpu_affinity"] >= 0 and values["cpu_affinity"] not in cpus:
            raise ValueError(
                f"cpu_affinity: CPU {values['cpu_affinity']} is not available (allowed: -1 ="
                f" every CPU, or one of {cpus})"
            )
        return values

    # ------------------------------------------------------------------ inputs
    @property
    def cmd_timed_out(self) -> bool:
        return self.watchdog.expired

    @property
    def timeouts(self) -> int:
        return self.watchdog.expiries

    @property
    def lockstep_timeouts(self) -> int:
        return self.clock.timeouts

    @serialized
    def _on_command(self, msg: ActuatorCommand) -> None:
        if self.lockstep:
            self._lockstep_advance(self.clock.command(ns_of(msg.header.stamp), msg))
        elif self._apply_command(msg):
            self._command_valid(time.monotonic())

    def _apply_command(self, msg: ActuatorCommand) -> bool:
        """Apply a command, each field saturated to its physical range (counted per field);
        a NaN / infinite field rejects it (counted) and the last command stays in force."""
        try:
            cmd, clamped = clamp_command(msg_to_dict(msg, stamp=False), self.plant.p)
            self.plant.set_command(**cmd)
        except ValueError as exc:
            self.rejected_commands += 1
            self.get_logger().warning(
                f"actuator_command rejected ({self.rejected_commands}): {exc}",
                throttle_duration_sec=1.0,
            )
            return False
        self.commands += 1
        for name in clamped:
            self.clamped[name] += 1
        if clamped:
            self.get_logger().warning(
                f"actuator_command saturated to the physical range: {', '.join(clamped)}",
                throttle_duration_sec=1.0,
            )
        return True

    @serialized
    def _on_environment(self, msg: WorkEnvironment) -> None:
        if self.lockstep:
            self._lockstep_advance(self.clock.environment(ns_of(msg.header.stamp), msg))
        else:
            self._apply_environment(msg)

    def _apply_environment(self, msg: WorkEnvironment) -> bool:
        try:
            env = msg_to_dict(msg, stamp=False)
            env["surface"] = env["surface"] or self.plant.surface  # "" = keep the surface
            self.plant.set_environment(**env)
        except ValueError as exc:
            self.rejected_environment += 1
            self.get_logger().warning(
                f"work_environment rejected: {exc}", throttle_duration_sec=1.0
            )
            return False
        return True

    def _set_env_params(self, v: dict[str, Any]) -> None:
        """Apply the environment parameters (checked against ENVIRONMENT); ValueError names a
        value outside the machine's envelope."""
        self.plant.set_environment(
            surface=v["environment.surface"],
            slope=v["environment.slope_rad"],
            rolling_resistance=v["environment.rolling_resistance"],
            loading_force=v["environment.loading_force_n"],
            payload_mass=v["environment.payload_kg"],
        )

    def _fault_request(self, faults: str, clear: bool, duration: float) -> tuple[bool, str]:
        """Apply one runtime fault request to the plant: (accepted, message). A bad request
        changes nothing; it is counted and logged."""
        try:
            if clear:
                active = self.plant.clear_faults(faults)
                what = f"cleared {faults.strip() or 'all runtime faults'}"
            else:
                if not faults.strip():
                    raise ValueError("no fault given (e.g. edc_a.open; 'clear' clears all)")
                active = self.plant.inject_faults(faults, duration)
                what = f"injected {faults.strip()}" + (f" for {duration:g} s" if duration else "")
        except ValueError as exc:  # FaultError included
            self.rejected_faults += 1
            self.get_logger().warning(f"fault request refused ({self.rejected_faults}): {exc}")
            return False, str(exc)
        self.fault_requests += 1
        msg = f"{what}; runtime faults: {active or 'none'}"
        self.get_logger().info(msg)
        return True, msg

    @serialized
    def _on_inject_fault(
        self, req: InjectFault.Request, resp: InjectFault.Response
    ) -> InjectFault.Response:
        resp.accepted, resp.message = self._fault_request(req.faults, req.clear, req.duration)
        resp.active_faults = self.plant.runtime_faults
        return resp

    @serialized
    def _on_fault_topic(self, msg: String) -> None:
        """inject_fault topic: 'F[;F..]' adds, '-F[;-F..]' clears those, 'clear' clears all."""
        text = msg.data.strip()
        if text == "clear":
            self._fault_request("", True, 0.0)
        elif text.startswith("-"):
            self._fault_request(";".join(p.strip().lstrip("-") for p in text.split(";")), True, 0.0)
        else:
            self._fault_request(text, False, 0.0)

    @serialized
    def _on_reset(self, _req: Trigger.Request, resp: Trigger.Response) -> Trigger.Response:
        self._reset_plant()
        resp.success = True
        resp.message = "plant reset: at rest at the origin, engine idling, first gear"
        self.get_logger().info(resp.message)
        return resp

    def _reset_plant(self) -> None:
        """At rest at the origin, the environment of the parameters, the safe state; in lockstep
        the clock starts again at t = 0 (the subscribers see machine time go backwards)."""
        self.plant.reset()
        self._set_env_params(self.env_params)
        self._apply_timeout()
        self.clock.restart()

    @serialized
    def _on_params(self, params: list[Parameter]) -> SetParametersResult:
        """Physics and environment parameters change at run time, checked against the schema
        and validated as a set (the node settings are read-only: rclpy refuses them)."""
        packed = None
        try:
            env = changed_values(params, ENVIRONMENT)
            changes = changed_values(params, PHYSICS)
            values = dict(self.plant.params)
            if changes:
                values = validate({**values, **changes}, source="parameter change")
                packed = pack(values)
        except ParameterError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        if env:
            new_env = {**self.env_params, **env}
            saved = self.plant.environment_snapshot()
            try:
                self._set_env_params(new_env)
            except ValueError as exc:
                self.plant.restore_environment(saved)
                return SetParametersResult(successful=False, reason=str(exc))
            self.env_params = new_env
            self.get_logger().info(f"environment changed: {env}")
        if packed is not None:
            self.plant.set_params(values)
            self.get_logger().info(f"physics parameters changed: {changes}")
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------ watchdog
    def _command_valid(self, t: float) -> None:
        """A valid command was applied at t (wall time, or machine time in lockstep)."""
        if self.watchdog.feed(t):
            self.get_logger().info("actuator_command received: watchdog released")

    def _apply_timeout(self) -> None:
        """The safe state: currents zero, engine idle, park brake applied."""
        self.plant.set_command(
            pump_current_a=0.0,
            pump_current_b=0.0,
            motor_current=0.0,
            engine_speed_request=self.plant.idle_speed,
            gear_request=0,
            park_brake_release=False,
        )
        if self.watchdog.expire():
            self.get_logger().warning(
                "actuator_command timeout: solenoid currents zero, park brake applied"
            )

    def _advance_plant(self, duration: float) -> None:
        """Advance the physics; a numeric fault (never seen in the envelope) resets the plant,
        counted (diagnostics numeric_faults), in real time and in lockstep alike."""
        t0 = time.perf_counter()
        try:
            self.plant.advance(duration)
        except FloatingPointError as exc:
            self.numeric_faults += 1
            self.get_logger().error(f"{exc}; resetting the plant ({self.numeric_faults})")
            self._reset_plant()
        self.kernel_time += time.perf_counter() - t0
        self.kernel_ticks += 1
        self.ticks += 1

    # ------------------------------------------------------------------ real time
    def _start_realtime(self) -> None:
        """The tick thread (absolute deadlines), the GC between ticks, the CPU affinity."""
        if self.rt_cpu >= 0:
            warning = set_affinity({self.rt_cpu})
            if warning:
                self.get_logger().warning(warning)
        short_gil_switch()  # the tick thread waits for the executor's GIL 0.5 ms at most
        if self.rt_priority:  # every thread: the tick thread needs the executor's GIL too
            warning = set_fifo_priority(self.rt_priority)
            if warning:
                self.get_logger().warning(warning)
        self.gc_ticks = GcBetweenTicks()
        self.gc_ticks.start()  # start-up garbage collected and frozen before the first tick
        self.deadlines = Deadlines(self.tick)
        self.last_tick = self.deadlines.next - self.tick
        self._rt_stop = threading.Event()
        self._rt_error: BaseException | None = None
        # an exception of the tick thread ends the node from the executor thread (loudly)
        self._rt_failed = self.create_guard_condition(self._raise_realtime_error)
        self._rt_thread = threading.Thread(
            target=self._realtime_loop, name="plant-tick", daemon=True
        )
        self._rt_thread.start()

    def _realtime_loop(self) -> None:
        try:
            while not self._rt_stop.is_set():
                self.deadlines.wait()
                if self._rt_stop.is_set():
                    break
                with self.plant_lock:
                    self._realtime_tick()
                self.gc_ticks.after_tick()
        except BaseException as exc:  # noqa: BLE001 - handed to the executor thread
            if self._rt_stop.is_set() or not self.context.ok():
                return  # shutting down: the publisher's context went away
            self._rt_error = exc
            self._rt_failed.trigger()
        finally:
            self.gc_ticks.stop()

    def _raise_realtime_error(self) -> None:
        if self._rt_error is not None:
            raise self._rt_error

    def destroy_node(self) -> None:
        stop = getattr(self, "_rt_stop", None)
        if stop is not None:
            stop.set()
            self._rt_thread.join(2.0)
        super().destroy_node()

    def _realtime_tick(self) -> None:
        now = time.monotonic()
        elapsed = now - self.last_tick
        self.last_tick = now
        self.periods.append(elapsed)
        if elapsed > 1.5 * self.tick:
            self.overruns += 1
        if self.watchdog.due(now):
            self._apply_timeout()
        self._advance_plant(min(elapsed, self.max_catch_up))
        if self.ticks % self.publish_every == 0:
            self._publish_state(self.get_clock().now().to_msg())

    # ------------------------------------------------------------------ lockstep
    def _graph_connected(self) -> bool:
        return (
            self.pub_state.get_subscription_count() >= self.lockstep_min_subs
            and self.count_publishers(self.sub_cmd.topic_name) > 0
        )

    def _lockstep_publish(self) -> None:
        sec, nanosec = ns_to_sec_nsec(self.clock.t_ns)
        stamp = Time(sec=sec, nanosec=nanosec)
        assert self.pub_clock is not None
        self.pub_clock.publish(Clock(clock=stamp))
        self._publish_state(stamp)

    def _lockstep_watch(self) -> None:
        event = self.clock.poll()
        if event is Publish.START:
            self.get_logger().info("lockstep: graph connected, starting at t = 0")
        if isinstance(event, Publish):
            self._lockstep_publish()  # the first time, or a lost message / late subscriber
        elif event is not None:
            self.get_logger().warning(
                f"lockstep: no answer for t = {event.t:.2f} s within "
                f"{self.lockstep_timeout} s; going on without it"
            )
            self._lockstep_advance(event)

    def _lockstep_advance(self, adv: Advance[ActuatorCommand, WorkEnvironment] | None) -> None:
        """Tick k is complete (or timed out): apply its answers, advance, publish t_{k+1}."""
        if adv is None:
            return
        if adv.environment is not None:
            self._apply_environment(adv.environment)
        if adv.command is not None and self._apply_command(adv.command):
            self._command_valid(adv.t)
        if self.watchdog.due(adv.t):
            self._apply_timeout()
        self._advance_plant(self.tick)
        if not self.clock.started:
            return  # a numeric fault reset the plant: the clock starts again at t = 0
        self._lockstep_publish()
        if adv.done:
            self.get_logger().info(f"lockstep: {self.lockstep_duration} s done")
            if self.exit_when_done:
                raise SystemExit(0)

    # ------------------------------------------------------------------ outputs
    def _publish_state(self, stamp: Any) -> None:
        msg = state_to_msg(self.plant.state(), self.msg)
        msg.header.stamp = stamp
        msg.header.frame_id = "base_link"
        self.pub_state.publish(msg)
        self.states_published += 1

    def _publish_diagnostics(self) -> None:
        now = time.monotonic()
        sim = self.plant.time
        dw = now - self.rtf_wall0
        if dw > 0:
            self.rtf = (sim - self.rtf_sim0) / dw
        self.rtf_wall0, self.rtf_sim0 = now, sim
        with self.plant_lock:  # one consistent state; the rest reads counters only
            st = self.plant.state()
            over = overspeed(st, self.plant.params)
        ok, warn, error = 0, 1, 2  # DiagnosticStatus levels (bytes in rclpy)
        level = ok
        msgs = []
        if st["engine_stalled"]:
            level = error
            msgs.append("engine stalled")
        if self.cmd_timed_out:
            level = max(level, warn)
            msgs.append("command timeout: currents zero, park brake applied")
        if st["relief_valve_open"]:
            level = max(level, warn)
            msgs.append("relief valve open")
        rejected = (self.rejected_commands, self.rejected_environment)
        if rejected != self.rejected_reported:
            level = max(level, warn)
            msgs.append(
                f"rejected: {rejected[0] - self.rejected_reported[0]} actuator_command,"
                f" {rejected[1] - self.rejected_reported[1]} work_environment"
            )
        self.rejected_reported = rejected
        n_clamped = sum(self.clamped.values())
        if n_clamped > self.clamped_reported:
            level = max(level, warn)
            msgs.append(f"{n_clamped - self.clamped_reported} command field(s) saturated")
        self.clamped_reported = n_clamped
        lost = (self.gaps_cmd.lost, self.gaps_env.lost)
        if lost != self.lost_reported:
            level = max(level, warn)
            msgs.append(
                f"messages lost before the callbacks: {lost[0] - self.lost_reported[0]}"
                f" actuator_command, {lost[1] - self.lost_reported[1]} work_environment"
            )
        self.lost_reported = lost
        if self.rejected_faults != self.rejected_faults_reported:
            level = max(level, warn)
            msgs.append(
                f"{self.rejected_faults - self.rejected_faults_reported} fault request(s) refused"
            )
        self.rejected_faults_reported = self.rejected_faults
        if st["active_faults"]:
            level = max(level, warn)
            msgs.append(f"faults active: {st['active_faults']}")
        lifted = [a for a in ("front", "rear") if st[f"{a}_normal_force"] <= 0.0]
        if lifted:  # the machine would tip: the 2D body only clips the normal force at 0
            level = max(level, warn)
            msgs.append(f"{' and '.join(lifted)} axle lifted")
        if over:
            level = error
            msgs.append("overspeed: " + ", ".join(over))
        step_us = self.kernel_time / max(self.kernel_ticks, 1) * 1e6
        self.kernel_time, self.kernel_ticks = 0.0, 0
        per = sorted(self.periods)
        p50 = per[len(per) // 2] if per else 0.0
        p99 = per[min(len(per) - 1, int(0.99 * len(per)))] if per else 0.0
        values = {
            "sim_time_s": f"{sim:.3f}",
            "tick_period_p50_ms": f"{p50 * 1e3:.3f}",
            "tick_period_p99_ms": f"{p99 * 1e3:.3f}",
            "tick_period_max_ms": f"{(per[-1] if per else 0.0) * 1e3:.3f}",
            "real_time_factor": f"{self.rtf:.3f}",
            "overruns": str(self.overruns),
            "deadlines_missed": str(self.deadlines.missed if not self.lockstep else 0),
            "tick_cost_us": f"{step_us:.1f}",
            "engine_stalled": str(st["engine_stalled"]),
            "relief_valve_open": str(st["relief_valve_open"]),
            "pressure_override_active": str(st["pressure_override_active"]),
            "command_timeout": str(self.cmd_timed_out),
            "park_brake_applied": str(st["park_brake_applied"]),
            "park_brake_torque_nm": f"{st['park_brake_torque']:.0f}",
            "command_timeouts": str(self.timeouts),
            "commands_received": str(self.commands),
            "states_published": str(self.states_published),
            "rejected_commands": str(self.rejected_commands),
            "rejected_environment": str(self.rejected_environment),
            **{f"clamped.{k}": str(v) for k, v in self.clamped.items()},
            "actuator_command.received": str(self.gaps_cmd.received),
            "actuator_command.lost": str(self.gaps_cmd.lost),
            "work_environment.received": str(self.gaps_env.received),
            "work_environment.lost": str(self.gaps_env.lost),
            "overspeed": "; ".join(over) or "none",
            "axle_lifted": " ".join(lifted) or "none",
            "lockstep_timeouts": str(self.lockstep_timeouts),
            "numeric_faults": str(self.numeric_faults),
            "active_faults": st["active_faults"] or "none",
            "runtime_faults": self.plant.runtime_faults or "none",
            "fault_requests": str(self.fault_requests),
            "rejected_faults": str(self.rejected_faults),
            "energy_balance_error_j": f"{st['energy']['balance_error']:.1f}",
        }
        status = DiagnosticStatus(
            level=bytes([level]),
            name=f"{self.get_fully_qualified_name()}: plant",
            message="; ".join(msgs) or "ok",
            hardware_id="mwm_plant",
            values=[KeyValue(key=k, value=v) for k, v in values.items()],
        )
        arr = DiagnosticArray(status=[status])
        arr.header.stamp = self.get_clock().now().to_msg()
        self.pub_diag.publish(arr)


def main(args: list[str] | None = None) -> int:
    return run_node(NODE_NAME, PlantNode, args, help_text=help_text)


if __name__ == "__main__":
    sys.exit(main())
