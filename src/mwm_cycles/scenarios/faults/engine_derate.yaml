# Fault suite: engine derated to 50 %.
# The engine's torque is limited to 50 % of its full-load curve from t = 2 s. The flat drive
# needs little torque (26 bar of load pressure), so the machine keeps driving, the engine does
# not stall and stays above 1500 1/min (157 rad/s) against the 1800 1/min demand.
name: engine_derate
extends: drive.yaml
title: "engine derated to 50 %"
faults:
  - {name: the fault, fault: engine.derate, value: 50, from_s: 2}
expect:
  - {name: keeps driving, signal: velocity, above: 0.5, after: engine.derate, for_s: 2.5}
  - {name: engine holds its speed, signal: engine_speed, above: 157, after: engine.derate, for_s: 2.5}
