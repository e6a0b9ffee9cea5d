"""`mwm-graph`'s live health monitor: the nodes' ``diagnostics`` into a :class:`~.health.Health`.

A ROS node ``mwm_graph_monitor`` in the graph's namespace, in a context of its own (no signal
handlers: Ctrl-C stays mwm-graph's), spun in a daemon thread. It only subscribes
``diagnostics`` (reliable, depth 200); it takes no part in the lockstep. It keeps the scenario
driver's latest values for mwm-graph's progress line (:mod:`.progress`).
"""

from __future__ import annotations

import threading
import time

from .health import Health
from .progress import DRIVER_STATUS_SUFFIX


class GraphMonitor:
    def __init__(self, namespace: str, health: Health) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile
        from rclpy.signals import SignalHandlerOptions

        self.health = health
        self._lock = threading.Lock()
        self._driver: dict[str, str] | None = None
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(
            "mwm_graph_monitor", namespace=namespace or "/", context=self.context
        )
        self.node.create_subscription(
            DiagnosticArray, "diagnostics", self._on_diagnostics, QoSProfile(depth=200)
        )
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, name="mwm-graph-monitor", daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        try:
            while self.context.ok():
                self.executor.spin_once(timeout_sec=0.1)
        except Exception:  # noqa: BLE001 - the context went down while spinning
            pass

    def _on_diagnostics(self, msg: object) -> None:
        now = time.monotonic()
        with self._lock:
            for st in msg.status:  # type: ignore[attr-defined]
                values = {kv.key: kv.value for kv in st.values}
                self.health.add(now, st.name, values)
                if st.name.endswith(DRIVER_STATUS_SUFFIX):
                    self._driver = values

    def driver_values(self) -> dict[str, str] | None:
        """The scenario driver's latest diagnostic values (None: none received yet)."""
        with self._lock:
            return dict(self._driver) if self._driver is not None else None

    def verdict(self, end: float | None = None) -> dict[str, object]:
        with self._lock:
            return self.health.verdict(end)

    def stop(self) -> None:
        try:
            self.context.try_shutdown()
        except Exception:  # noqa: BLE001
            pass
        self._thread.join(timeout=2.0)
        try:
            self.executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
        except Exception:  # noqa: BLE001
            pass
