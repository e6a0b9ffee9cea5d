"""The CAN bus of the graph's bridges: one function decides interface, channel and bitrate.

:func:`resolve_can_bus` takes each of interface, channel and bitrate from the first source that
gives it, in this order (the precedence, documented in the README):

1. the command line (``mwm-graph --can-interface/--can-channel/--can-bitrate``, the launch
   arguments ``can_interface`` / ``can_channel`` / ``can_bitrate``); ``--can-hub`` sets
   interface ``remote`` and the hub's ``ws://127.0.0.1:PORT/`` channel (and refuses an
   interface or channel given as well);
2. the bridge's parameter file (``--can-params``, section ``can_bridge_node``);
3. python-can's own configuration (``can.util``: the environment variables ``CAN_INTERFACE``,
   ``CAN_CHANNEL``, ``CAN_BITRATE``, then the files ``~/can.conf``, ``~/.canrc``, ``can.ini``
   ... that python-can reads, section ``[default]``);
4. the bridge's defaults (``mwm_can_bridge.params.SCHEMA``: socketcan, vcan0, 250000 bit/s).

The result is printed by ``mwm-graph`` (``mwm-graph: CAN bus socketcan vcan0 250000 bit/s
(interface: command line, channel: python-can configuration, ...)``) and handed to every bridge
as ``-p interface:=... channel:=... bitrate:=...``. No ROS import.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from .graph import GraphConfig, hub_url

CLI, FILE, PYTHON_CAN, DEFAULT, HUB = (
    "command line",
    "--can-params file",
    "python-can configuration",
    "bridge default",
    "--can-hub",
)
KEYS = ("interface", "channel", "bitrate")


@dataclass(frozen=True)
class CanBus:
    interface: str
    channel: str
    bitrate: int
    sources: dict[str, str] = field(default_factory=dict)  # key -> where it came from

    def text(self) -> str:
        where = ", ".join(f"{k}: {self.sources[k]}" for k in KEYS)
        return f"CAN bus {self.interface} {self.channel} {self.bitrate} bit/s ({where})"

    def configure(self, cfg: GraphConfig, hub_port: int) -> GraphConfig:
        """``cfg`` with this bus for its bridges and the hub's port (mwm-graph, launch file)."""
        return replace(
            cfg,
            can_interface=self.interface,
            can_channel=self.channel,
            can_bitrate=self.bitrate,
            can_hub_port=hub_port,
        )


def python_can_config() -> dict[str, Any]:
    """What python-can's configuration gives, without defaults (the bridge's core reads it:
    ``mwm_can_bridge.j1939.bus.python_can_config``)."""
    from mwm_can_bridge.j1939.bus import python_can_config as read

    return read(KEYS)


def resolve_can_bus(
    interface: str = "",
    channel: str = "",
    bitrate: int = 0,
    hub_port: int = 0,
    can_params: str = "",
    pycan: dict[str, Any] | None = None,
) -> CanBus:
    """Interface, channel and bitrate of the bridges, each from the first source that gives it
    (see the module docstring). ``pycan``: python-can's configuration (default: read it).
    ValueError (one line) for a hub with an interface or channel, or a bad bitrate."""
    from mwm_can_bridge.params import SCHEMA

    cli: dict[str, Any] = {"interface": interface, "channel": channel, "bitrate": bitrate}
    if hub_port:
        if interface or channel:
            given = "--can-interface" if interface else "--can-channel"
            raise ValueError(
                f"{given} and --can-hub: the hub is the bus (interface remote, channel "
                f"{hub_url(hub_port)}); give one of them"
            )
        cli.update(interface="remote", channel=hub_url(hub_port))
    file_values: dict[str, Any] = {}
    if can_params:
        from mwm_common.schema import load_section

        file_values = load_section(can_params, "can_bridge_node")
    config = python_can_config() if pycan is None else pycan
    defaults = SCHEMA.defaults()
    values: dict[str, Any] = {}
    sources: dict[str, str] = {}
    for k in KEYS:
        top = HUB if hub_port and k != "bitrate" else CLI
        for src, d in ((top, cli), (FILE, file_values), (PYTHON_CAN, config), (DEFAULT, defaults)):
            v = d.get(k)
            if v not in (None, "", 0):
                values[k], sources[k] = v, src
                break
    try:
        rate = int(values["bitrate"])
    except (TypeError, ValueError):
        raise ValueError(
            f"can bitrate: {values['bitrate']!r} (from the {sources['bitrate']}) is not an "
            "integer bit rate, e.g. 250000"
        ) from None
    SCHEMA.validate({"bitrate": rate})  # the bridge's range, named as its parameter
    return CanBus(str(values["interface"]), str(values["channel"]), rate, sources)
