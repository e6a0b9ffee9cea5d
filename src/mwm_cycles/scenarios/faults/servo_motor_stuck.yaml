# Fault suite: motor servo stuck.
# The motor servo sticks at t = 5 s at the ratio it had (0.87). During the stop (from 5.5 s)
# the controller commands the maximum displacement (D8 current down to 320 mA): the servo
# model rises towards 1.0 at 1.5 strokes/s while the motor stays at 0.87. The stroke monitor
# trips when the motor has been more than 0.1 below its model for 0.2 s (0.1 of stroke at
# 1.5 strokes/s: 0.07 s, + 0.2 s, after the command has left 0.97; when it does is the operator
# model's stop: measured trip at 6.38 s), within 2 s of the fault: the safe state (pump 0 mA,
# park brake). The pump alone stops the machine (within 3.5 s of the fault).
name: servo_motor_stuck
extends: drive.yaml
title: "motor servo stuck"
faults:
  - {name: the fault, fault: motor_servo.stuck, from_s: 5}
expect:
  - name: motor ratio frozen
    signal: motor_displacement_ratio
    within: {of: start, tol: 0.001}
    after: motor_servo.stuck
  - {name: "stroke fault, safe state: pump coils 0 mA", signal: cmd_pump_current_a, equals: 0, after: motor_servo.stuck, within_s: 2}
  - {name: park brake applied, signal: cmd_park_brake_release, equals: false, after: motor_servo.stuck, within_s: 2}
  - {name: stops all the same, at_rest: true, after: motor_servo.stuck, within_s: 3.5}
