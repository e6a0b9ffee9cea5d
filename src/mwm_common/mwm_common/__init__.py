"""Shared core of the mwm-hil nodes.

- `mwm_common.errors`: `UserError` (a configuration or input error of the user: one console line
  naming the key and what is allowed, exit code 2) and small validators. Plain Python, no ROS.
- `mwm_common.counters`: `SequenceGaps`, messages lost before a callback, from DDS sequence
  numbers. Plain Python.
- `mwm_common.lockstep`: the lockstep contract (stamps and tick times, the subscribers'
  `Responder`, the plant's `PlantClock`, the command `Watchdog`). Plain Python.
- `mwm_common.node_main`: `run_node`, the one entry-point shape of every node (rclpy).
"""
