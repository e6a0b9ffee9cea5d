"""Shared core of the mwm-hil nodes.

- `mwm_common.errors`: `UserError` (a configuration or input error of the user: one console line
  naming the key and what is allowed, exit code 2) and small validators. Plain Python, no ROS.
- `mwm_common.counters`: `SequenceGaps`, messages lost before a callback, from DDS sequence
  numbers. Plain Python.
- `mwm_common.lockstep`: the lockstep contract (stamps and tick times, the subscribers'
  `Responder`, the plant's `PlantClock`, the command `Watchdog`). Plain Python.
- `mwm_common.node_main`: `run_node`, the one entry-point shape of every node (rclpy).
- `mwm_common.messages`: one frozen dataclass per mwm_interfaces message (fields, types, units
  of the .msg files; header stamp as ``stamp_ns``), flat and nested dict forms. Plain Python.
- `mwm_common.ros_messages`: `to_msg` / `from_msg` / `msg_to_dict` between those dataclasses
  and ROS messages, checked against the message classes by introspection.
"""
