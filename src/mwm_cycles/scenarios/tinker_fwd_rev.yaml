# Forward and reverse drive for the comparison with Tinker's wheel loader (thesis 6.2,
# Figures 6.4 and 6.5): lever, gear, engine speed, wheel (axle) speed and torque.
name: tinker_fwd_rev
title: "Forward and reverse drive, comparison with Tinker (Figures 6.4, 6.5)"
description: >
  First gear on the field road: full lever forward for 8 s, release and stop, a short pause,
  full lever in reverse for 8 s, release and stop, as in Tinker's wheel-loader test.
drive_mode: normal
surface: field_path_dry
time_limit_s: 90
segments:
  - {name: idle, duration_s: 2, direction: neutral}
  - {name: forward, duration_s: 8, direction: forward, pedal: 1.0, ramp_s: 0.5, gear: 1,
     stop: true, dwell_s: 2}
  - {name: reverse, duration_s: 8, direction: reverse, pedal: 1.0, ramp_s: 0.5, gear: 1,
     stop: true, dwell_s: 2}
