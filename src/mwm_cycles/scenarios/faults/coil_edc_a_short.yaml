# Fault suite: EDC coil A short circuit.
# Coil A shorts (its maximum 920 mA, above the 820 mA end current: full forward stroke) from
# t = 5 s to 6.5 s, into the operator's stop (from 5.5 s): while it lasts the swashplate stays
# at full stroke whatever the controller commands; once it clears the stroke follows the
# command again and the machine stops (the 1.07 m/s at 2 m/s^2 or more, plus the servo's
# 0.76 s: within 3 s), and the run completes. (While the short lasts the machine cannot be
# stopped by the controller: it does not watch the stroke against its command.)
name: coil_edc_a_short
extends: drive.yaml
title: "EDC coil A short circuit"
faults:
  - {name: the fault, fault: edc_a.short, from_s: 5, to_s: 6.5}
expect:
  - name: full stroke while shorted
    signal: pump_displacement_ratio
    never_below: 0.98
    after: edc_a.short
    until: edc_a.short:end
  - {name: at rest after it clears, at_rest: true, after: edc_a.short:end, within_s: 3}
  # The DTC (the CAN bridge's DTC table: SPN 520192 FMI 6, EDC coil A short; 0.2 s on debounce, a DM1 at
  # once on a change): active within 0.5 s and as long as the fault lasts.
  - {name: DM1 SPN 520192 FMI 6, dtc: {spn: 520192, fmi: 6}, after: edc_a.short, within_s: 0.5, until: edc_a.short:end}
