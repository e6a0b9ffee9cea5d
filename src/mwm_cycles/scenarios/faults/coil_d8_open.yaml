# Fault suite: D8 coil open circuit.
# D8 at 0 mA (below its 320 mA start current) puts the motor at maximum displacement (ratio 1).
# Before the fault the motor runs at ratio 0.87; with the same pump flow the speed falls to
# 0.87 of its 1.07 m/s, 0.93 m/s: below 0.97 m/s. Servo: 1.5 strokes/s and 0.2 s lag: the 0.13
# stroke takes 0.09 s + 0.2 s * ln(0.13 / 0.01) = 0.51 s to 1 %: within 1 s.
name: coil_d8_open
extends: drive.yaml
title: "D8 coil open circuit"
faults:
  - {name: the fault, fault: d8.open, from_s: 2}
expect:
  - {name: motor to maximum displacement, signal: motor_displacement_ratio, within: {of: 1, tol: 0.01}, after: d8.open, within_s: 1}
  - {name: slower, signal: velocity, below: 0.97, after: d8.open, within_s: 1.5, for_s: 2}
  - {name: keeps driving, signal: velocity, above: 0.5, after: d8.open, for_s: 2.5}
  # The DTC (the CAN bridge's DTC table: SPN 520194 FMI 5, D8 coil open; 0.2 s on debounce, a DM1 at
  # once on a change): active within 0.5 s and as long as the fault lasts.
  - {name: DM1 SPN 520194 FMI 5, dtc: {spn: 520194, fmi: 5}, after: d8.open, within_s: 0.5}
