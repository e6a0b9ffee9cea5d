# Fault suite: EDC coil B open circuit.
# Driving forward coil B carries no current anyway: its open circuit changes nothing; the
# machine keeps driving (above 0.5 m/s for the 3 s of the drive) and stops normally.
name: coil_edc_b_open
extends: drive.yaml
title: "EDC coil B open circuit"
faults:
  - {name: the fault, fault: edc_b.open, from_s: 2}
expect:
  - {name: keeps driving, signal: velocity, above: 0.5, after: edc_b.open, for_s: 2.5}
  - {name: swashplate stays forward, signal: pump_displacement_ratio, never_below: 0}
  - {name: stops at the end, at_rest: true, after: edc_b.open, within_s: 6}
  # The DTC (the CAN bridge's DTC table: SPN 520193 FMI 5, EDC coil B open; 0.2 s on debounce, a DM1 at
  # once on a change): active within 0.5 s and as long as the fault lasts.
  - {name: DM1 SPN 520193 FMI 5, dtc: {spn: 520193, fmi: 5}, after: edc_b.open, within_s: 0.5}
