# Maximum speed with the gear shift (thesis 6.1, Figure 6.3): unloaded, field path, the lever
# pushed to the floor; after the first gear's maximum speed the machine shifts to second gear.
name: max_speed
title: "Maximum speed with the gear shift (Figure 6.3)"
description: >
  Lever to the floor on the field road. Normal mode: the operator shifts to second gear once
  the first gear's maximum speed is reached (8 s after starting off). Optimal mode: the
  controller's automatic shift. Held for 40 s in all, then released and braked to a standstill.
drive_mode: normal
surface: field_path_dry
time_limit_s: 120
segments:
  - {name: idle, duration_s: 1, direction: neutral}
  - name: full lever, shift to second gear
    duration_s: 40
    direction: forward
    pedal: 1.0
    ramp_s: 0.2
    gear: auto
    shift_at_s: 8
    stop: true
