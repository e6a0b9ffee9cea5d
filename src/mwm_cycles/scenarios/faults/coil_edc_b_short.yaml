# Fault suite: EDC coil B short circuit.
# Driving forward (coil A: 820 mA, the end current) coil B shorts to its maximum 920 mA: the
# servo sees the difference, 100 mA towards reverse, below the 350 mA threshold: the swashplate
# goes to neutral (the same 0.76 s as an open coil A, within 1 s), never into reverse, and the
# machine stops with it.
name: coil_edc_b_short
extends: drive.yaml
title: "EDC coil B short circuit"
faults:
  - {name: the fault, fault: edc_b.short, from_s: 2}
expect:
  - {name: swashplate to neutral, signal: pump_displacement_ratio, within: {of: 0, tol: 0.02}, after: edc_b.short, within_s: 1}
  - {name: never into reverse, signal: pump_displacement_ratio, never_below: -0.02}
  - {name: at rest, at_rest: true, after: edc_b.short, within_s: 1.5}
