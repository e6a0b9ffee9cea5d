"""desk_node's parameters as one schema (plain Python, no ROS import); all start-up only.

The README table (src/mwm_desk/README.md) is generated from :data:`SCHEMA`
(``python ros2_ws/gen_docs.py``; ``tests/test_generated_docs.py`` catches drift).
"""

from __future__ import annotations

from mwm_common.schema import Param, Schema

NODE_NAME = "desk_node"

SCHEMA = Schema(
    NODE_NAME,
    (
        Param(
            "desk_host",
            "127.0.0.1",
            "address the web page is served on: 127.0.0.1 = this machine only; 0.0.0.0 = every "
            "network interface (anyone who reaches the port drives the machine)",
            read_only=True,
        ),
        Param("desk_port", 8080, "TCP port of the web page", "", 1, 65535, read_only=True),
        Param(
            "publish_rate_hz",
            50.0,
            "rate of operator_input while a page commands (the controller's watchdog wants one "
            "within operator_timeout_s)",
            "Hz",
            10.0,
            200.0,
            read_only=True,
        ),
        Param(
            "commander_timeout_s",
            1.0,
            "no heartbeat from any open page for this long: the desk stops publishing "
            "operator_input (the controller then holds the machine) and resets its controls; "
            "the page beats every 0.1 s",
            "s",
            0.1,
            5.0,
            read_only=True,
        ),
        Param(
            "window_s",
            30.0,
            "machine time the scrolling plots show",
            "s",
            5.0,
            120.0,
            read_only=True,
        ),
        Param(
            "plot_rate_hz",
            10.0,
            "samples per second of machine time in the plots (and page updates per second)",
            "Hz",
            1.0,
            20.0,
            read_only=True,
        ),
        Param(
            "plant_params",
            "",
            "the plant's parameter file ('' = packaged): the environment controls saturate to "
            "that machine's envelope",
            read_only=True,
        ),
        Param(
            "record_dir",
            "out/desk",
            "the Record button's recordings go to <record_dir>/desk-<date>-<time> (a "
            "recorder_node started for each)",
            read_only=True,
        ),
        Param(
            "reference",
            "",
            "a reference run to plot the current run against: a result folder of mwm-sim run, "
            "mwm-analyze or run_cycle.sh ('' = none; the page can load one)",
            read_only=True,
        ),
    ),
    title="desk_node: the live control desk (a web page: watch and drive the machine)",
)


def help_text() -> str:
    return SCHEMA.help_text(
        "usage: ros2 run mwm_desk desk_node [--ros-args -p desk_port:=8080 -p KEY:=VALUE]"
    )
