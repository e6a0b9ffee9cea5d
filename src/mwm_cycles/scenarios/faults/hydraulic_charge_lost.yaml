# Fault suite: charge pressure lost.
# The charge pressure (25 bar, hst.charge_pressure_bar) is lost at t = 2 s: the low-pressure
# side of the loop, line B when driving forward, falls to (near) 0: below 2 bar within 1 s,
# for the 2 s of the drive left (from 5.5 s the operator brakes: line B is the high side).
# At the drive's light load the machine keeps driving and stops normally.
name: hydraulic_charge_lost
extends: drive.yaml
title: "charge pressure lost"
faults:
  - {name: the fault, fault: charge.lost, value: 0, from_s: 2}
expect:
  - {name: low side empties, signal: pressure_b, below: 2.0e+5, after: charge.lost, within_s: 1, for_s: 2}
  - {name: keeps driving, signal: velocity, above: 0.5, after: charge.lost, for_s: 2.5}
  # The DTC (the CAN bridge's DTC table: SPN 520199 FMI 1, the lower loop pressure below 60 % of
  # the 25 bar charge pressure, 15 bar, with the engine running; 1 s on debounce): the low side
  # is below 2 bar within 1 s (above), so the DTC is active within 2 s, for the 2 s of the drive.
  - {name: DM1 SPN 520199 FMI 1, dtc: {spn: 520199, fmi: 1}, after: charge.lost, within_s: 2, for_s: 2}
