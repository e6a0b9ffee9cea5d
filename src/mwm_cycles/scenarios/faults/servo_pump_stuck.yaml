# Fault suite: pump servo stuck.
# The swashplate servo sticks at t = 5 s (full stroke) and stays stuck: the stroke keeps its
# value whatever the controller commands. At the operator's stop (from 5.5 s) the command falls
# and the stroke monitor trips as for coil A's short (coil_edc_a_short.yaml: the stroke 0.1
# above the servo model for 0.2 s; measured at 6.48 s): the safe state. The stuck swashplate
# stays at full stroke, the park brake blocks the wheels, the loop pressure lugs the idling
# engine (304 N m at most; the pump takes that at 245 bar, below the 420 bar relief) and it
# stalls (measured 6.78 s); the run ends there, "stalled".
name: servo_pump_stuck
extends: drive.yaml
title: "pump servo stuck"
faults:
  - {name: the fault, fault: pump_servo.stuck, from_s: 5}
expect:
  - name: stroke frozen while stuck
    signal: pump_displacement_ratio
    within: {of: start, tol: 0.001}
    after: pump_servo.stuck
  - {name: "stroke fault, safe state: coil A 0 mA", signal: cmd_pump_current_a, equals: 0, after: pump_servo.stuck, within_s: 2}
  - {name: park brake applied, signal: cmd_park_brake_release, equals: false, after: pump_servo.stuck, within_s: 2}
  - {name: the engine stalls, signal: engine_stalled, equals: true, after: pump_servo.stuck, seen_within_s: 2.5}
  - {name: the run ends stalled, status: stalled}
