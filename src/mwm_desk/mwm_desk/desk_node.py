"""desk_node: the ROS 2 shell of the live control desk (the web page: :mod:`mwm_desk.page`).

Subscribes ``machine_state``, ``actuator_command``, ``controller_status`` (best effort: they
match any publisher) and ``diagnostics``; publishes ``operator_input`` at ``publish_rate_hz``
while a page commands (:mod:`mwm_desk.commander`: nothing while no page sends its heartbeat, so
that the controller's operator watchdog holds the machine) and ``work_environment`` (on each
change, and every second while a page commands). Calls plant_node's ``inject_fault`` service
(the fault panel) and starts a ``recorder_node`` of its own for the record button (SIGINT ends
it: the recording is closed). All names are relative.

Threads: rclpy spins in the main thread (run_node: SIGINT / SIGTERM end it, exit 0); the web
server (NiceGUI on uvicorn, its own event loop) runs in a second thread on a socket bound before
the node is up: a port in use or an address that cannot be bound is one line, exit 2. When the
node stops, the server is told to exit and joined; a server that dies ends the node (exit 1).
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from datetime import datetime
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data

from mwm_common.errors import UserError
from mwm_common.node_main import check_declared, run_node
from mwm_common.ros_messages import to_msg
from mwm_common.ros_params import declare
from mwm_interfaces.msg import (
    ActuatorCommand,
    ControllerStatus,
    MachineState,
    OperatorInput,
    WorkEnvironment,
)

from .commander import Commander, EnvironmentLimits
from .params import NODE_NAME, SCHEMA, help_text
from .reference import Reference, load_reference
from .telemetry import Telemetry

FAULT_SERVICE = "plant_node/inject_fault"
SERVICE_TIMEOUT_S = 3.0


def bind(host: str, port: int) -> socket.socket:
    """The server's listening socket; UserError naming the parameter when it cannot be had."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as exc:
        sock.close()
        if exc.errno == 98:  # EADDRINUSE
            raise UserError(
                f"desk_port: {port} on {host} is in use (another desk or server): choose "
                "another with -p desk_port:=N (mwm-graph --desk-port N)"
            ) from None
        raise UserError(f"desk_host: cannot serve on {host}:{port}: {exc.strerror}") from None
    sock.listen(128)
    return sock


