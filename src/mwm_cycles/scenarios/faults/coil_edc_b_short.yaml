# Fault suite: EDC coil B short circuit.
# Driving forward (coil A: 820 mA, the end current) coil B shorts to its maximum 920 mA: the
# servo sees the difference, 100 mA towards reverse, below the 350 mA threshold: the swashplate
# goes to neutral (the same 0.76 s as an open coil A, within 1 s), never into reverse, and the
# machine stops with it. The short lasts until t = 5 s, before the operator's stop: once coil A
# is at 0 mA a shorted coil B strokes the pump into reverse, and the machine backs away against
# the brake pedal (the built-in controller does not watch the stroke against its command).
name: coil_edc_b_short
extends: drive.yaml
title: "EDC coil B short circuit"
faults:
  - {name: the fault, fault: edc_b.short, from_s: 2, to_s: 5}
expect:
  - {name: swashplate to neutral, signal: pump_displacement_ratio, within: {of: 0, tol: 0.02}, after: edc_b.short, within_s: 1, until: edc_b.short:end}
  - {name: never into reverse, signal: pump_displacement_ratio, never_below: -0.02, until: edc_b.short:end}
  - {name: at rest, at_rest: true, after: edc_b.short, within_s: 1.5, until: edc_b.short:end}
  # The DTC (the CAN bridge's DTC table: SPN 520193 FMI 6, EDC coil B short; 0.2 s on debounce, a DM1 at
  # once on a change): active within 0.5 s and as long as the fault lasts.
  - {name: DM1 SPN 520193 FMI 6, dtc: {spn: 520193, fmi: 6}, after: edc_b.short, within_s: 0.5, until: edc_b.short:end}
