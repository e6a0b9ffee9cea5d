# Fault suite: pump servo stuck.
# The swashplate servo sticks from t = 5 s to 6.5 s, into the operator's stop (from 5.5 s):
# the stroke keeps the value it had at 5 s (full stroke) whatever the controller commands;
# once free it follows again and the machine stops (within 3 s, as for coil A's short).
name: servo_pump_stuck
extends: drive.yaml
title: "pump servo stuck"
faults:
  - {name: the fault, fault: pump_servo.stuck, from_s: 5, to_s: 6.5}
expect:
  - name: stroke frozen while stuck
    signal: pump_displacement_ratio
    within: {of: start, tol: 0.001}
    after: pump_servo.stuck
    until: pump_servo.stuck:end
  - {name: at rest after it frees, at_rest: true, after: pump_servo.stuck:end, within_s: 3}
