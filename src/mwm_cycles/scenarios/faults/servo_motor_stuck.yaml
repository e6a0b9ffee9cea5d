# Fault suite: motor servo stuck.
# The motor servo sticks from t = 5 s: during the stop the controller commands the maximum
# displacement (D8 current down to 320 mA), the motor keeps the ratio it had at 5 s; the pump
# alone stops the machine (within 3 s of the stop's start at 5.5 s).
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
  - {name: stops all the same, at_rest: true, after: motor_servo.stuck, within_s: 3.5}
