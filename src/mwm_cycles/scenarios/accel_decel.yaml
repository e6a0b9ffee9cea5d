# Acceleration and deceleration (thesis 6.1, Figure 6.2): first gear, unloaded, field path,
# a sequence of lever steps up and down.
name: accel_decel
title: "Accelerating and decelerating, first gear (Figure 6.2)"
description: >
  The operator steps the lever through 100 %, 40 %, 80 %, 20 % and 100 % for 6 s each, in first
  gear on the field road, then releases it and brakes to a standstill. The vehicle speed copies
  the engine speed.
drive_mode: normal
surface: field_path_dry
time_limit_s: 90
segments:
  - {name: idle, duration_s: 1, direction: neutral}
  - {name: accelerate 100 %, duration_s: 6, pedal: 1.0, gear: 1}
  - {name: decelerate 40 %, duration_s: 6, pedal: 0.4, gear: 1}
  - {name: accelerate 80 %, duration_s: 6, pedal: 0.8, gear: 1}
  - {name: decelerate 20 %, duration_s: 6, pedal: 0.2, gear: 1}
  - {name: accelerate 100 %, duration_s: 6, pedal: 1.0, gear: 1, stop: true}
