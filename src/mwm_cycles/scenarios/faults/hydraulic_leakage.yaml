# Fault suite: internal leakage x 5.
# Five times the cross-port leakage from t = 2 s: more of the pump's flow bypasses the motor,
# so the machine drives slower than its fault-free 1.07 m/s (below 1.07 m/s within 1 s; at the
# drive's 26 bar of load pressure it is only a few per cent), keeps driving and stops.
name: hydraulic_leakage
extends: drive.yaml
title: "internal leakage x 5"
faults:
  - {name: the fault, fault: leakage.factor, value: 5, from_s: 2}
expect:
  - {name: slower, signal: velocity, below: 1.07, after: leakage.factor, within_s: 1}
  - {name: keeps driving, signal: velocity, above: 0.5, after: leakage.factor, for_s: 2.5}
