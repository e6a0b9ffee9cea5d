# Fault suite (bus backends only: mwm-test --controller loop | can): HCMD2 frames lost.
# Every HCMD2 frame of the ECU (service brake torque, diff lock, park brake release) is lost from
# t = 2 s. HCMD2 comes every 20 ms: after 3 periods (60 ms) without one the bridge takes the
# park brake release away, and the spring-applied park brake holds (0.5 s to its full torque).
# The solenoid currents (HCMD1) still arrive: what the ECU does with a machine that no longer
# follows is its own business; the bench's guarantee is the park brake, within 0.5 s (60 ms +
# the real-time graph's latency), for as long as the frames are lost.
name: can_hcmd2_lost
extends: drive.yaml
title: "HCMD2 (brake and park brake requests) frames lost"
faults:
  - {name: the fault, fault: can.HCMD2.lost, from_s: 2}
expect:
  - {name: park brake applied, signal: park_brake_applied, equals: true, after: can.HCMD2.lost, within_s: 0.5}
  - {name: release withdrawn, signal: cmd_park_brake_release, equals: false, after: can.HCMD2.lost, within_s: 0.5}
