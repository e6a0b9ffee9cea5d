# Fault suite: wheel-based speed sensor noise.
# White noise of 0.2 m/s (standard deviation) on the reading: plausible, so the controller drives on.
name: sensor_wheel_speed_noise
extends: drive.yaml
title: "wheel-based speed sensor noise"
description: "wheel_speed.noise=0.2 from t = 2 s while driving at 1.07 m/s."
faults:
  - {name: the fault, fault: wheel_speed.noise, value: 0.2, from_s: 2}
expect:
  # A plausible (wrong) reading: the built-in controller cannot tell it from a true one and
  # drives on (no safe state); the machine stays controllable: it keeps driving through the
  # 3 s of the drive after the fault (above 0.5 m/s for 2.5 s), the park brake stays released,
  # no wheel spins (|slip| <= 0.15, the issue's bound) and the run completes (no stall).
  - {name: keeps driving, signal: velocity, above: 0.5, after: wheel_speed.noise, for_s: 2.5}
  - name: park brake stays released
    signal: cmd_park_brake_release
    equals: true
    after: wheel_speed.noise
    for_s: 2.5
  - {name: no front wheel spin, signal: front_slip, abs: true, never_above: 0.15}
  - {name: no rear wheel spin, signal: rear_slip, abs: true, never_above: 0.15}
