# Fault suite: relief valves set 100 bar low.
# The relief setting drifts from 420 to 320 bar (relief.drift = -1e7 Pa) at t = 2 s; a heap
# (80 kN from 2.5 s to 4.5 s, more than the 65 kN the HST pushes at 330 bar: 330e5 Pa *
# 1.75e-5 m^3/rad * 70 * 0.81 / 0.5 m) stops the machine and loads the loop to its limit.
# Fault-free the motor's pressure override holds 330 bar over the 25 bar charge side (line A
# 355 bar); with the drift the relief valve opens and holds line A below 320 + 25 bar + the
# pump's 140 l/min over the relief's 30 l/min/bar (4.7 bar) = 350 bar (3.5e7 Pa).
name: hydraulic_relief_drift
extends: drive.yaml
title: "relief valves set 100 bar low"
events:
  - {name: heap, loading_force_n: 80000, from_s: 2.5, to_s: 4.5}
faults:
  - {name: the fault, fault: relief.drift, value: -1.0e+7, from_s: 2}
expect:
  - {name: relief limits line A, signal: pressure_a, never_above: 3.5e+7, after: relief.drift}
  - {name: relief valve opens, signal: relief_valve_open, equals: true, after: relief.drift, seen_within_s: 2}
  - {name: drives on after the heap, signal: velocity, above: 0.5, after: relief.drift, seen_within_s: 3.5}