class DeskNode(Node):
    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        values = declare(self, SCHEMA)
        check_declared(self)
        self.values = values
        self.rate_hz = float(values["plot_rate_hz"])
        self.commander = Commander(
            EnvironmentLimits(values["plant_params"]), timeout_s=values["commander_timeout_s"]
        )
        self.telemetry = Telemetry(window_s=values["window_s"], rate_hz=self.rate_hz)
        self.reference: Reference | None = (
            load_reference(values["reference"]) if values["reference"] else None
        )
        self._recorder: subprocess.Popen[bytes] | None = None
        self._record_path = ""
        self._record_lock = threading.Lock()
        self.sock = bind(values["desk_host"], int(values["desk_port"]))

        # raw (serialised) messages: a callback only keeps the latest bytes; they are decoded
        # plot_rate_hz times a second (_sample), not at the topics' 100 Hz
        sensor = qos_profile_sensor_data
        self._raw: dict[str, bytes] = {}
        self._types = {
            "actuator_command": ActuatorCommand,
            "controller_status": ControllerStatus,
            "machine_state": MachineState,  # last: a sample takes the others' latest
        }
        for topic, cls in self._types.items():
            self.create_subscription(
                cls, topic, lambda m, t=topic: self._raw.__setitem__(t, m), sensor, raw=True
            )
        self.create_subscription(
            DiagnosticArray, "diagnostics", self._on_diagnostics, QoSProfile(depth=200)
        )
        self.pub_op = self.create_publisher(OperatorInput, "operator_input", 10)
        self.pub_env = self.create_publisher(WorkEnvironment, "work_environment", 10)
        from mwm_interfaces.srv import InjectFault

        self._srv_type = InjectFault
        self.fault_client = self.create_client(InjectFault, FAULT_SERVICE)
        self._env_generation = -1
        self._env_sent = 0.0
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / values["publish_rate_hz"], self._publish, clock=steady)
        self.create_timer(1.0 / self.rate_hz, self._sample, clock=steady)
        self.create_timer(0.5, self._watch_server, clock=steady)
        self._start_server()
        url_host = values["desk_host"] if values["desk_host"] != "0.0.0.0" else "127.0.0.1"
        self.get_logger().info(
            f"desk_node ready: the desk is on http://{url_host}:{values['desk_port']}/"
            + (" (bound to every interface: 0.0.0.0)" if values["desk_host"] == "0.0.0.0" else "")
        )

    # ------------------------------------------------------------------ server
    def _start_server(self) -> None:
        import uvicorn
        from fastapi import FastAPI
        from nicegui import ui

        from .page import build

        app = FastAPI()
        build(self)
        ui.run_with(
            app,
            title="mwm-hil desk",
            show_welcome_message=False,
            # socket.io pings every 24 s, 12 s to answer: a loaded machine keeps its pages
            reconnect_timeout=30.0,
            binding_refresh_interval=None,  # no bindings: the page's timer updates it
            # no Tailwind runtime in the browser (it rescans the page on every change: a
            # loaded machine's browser then misses the heartbeat); Quasar classes and styles
            tailwind=False,
        )
        config = uvicorn.Config(app, log_level="warning", ws="wsproto", lifespan="on")
        self.server = uvicorn.Server(config)
        self._stopping = False
        self.server_thread = threading.Thread(
            target=self.server.run, kwargs={"sockets": [self.sock]}, name="desk-web", daemon=True
        )
        self.server_thread.start()

    def _watch_server(self) -> None:
        if not self._stopping and not self.server_thread.is_alive():
            print(f"{NODE_NAME}: the web server stopped", file=sys.stderr, flush=True)
            raise SystemExit(1)

    # ------------------------------------------------------------------ ROS side
    def _stamp_ns(self) -> int:
        return int(self.get_clock().now().nanoseconds)

    def _publish(self) -> None:
        ns = self._stamp_ns()
        op = self.commander.operator_input(ns)
        if op is not None:
            self.pub_op.publish(to_msg(op))
        now = time.monotonic()
        gen = self.commander.env_generation
        if gen != self._env_generation or (op is not None and now - self._env_sent >= 1.0):
            self._env_generation = gen
            self._env_sent = now
            self.pub_env.publish(to_msg(self.commander.environment(ns)))

    def _sample(self) -> None:
        from rclpy.serialization import deserialize_message

        raw, self._raw = self._raw, {}
        latest = {t: deserialize_message(raw[t], cls) for t, cls in self._types.items() if t in raw}
        if latest:
            self.telemetry.update(latest)

    def _on_diagnostics(self, msg: Any) -> None:
        now = time.monotonic()
        for st in msg.status:
            values = {kv.key: kv.value for kv in st.values}
            level = st.level if isinstance(st.level, int) else int.from_bytes(st.level, "little")
            self.telemetry.add_status(st.name, level, st.message, values, now)

    # ------------------------------------------------------------------ page actions
    def inject_fault(self, faults: str, clear: bool, duration: float) -> str:
        """Call plant_node's inject_fault (from the page's worker thread): its answer."""
        if not self.fault_client.wait_for_service(timeout_sec=SERVICE_TIMEOUT_S):
            return f"no plant answers on {self.fault_client.srv_name}"
        req = self._srv_type.Request(faults=faults, clear=clear, duration=float(duration))
        done = threading.Event()
        fut = self.fault_client.call_async(req)
        fut.add_done_callback(lambda _f: done.set())
        if not done.wait(SERVICE_TIMEOUT_S) or fut.result() is None:
            return f"{self.fault_client.srv_name} did not answer"
        res = fut.result()
        state = "done" if res.accepted else "refused"
        return f"{state}: {res.message}; active: {res.active_faults or 'none'}"

    def recording(self) -> str:
        with self._record_lock:
            rec = self._recorder
            return self._record_path if rec is not None and rec.poll() is None else ""

    def toggle_recording(self) -> str:
        with self._record_lock:
            if self._recorder is not None and self._recorder.poll() is None:
                return self._stop_recorder()
            from mwm_bringup.run import executable

            stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
            path = Path(self.values["record_dir"]) / f"desk-{stamp}"
            path.parent.mkdir(parents=True, exist_ok=True)
            ns = self.get_namespace()
            args = [
                executable("mwm_bringup", "recorder_node"),
                "--ros-args",
                "-r",
                "__node:=desk_recorder",
                *(["-r", f"__ns:={ns}"] if ns not in ("", "/") else []),
                "-p",
                f"output:={path}",
            ]
            log = open(f"{path}.log", "wb")
            self._recorder = subprocess.Popen(
                args,
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
            log.close()
            self._record_path = str(path)
            return f"recording to {path}"

    def _stop_recorder(self) -> str:
        rec = self._recorder
        if rec is None:
            return "not recording"
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if rec.poll() is not None:
                break
            os.killpg(rec.pid, sig)
            try:
                rec.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                continue
        self._recorder = None
        return f"recorded {self._record_path} (exit {rec.returncode})"

    def load_reference(self, folder: str) -> str:
        try:
            self.reference = load_reference(folder.strip())
        except UserError as exc:
            return str(exc)
        return self.reference.label

    def destroy_node(self) -> None:
        self._stopping = True
        server = getattr(self, "server", None)
        if server is not None:
            server.should_exit = True
            self.server_thread.join(timeout=5.0)
        with self._record_lock:
            self._stop_recorder()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    return run_node(NODE_NAME, DeskNode, args, help_text=help_text)


if __name__ == "__main__":
    sys.exit(main())
