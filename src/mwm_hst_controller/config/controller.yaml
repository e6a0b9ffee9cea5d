# Parameters of the HST controller node (mwm_hst_controller); defaults from the thesis,
# chapter 5, and from the plant's machine description (mwm_plant.machine: idle and
# maximum engine speed, motor minimum displacement ratio). A ROS 2 params file:
# `--ros-args --params-file controller.yaml`. Nested groups become dotted parameter
# names (normal.n_ps_rpm). Units: SI unless the key says otherwise (_rpm = 1/min,
# _c = degC). GENERATED from mwm_hst_controller.control.params.SCHEMA: do not edit;
# regenerate with `python ros2_ws/gen_docs.py --write`.
controller_node:
  ros__parameters:
    rate_hz: 100.0  # control / ActuatorCommand rate [Hz]; a number in [1, 1000]
    state_timeout_s: 0.2  # no MachineState this long: safe output, ERROR [s]; a number in [0.001, 60]
    status_rate_hz: 10.0  # rate of controller_status and diagnostics [Hz]; a number in [1, 10]
    operator_timeout_s: 1.0  # no OperatorInput this long: neutral, park brake [s]; a number in [0, 60]
    # --- Engine speed demand n_DE = n_idl + (n_max - n_idl) * lever (thesis eq. 4.6)
    engine:
      n_idl_rpm: 850.0  # idle speed n_idl [1/min]; a number in [300, 3000] [A.1] (equal to plant engine.idle_speed_rpm)
      n_max_rpm: 2400.0  # maximum speed n_max [1/min]; a number in [500, 4000] [A.1] (equal to plant engine.max_speed_rpm)
    # --- Normal drive mode (Fig. 5.3): accelerator pedal sets n_DE; displacements follow the MEASURED engine speed
    normal:
      n_pump_start_rpm: 850.0  # pump ratio 0 [1/min]; a number in [300, 3000] [Fig. 5.3] (default plant engine.idle_speed_rpm)
      n_ps_rpm: 1600.0  # n_ps: pump full, motor destrokes [1/min]; a number in [300, 4000] [Fig. 5.3]
      n_motor_end_rpm: 2400.0  # motor at min ratio [1/min]; a number in [300, 5000] [Fig. 5.3] (default plant engine.max_speed_rpm)
      motor_min_ratio: 0.4  # smallest motor ratio used [1]; a number in [0.05, 1] [Fig. 5.3] (at least plant hst.motor_min_ratio)
    # --- Optimal drive mode (Fig. 5.5): joystick (forward part) sets n_DE; n_ps 1100 found by simulation
    optimal:
      n_pump_start_rpm: 850.0  # pump ratio 0 [1/min]; a number in [300, 3000] [Fig. 5.5] (default plant engine.idle_speed_rpm)
      n_ps_rpm: 1100.0  # n_ps: pump full, motor destrokes [1/min]; a number in [300, 4000] [Fig. 5.5]
      n_motor_end_rpm: 2400.0  # motor at min ratio [1/min]; a number in [300, 5000] [Fig. 5.5] (default plant engine.max_speed_rpm)
      motor_min_ratio: 0.4  # smallest motor ratio used [1]; a number in [0.05, 1] [Fig. 5.5] (at least plant hst.motor_min_ratio)
    # --- Operator gear shift (normal mode; optimal mode with work mode: buttons only)
    manual_shift:
      joystick_threshold: 0.8  # beyond +/- this: gear request [1]; a number in [0.1, 1]
      joystick_rearm: 0.5  # inside +/- this before the next [1]; a number in [0, 1]
      downshift_max_speed: 2.5  # 2->1 refused above this [m/s]; a number in [0, 50]
    # --- Automatic gear shift (optimal mode; work mode blocks it: the gear is kept)
    auto_shift:
      upshift_motor_ratio: 0.75  # 1->2 when motor ratio <= this [1]; a number in [0.05, 1]
      upshift_engine_speed_rpm: 1500.0  # ... and n >= this [1/min]; a number in [300, 5000]
      downshift_pump_ratio: 0.6  # 2->1 when pump demand <= this [1]; a number in [0, 1]
      downshift_max_speed: 2.5  # ... and speed <= this [m/s]; a number in [0, 50]
      dwell_s: 1.0  # a shift condition must hold this long [s]; a number in [0, 60]
      min_interval_s: 3.0  # minimum time between two shifts [s]; a number in [0, 600]
    # --- Travel direction forward / neutral / reverse
    direction:
      change_max_speed: 0.5  # reversing refused above this [m/s]; a number in [0, 20]
    # --- Brake pedal: 0..inching_end inching (pump taken back = HST braking), then the service brakes; standstill hold
    brake:
      inching_end: 0.3  # pedal 0..this takes the pump back [1]; a number in [0.01, 0.99]
      front_max_torque: 8000.0  # front service brake at pedal 1 [N m]; a number in [0, 100000]
      rear_max_torque: 8000.0  # rear service brake at pedal 1 [N m]; a number in [0, 100000]
      hold_torque: 3000.0  # standstill hold torque per axle [N m]; a number in [0, 100000]
      hold_speed: 0.05  # hold brake only below this speed [m/s]; a number in [0, 5]
      hold_release_pump_ratio: 0.05  # hold while |pump demand| < this [1]; a number in [0, 1]
      demand_zero: 0.01  # a lever at or below this is zero demand [1]; a number in [0, 0.5]
    # --- H1 A3 EDC pump control, 24 V (Table 5.1): solenoid A forward, B reverse; 0 A = neutral (safe)
    edc:
      threshold_current: 0.35  # threshold current (zero displacement) [A]; a number in [0, 3] [T5.1]
      end_current: 0.82  # end current (full displacement) [A]; a number in [0, 3] [T5.1]
      max_current: 0.92  # maximum current, never exceeded [A]; a number in [0, 3] [T5.1]
      pwm_frequency_hz: 100.0  # PWM frequency [Hz]; a number in [70, 200] [T5.1]
      resistance_20c: 14.2  # coil resistance at 20 degC [Ohm]; a number in [0.1, 1000] [T5.1]
      resistance_80c: 17.52  # coil resistance at 80 degC [Ohm]; a number in [0.1, 1000] [T5.1]
    # --- S51 D8 motor control, 24 V (Table 5.2): start current = MAXIMUM displacement; 0 A = maximum (safe)
    d8:
      start_current: 0.32  # start current (maximum displacement) [A]; a number in [0, 3] [T5.2]
      end_current: 0.594  # end current (minimum displacement) [A]; a number in [0, 3] [T5.2]
      max_current: 0.75  # maximum current, never exceeded [A]; a number in [0, 3] [T5.2]
      min_displacement_ratio: 0.4  # motor ratio at end current [1]; a number in [0.05, 1] [T5.2] (equal to plant hst.motor_min_ratio)
      pwm_frequency_hz: 100.0  # PWM frequency [Hz]; a number in [100, 200] [T5.2]
      resistance_20c: 21.2  # coil resistance at 20 degC [Ohm]; a number in [0.1, 1000] [T5.2]
      temp_coefficient: 0.00393  # resistance coefficient (copper) [1/K]; a number in [0, 0.01] [T5.2]
    # --- Stroke monitor: measured pump/motor displacement against a model of the servos driven by the commanded currents; not following -> safe state
    stroke:
      pump_time_constant_s: 0.15  # model: servo lag [s]; a number in [0.001, 5] (at least plant actuators.edc_time_constant_s)
      pump_rate_limit_per_s: 2.0  # model: rate [1/s]; a number in [0.05, 100] (at most plant actuators.edc_rate_limit_per_s)
      motor_time_constant_s: 0.2  # model: servo lag [s]; a number in [0.001, 5] (at least plant actuators.d8_time_constant_s)
      motor_rate_limit_per_s: 1.5  # model: rate [1/s]; a number in [0.05, 100] (at most plant actuators.d8_rate_limit_per_s)
      band: 0.1  # |measured - model| above this: not following [1]; a number in [0.01, 2]
      debounce_s: 0.2  # not following this long -> safe state [s]; a number in [0.01, 10]
    # --- PWM current driver of the solenoids: duty = I * R(T) / U_supply
    pwm_driver:
      supply_voltage: 24.0  # driver supply voltage [V]; a number in [1, 60]
      coil_temperature_c: 20.0  # coil temperature [degC]; a number in [-40, 150]
