# Fault suite (bus backends only: mwm-test --controller loop | can): HCMD1 (solenoid currents) frames lost.
# Every HCMD1 frame of the ECU is lost from t = 2 s: the bridge's command timeout holds the machine.
name: can_hcmd1_lost
extends: drive.yaml
title: "HCMD1 (solenoid currents) frames lost"
faults:
  - {name: the fault, fault: can.HCMD1.lost, from_s: 2}
expect:
  # The bridge's command timeout (3 periods of 10 ms = 30 ms without an accepted HCMD1)
  # publishes the safe command: 0 mA, park brake applied; 0.5 s covers it with the real-time
  # graph's latency. At rest: + 0.5 s for the park brake to engage + 1.07 m/s at 2 m/s^2 or more
  # (0.54 s): 1.54 s, so within 2.5 s in real time; and it stays held.
  - {name: park brake applied, signal: park_brake_applied, equals: true, after: can.HCMD1.lost, within_s: 0.5}
  - {name: EDC coil A 0 mA, signal: cmd_pump_current_a, equals: 0, after: can.HCMD1.lost, within_s: 0.5}
  - {name: at rest, at_rest: true, after: can.HCMD1.lost, within_s: 2.5}
