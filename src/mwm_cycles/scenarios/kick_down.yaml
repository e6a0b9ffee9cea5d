# Kick-down (thesis 6.1, Figure 6.1): first gear, the lever pushed to the floor at once.
name: kick_down
title: "Kick-down, first gear (Figure 6.1)"
description: >
  Standing on the field road with the engine idling, the operator kicks the accelerator pedal
  (in the optimal mode the joystick) to the floor within 0.1 s and holds it for 10 s in first
  gear, then releases it and brakes to a standstill.
drive_mode: normal
surface: field_path_dry
time_limit_s: 60
segments:
  - name: idle, standing
    duration_s: 1
    direction: neutral
  - name: kick-down
    duration_s: 10
    direction: forward
    pedal: 1.0
    ramp_s: 0.1
    gear: 1
    stop: true
