# Fault suite: pump displacement sensor stuck.
# The swashplate angle sensor keeps its reading of t = 2 s (1.0, full stroke) while the real
# swashplate follows the command. Plausible, and it agrees with the command while driving at
# full stroke: nothing to see until the operator's stop (from 5.5 s) takes the command back.
# Then the reading stays 0.1 above the servo model for 0.2 s and the stroke monitor trips: it
# cannot tell a stuck sensor from a stuck swashplate (servo_pump_stuck.yaml) and takes the safe
# state (measured at 6.54 s), within 5 s of the fault (3.5 s after the stop's start, as there).
# Unlike a stuck swashplate the real one centres at 0 mA: the engine is not lugged, the
# machine stops (the drive's stop, then the park brake) within 6 s of the fault and the run
# completes.
name: sensor_pump_displacement_stuck
extends: drive.yaml
title: "pump displacement sensor stuck"
description: "pump_displacement.stuck from t = 2 s while driving at 1.07 m/s."
faults:
  - {name: the fault, fault: pump_displacement.stuck, from_s: 2}
expect:
  - {name: drives on until the stop, signal: cmd_park_brake_release, equals: true, after: pump_displacement.stuck, for_s: 3.5}
  - {name: "stroke fault: park brake applied", signal: cmd_park_brake_release, equals: false, after: pump_displacement.stuck, within_s: 5}
  - {name: at rest, at_rest: true, after: pump_displacement.stuck, within_s: 6}
  - {name: the run completes, status: completed}
