# Fault suite: EDC coil A open circuit.
# Driving forward (coil A carries the 820 mA of the full stroke) coil A opens at t = 2 s: no
# current reaches the servo, the swashplate goes back to neutral and, the loop blocked, the
# machine stops with it. Servo: 2 strokes/s rate limit and a 0.15 s lag: from full stroke the
# rate limit holds while the error is above 2 /s * 0.15 s = 0.3 (0.35 s), then the lag takes
# 0.15 s * ln(0.3 / 0.02) = 0.41 s to 2 %: 0.76 s, so within 1 s. The speed follows the stroke
# (1.07 m/s at full stroke): at rest (< 0.03 m/s, 2.8 % of the stroke) after about 0.75 s.
name: coil_edc_a_open
extends: drive.yaml
title: "EDC coil A open circuit"
faults:
  - {name: the fault, fault: edc_a.open, from_s: 2}
expect:
  - {name: swashplate to neutral, signal: pump_displacement_ratio, within: {of: 0, tol: 0.02}, after: edc_a.open, within_s: 1}
  - {name: at rest, at_rest: true, after: edc_a.open, within_s: 1.5}
  - {name: no wheel locks, signal: front_slip, abs: true, never_above: 0.15}
  # The DTC (the CAN bridge's DTC table: SPN 520192 FMI 5, EDC coil A open; 0.2 s on debounce, a DM1 at
  # once on a change): active within 0.5 s and as long as the fault lasts.
  - {name: DM1 SPN 520192 FMI 5, dtc: {spn: 520192, fmi: 5}, after: edc_a.open, within_s: 0.5}
