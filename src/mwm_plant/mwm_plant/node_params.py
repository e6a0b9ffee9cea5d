"""plant_node's parameters as one schema (plain Python, no ROS import).

``NODE``: the node's own settings, all read-only at run time (start-up only). ``ENVIRONMENT``:
the work environment, settable at run time (``ros2 param set``; a work_environment message
overrides it). ``physics(values)``: the physics parameters (``mwm_plant.physics.params.SCHEMA``)
with the defaults of a parameter file. :func:`help_text` is the node's ``--help``.
"""

from __future__ import annotations

from collections.abc import Mapping

from mwm_common.schema import Param, Schema
from mwm_plant.physics.params import SCHEMA as PHYSICS
from mwm_plant.physics.surfaces import DEFAULT_TERRAIN, TERRAINS

NODE_NAME = "plant_node"

NODE = Schema(
    NODE_NAME,
    (
        Param(
            "params_file",
            "",
            "plant parameter YAML read at start-up (library layout); '' = the packaged defaults",
            read_only=True,
        ),
        Param(
            "rate_hz",
            100.0,
            "physics tick rate (wall clock, or per lockstep tick)",
            "Hz",
            1.0,
            1000.0,
            read_only=True,
        ),
        Param(
            "publish_rate_hz",
            100.0,
            "machine_state publication rate; above rate_hz: every tick",
            "Hz",
            0.1,
            1000.0,
            read_only=True,
        ),
        Param(
            "command_timeout_s",
            0.1,
            "watchdog: no valid actuator_command for this long -> currents 0, park brake on",
            "s",
            0.005,
            60.0,
            read_only=True,
        ),
        Param(
            "lockstep",
            False,
            "deterministic sim-time lockstep with controller/driver, publishes /clock",
            read_only=True,
        ),
        Param(
            "lockstep_timeout_s",
            5.0,
            "lockstep: wall time to wait for a tick's command before going on",
            "s",
            0.01,
            3600.0,
            read_only=True,
        ),
        Param(
            "lockstep_retry_s",
            0.25,
            "lockstep: re-publish the state if no answer after this wall time",
            "s",
            0.001,
            60.0,
            read_only=True,
        ),
        Param(
            "lockstep_min_subscribers",
            1,
            "lockstep: machine_state subscribers needed before starting",
            lo=0,
            hi=100,
            read_only=True,
        ),
        Param(
            "lockstep_wait_environment",
            False,
            "lockstep: also wait for work_environment(t_k) each tick (with a scenario driver)",
            read_only=True,
        ),
        Param(
            "lockstep_duration_s",
            0.0,
            "lockstep: stop (exit 0) after this machine time; 0 = never",
            "s",
            0.0,
            1.0e7,
            read_only=True,
        ),
        Param(
            "realtime_priority",
            0,
            "real time: SCHED_FIFO priority (1-99) of the node's threads; 0 = normal scheduling"
            " (off); refused without the right: one warning, normal scheduling",
            lo=0,
            hi=99,
            read_only=True,
        ),
        Param(
            "cpu_affinity",
            -1,
            "real time: the one CPU the node's process runs on; -1 = every CPU (off)",
            lo=-1,
            hi=1023,
            read_only=True,
        ),
        Param(
            "max_catch_up_s",
            0.5,
            "real time: longest wall gap advanced in one tick (the rest dropped)",
            "s",
            0.001,
            10.0,
            read_only=True,
        ),
    ),
    title="plant_node: the emulated telehandler (physics in real time or in lockstep)",
)

ENVIRONMENT = Schema(
    NODE_NAME,
    (
        Param(
            "environment.surface",
            DEFAULT_TERRAIN,
            "terrain (see the mwm_plant README); applied at once",
            choices=tuple(TERRAINS),
        ),
        Param("environment.slope_rad", 0.0, "road slope, positive uphill", "rad"),
        Param("environment.rolling_resistance", -1.0, "f_r override; < 0 = the terrain's", "1"),
        Param("environment.loading_force_n", 0.0, "loading (digging) force", "N"),
        Param("environment.payload_kg", 0.0, "payload", "kg"),
    ),
)


def physics(values: Mapping[str, float] | None = None) -> Schema:
    """The physics parameters, with ``values`` (e.g. of ``params_file``) as their defaults."""
    return PHYSICS if values is None else PHYSICS.with_defaults(values)


SCHEMA = NODE + ENVIRONMENT + PHYSICS
"""Every parameter of plant_node, in the order of ``--help`` and the README table."""


def help_text() -> str:
    return SCHEMA.help_text(
        "usage: ros2 run mwm_plant plant_node [--ros-args -p KEY:=VALUE --params-file FILE]"
    )
