# The shipped fault suite: one short scenario per fault type of the catalogue
# (mwm_common.faults), each with the expectations of the built-in controller's and the
# machine's correct behaviour (the numbers and how they follow are in each file). mwm-test
# runs it when given no suite: `mwm-test --offline` in-process (the can_* tests are skipped:
# they need the bus), `mwm-test` through the live graph, `mwm-test --controller loop` with the
# built-in controller as an ECU on the bus (all tests), `mwm-test --controller can` with yours.
name: faults
description: every fault type against the built-in controller (or an ECU on the bus)
tests:
  - can_bus_off.yaml
  - can_hcmd1_lost.yaml
  - can_hcmd2_lost.yaml
  - coil_d8_open.yaml
  - coil_d8_short.yaml
  - coil_edc_a_open.yaml
  - coil_edc_a_short.yaml
  - coil_edc_b_open.yaml
  - coil_edc_b_short.yaml
  - engine_derate.yaml
  - engine_stall.yaml
  - hydraulic_charge_lost.yaml
  - hydraulic_leakage.yaml
  - hydraulic_relief_drift.yaml
  - sensor_engine_speed_dropout.yaml
  - sensor_engine_speed_gain.yaml
  - sensor_engine_speed_noise.yaml
  - sensor_engine_speed_not_available.yaml
  - sensor_engine_speed_offset.yaml
  - sensor_engine_speed_stuck.yaml
  - sensor_pump_displacement_not_available.yaml
  - sensor_pump_displacement_stuck.yaml
  - sensor_wheel_speed_dropout.yaml
  - sensor_wheel_speed_gain.yaml
  - sensor_wheel_speed_noise.yaml
  - sensor_wheel_speed_not_available.yaml
  - sensor_wheel_speed_offset.yaml
  - sensor_wheel_speed_stuck.yaml
  - servo_motor_stuck.yaml
  - servo_pump_stuck.yaml
