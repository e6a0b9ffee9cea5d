"""A user-space CAN bus for tests and demos: the python-can-remote hub as a subprocess.

``python -m can_remote -i virtual -c NAME -H 127.0.0.1 -p PORT`` relays frames between its
websocket clients like a SocketCAN bus (no echo to the sender, order kept, 29-bit IDs intact).
Clients use ``can.Bus(interface="remote", channel="ws://127.0.0.1:PORT/")``.

    with CanHub() as hub:
        bus = can.Bus(**hub.bus_kwargs())

The hub listens on loopback only.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import time
import uuid
from types import TracebackType


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class CanHub:
    def __init__(self, port: int | None = None, channel: str | None = None) -> None:
        self.port = port or free_port()
        self.channel = channel or f"mwm-{uuid.uuid4().hex[:8]}"
        self.proc: subprocess.Popen[bytes] | None = None

    @property
    def url(self) -> str:
        return f"ws://127.0.0.1:{self.port}/"

    def bus_kwargs(self) -> dict[str, str]:
        return {"interface": "remote", "channel": self.url}

    def start(self, timeout: float = 10.0) -> CanHub:
        cmd = [
            sys.executable,
            "-m",
            "can_remote",
            "-i",
            "virtual",
            "-c",
            self.channel,
            "-H",
            "127.0.0.1",
            "-p",
            str(self.port),
        ]
        self.proc = subprocess.Popen(
            cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL
        )
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"CAN hub exited with {self.proc.returncode}")
            try:
                with socket.create_connection(("127.0.0.1", self.port), timeout=0.2):
                    return self
            except OSError:
                time.sleep(0.05)
        self.stop()
        raise TimeoutError(f"CAN hub not listening on port {self.port} after {timeout} s")

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        self.proc = None

    def __enter__(self) -> CanHub:
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()


def main(argv: list[str] | None = None) -> int:
    """``can_hub [--port PORT] [--channel NAME]`` (``python -m mwm_can_bridge.hub [PORT]``):
    run a hub until Ctrl-C / SIGTERM. Prints ``CAN hub ready: ws://127.0.0.1:PORT/`` once it
    listens (mwm-graph waits for that line). Arguments after ``--ros-args`` are ignored."""
    import argparse
    import signal

    args = list(sys.argv[1:] if argv is None else argv)
    if "--ros-args" in args:
        args = args[: args.index("--ros-args")]
    ap = argparse.ArgumentParser(prog="can_hub", description="user-space CAN hub (loopback)")
    ap.add_argument("port_pos", nargs="?", type=int, default=0, help=argparse.SUPPRESS)
    ap.add_argument("--port", type=int, default=0, help="TCP port (default: a free one)")
    ap.add_argument("--channel", default=None, help="the hub's virtual channel name")
    a = ap.parse_args(args)
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    try:
        hub = CanHub(a.port or a.port_pos or None, a.channel).start()
    except (RuntimeError, TimeoutError, OSError) as exc:
        print(f"can_hub: {exc}", file=sys.stderr)
        return 1
    print(f"CAN hub ready: {hub.url} (channel {hub.channel}); Ctrl-C stops", flush=True)
    try:
        assert hub.proc is not None
        code = hub.proc.wait()
        if code:
            print(f"can_hub: the hub process exited with {code}", file=sys.stderr)
            return 1
    except KeyboardInterrupt:
        pass
    finally:
        hub.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
