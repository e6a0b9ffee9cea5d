# Fault suite: engine speed sensor offset.
# The sensor reads 20.94 rad/s (200 1/min) high: plausible, so the controller drives on.
name: sensor_engine_speed_offset
extends: drive.yaml
title: "engine speed sensor offset"
description: "engine_speed.offset=20.94 from t = 2 s while driving at 1.07 m/s."
faults:
  - {name: the fault, fault: engine_speed.offset, value: 20.94, from_s: 2}
expect:
  # A plausible (wrong) reading: the built-in controller cannot tell it from a true one and
  # drives on (no safe state); the machine stays controllable: it keeps driving through the
  # 3 s of the drive after the fault (above 0.5 m/s for 2.5 s), the park brake stays released,
  # no wheel spins (|slip| <= 0.15, the issue's bound) and the run completes (no stall).
  - {name: keeps driving, signal: velocity, above: 0.5, after: engine_speed.offset, for_s: 2.5}
  - name: park brake stays released
    signal: cmd_park_brake_release
    equals: true
    after: engine_speed.offset
    for_s: 2.5
  - {name: no front wheel spin, signal: front_slip, abs: true, never_above: 0.15}
  - {name: no rear wheel spin, signal: rear_slip, abs: true, never_above: 0.15}
