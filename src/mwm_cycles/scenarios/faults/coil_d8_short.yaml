# Fault suite: D8 coil short circuit.
# D8 at its maximum 750 mA (above the 594 mA end current) puts the motor at its minimum
# displacement, hst.motor_min_ratio = 0.4. With the same pump flow the speed rises from 1.07
# m/s at ratio 0.87 to 1.07 * 0.87 / 0.4 = 2.3 m/s (somewhat less: more leakage at the higher
# pressure): above 2 m/s within 1.5 s; the servo (1.5 strokes/s, 0.2 s lag) takes 0.31 s +
# 0.2 s * ln(0.3 / 0.01) = 1 s to 1 % of its stroke. No wheel spins on the dry field path.
name: coil_d8_short
extends: drive.yaml
title: "D8 coil short circuit"
faults:
  - {name: the fault, fault: d8.short, from_s: 2}
expect:
  - {name: motor to minimum displacement, signal: motor_displacement_ratio, within: {of: 0.4, tol: 0.01}, after: d8.short, within_s: 1.2}
  - {name: faster, signal: velocity, above: 2.0, after: d8.short, within_s: 1.5, for_s: 2}
  - {name: no front wheel spin, signal: front_slip, abs: true, never_above: 0.15}
  - {name: no rear wheel spin, signal: rear_slip, abs: true, never_above: 0.15}
  # The DTC (the CAN bridge's DTC table: SPN 520194 FMI 6, D8 coil short; 0.2 s on debounce, a DM1 at
  # once on a change): active within 0.5 s and as long as the fault lasts.
  - {name: DM1 SPN 520194 FMI 6, dtc: {spn: 520194, fmi: 6}, after: d8.short, within_s: 0.5}
