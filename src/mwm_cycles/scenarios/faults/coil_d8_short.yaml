# Fault suite: D8 coil short circuit.
# D8 at its maximum 750 mA (above the 594 mA end current) from t = 2 s: the motor goes to its
# minimum displacement, hst.motor_min_ratio = 0.4, at the servo's 1.5 strokes/s while the
# command stays near 0.87 (the servo model with it). The stroke monitor trips when the motor
# has been more than 0.1 below its model for 0.2 s: 0.1 of stroke at 1.5 strokes/s = 0.07 s,
# + 0.2 s: about 0.27 s (measured 2.27 s), within 0.5 s. By then the motor is at about
# 0.87 - 1.5 * 0.27 = 0.47 (measured 0.54: the lag); with the same pump flow the speed would be
# 1.07 * 0.87 / 0.47 = 2.0 m/s, and it lags the ratio (the machine's inertia): it stays below
# 1.8 m/s (measured 1.52). The safe state (pump to neutral, park brake) stops the machine; the
# D8 stays shorted (0 mA commanded, 750 mA flowing) and the motor at its minimum (PCOR lifts
# it while the loop brakes above 330 bar: measured up to 0.57): within 0.01 of 0.4 by 1.5 s.
# At rest: 0.27 s to the trip + 0.5 s of park brake engagement + the HST braking as the
# swashplate centres: within 1.5 s (measured 0.79 s). No wheel spins on the dry field path.
name: coil_d8_short
extends: drive.yaml
title: "D8 coil short circuit"
faults:
  - {name: the fault, fault: d8.short, from_s: 2}
expect:
  - {name: "stroke fault, safe state: pump coils 0 mA", signal: cmd_pump_current_a, equals: 0, after: d8.short, within_s: 0.5}
  - {name: park brake applied, signal: cmd_park_brake_release, equals: false, after: d8.short, within_s: 0.5}
  - {name: motor to minimum displacement, signal: motor_displacement_ratio, within: {of: 0.4, tol: 0.01}, after: d8.short, within_s: 1.5}
  - {name: not much faster, signal: velocity, never_above: 1.8}
  - {name: at rest, at_rest: true, after: d8.short, within_s: 1.5}
  - {name: no front wheel spin, signal: front_slip, abs: true, never_above: 0.15}
  - {name: no rear wheel spin, signal: rear_slip, abs: true, never_above: 0.15}
  # The DTC (the CAN bridge's DTC table: SPN 520194 FMI 6, D8 coil short; 0.2 s on debounce, a DM1 at
  # once on a change): active within 0.5 s and as long as the fault lasts.
  - {name: DM1 SPN 520194 FMI 6, dtc: {spn: 520194, fmi: 6}, after: d8.short, within_s: 0.5}
