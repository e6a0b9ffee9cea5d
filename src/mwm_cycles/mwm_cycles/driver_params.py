"""driver_node's parameters as one schema (plain Python, no ROS import); all start-up only."""

from __future__ import annotations

from mwm_common.schema import Param, Schema
from mwm_cycles.cycles.scenario import DRIVE_MODES

NODE_NAME = "driver_node"

SCHEMA = Schema(
    NODE_NAME,
    (
        Param(
            "scenario",
            "mode_b",
            "name of a shipped scenario or a path to a scenario file",
            read_only=True,
        ),
        Param(
            "drive_mode",
            "",
            "overrides the scenario's drive mode; '' = the scenario's own",
            choices=("", *DRIVE_MODES),
            read_only=True,
        ),
        Param(
            "scenario_set",
            "",
            "scenario parameters, \"rpm=1800,other=2\"; '' = none",
            read_only=True,
        ),
        Param("lockstep", False, "deterministic sim-time lockstep with plant_node", read_only=True),
        Param(
            "rate_hz",
            100.0,
            "publication rate in real-time mode",
            "Hz",
            1.0,
            1000.0,
            read_only=True,
        ),
        Param(
            "summary_file",
            "",
            "write the run's summary JSON there at the end; '' = no file",
            read_only=True,
        ),
        Param(
            "final_hold_s",
            0.5,
            "machine time of the final neutral + brake input",
            "s",
            0.0,
            60.0,
            read_only=True,
        ),
        Param(
            "stall_timeout_s",
            30.0,
            "wall time without a new machine time, after the first state, that aborts the run;"
            " 0 = wait for ever",
            "s",
            0.0,
            3600.0,
            read_only=True,
        ),
    ),
    title="driver_node: drives a working cycle (scenario and operator) in the ROS graph",
)


def help_text() -> str:
    return SCHEMA.help_text(
        "usage: ros2 run mwm_cycles driver_node [--ros-args -p KEY:=VALUE --params-file FILE]"
    )
