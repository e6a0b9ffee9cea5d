# Fault suite: engine stall.
# The engine stalls at t = 2 s: the machine reports it in the next state, and the run ends
# there (the operator's warning lamp): the run's status is "stalled", no other result.
name: engine_stall
extends: drive.yaml
title: "engine stall"
faults:
  - {name: the fault, fault: engine.stall, from_s: 2}
expect:
  - {name: the run ends stalled, status: stalled}
  - {name: stall reported, signal: engine_stalled, equals: true, after: engine.stall, seen_within_s: 0.1}
