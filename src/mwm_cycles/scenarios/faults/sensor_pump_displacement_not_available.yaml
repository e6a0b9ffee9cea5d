# Fault suite: pump displacement sensor not available.
# The swashplate angle sensor reads 'not available' from t = 2 s: no valid value, so the
# plausibility monitor trips after its 0.1 s (as for the engine speed sensor,
# sensor_engine_speed_not_available.yaml): the safe state within 0.5 s, at rest within 2 s.
name: sensor_pump_displacement_not_available
extends: drive.yaml
title: "pump displacement sensor not available"
description: "pump_displacement.not_available from t = 2 s while driving at 1.07 m/s."
faults:
  - {name: the fault, fault: pump_displacement.not_available, from_s: 2}
expect:
  - {name: EDC coil A 0 mA, signal: cmd_pump_current_a, equals: 0, after: pump_displacement.not_available, within_s: 0.5}
  - {name: D8 coil 0 mA, signal: cmd_motor_current, equals: 0, after: pump_displacement.not_available, within_s: 0.5}
  - name: park brake applied
    signal: cmd_park_brake_release
    equals: false
    after: pump_displacement.not_available
    within_s: 0.5
  # 0.5 s to detect + 0.5 s for the park brake + 1.07 m/s at 2 m/s^2 or more: within 2 s
  - {name: at rest, at_rest: true, after: pump_displacement.not_available, within_s: 2}
