# Fault suite (bus backends only: mwm-test --controller loop | can): EEC1 (engine speed) frames lost.
# Every EEC1 frame is lost from t = 2 s: the ECU gets no engine speed, a sensor without a valid
# value: the ECU's safe state (the built-in controller's: 0 mA, park brake applied).
name: can_eec1_lost
extends: drive.yaml
title: "EEC1 (engine speed) frames lost"
faults:
  - {name: the fault, fault: can.EEC1.lost, from_s: 2}
expect:
  # The ECU's safe state (its debounce, 0.1 s for the built-in controller, and the bus's
  # latency: 0.5 s): 0 mA, park brake applied. At rest: + 0.5 s for the park brake to engage + 1.07 m/s at 2 m/s^2 or more
  # (0.54 s): 1.54 s, so within 2.5 s in real time; and it stays held.
  - {name: park brake applied, signal: park_brake_applied, equals: true, after: can.EEC1.lost, within_s: 0.5}
  - {name: EDC coil A 0 mA, signal: cmd_pump_current_a, equals: 0, after: can.EEC1.lost, within_s: 0.5}
  - {name: at rest, at_rest: true, after: can.EEC1.lost, within_s: 2.5}
