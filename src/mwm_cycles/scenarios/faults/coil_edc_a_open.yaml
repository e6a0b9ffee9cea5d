# Fault suite: EDC coil A open circuit.
# Driving forward (coil A carries the 820 mA of the full stroke) coil A opens at t = 2 s: no
# current reaches the servo, the swashplate goes back to neutral and, the loop blocked, the
# machine stops with it. Servo: 2 strokes/s rate limit and a 0.15 s lag: from full stroke the
# rate limit holds while the error is above 2 /s * 0.15 s = 0.3 (0.35 s), then the lag takes
# 0.15 s * ln(0.3 / 0.02) = 0.41 s to 2 %: 0.76 s, so within 1 s. The speed follows the stroke
# (1.07 m/s at full stroke): at rest (< 0.03 m/s, 2.8 % of the stroke) after about 0.75 s.
# The command stays at full stroke: the stroke monitor trips when the stroke has been more than
# 0.1 below its servo model for 0.2 s (0.1 at 2 strokes/s: 0.05 s, + 0.2 s: measured 2.25 s):
# the safe state, park brake applied, within 0.5 s. It releases after 1 s of following the safe
# command (the swashplate at neutral like the 0 mA); the drive resumes, the stroke does not
# follow again and it trips again (measured 4.12 s): the machine stays at rest.
name: coil_edc_a_open
extends: drive.yaml
title: "EDC coil A open circuit"
faults:
  - {name: the fault, fault: edc_a.open, from_s: 2}
expect:
  - {name: swashplate to neutral, signal: pump_displacement_ratio, within: {of: 0, tol: 0.02}, after: edc_a.open, within_s: 1}
  - {name: at rest, at_rest: true, after: edc_a.open, within_s: 1.5}
  - {name: "stroke fault: park brake applied", signal: cmd_park_brake_release, equals: false, after: edc_a.open, seen_within_s: 0.5}
  - {name: no wheel locks, signal: front_slip, abs: true, never_above: 0.15}
  # The DTC (the CAN bridge's DTC table: SPN 520192 FMI 5, EDC coil A open; 0.2 s on debounce, a DM1 at
  # once on a change): active within 0.5 s and as long as the fault lasts.
  - {name: DM1 SPN 520192 FMI 5, dtc: {spn: 520192, fmi: 5}, after: edc_a.open, within_s: 0.5}
