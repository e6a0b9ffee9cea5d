# Actuator command from the HST controller (or an ECU through the CAN bridge) to the plant.
# Units: SI (REP 103). A current of 0 A means "solenoid not energised".

std_msgs/Header header
float64 pump_current_a              # [A] H1 EDC solenoid A (forward); 0.35 A threshold .. 0.82 A full, max 0.92 A
float64 pump_current_b              # [A] H1 EDC solenoid B (reverse); same characteristic
float64 motor_current               # [A] S51 D8 solenoid; <= 0.32 A maximum displacement .. 0.594 A minimum, max 0.75 A
float64 engine_speed_request        # [rad/s] engine speed demand to the governor (idle 89.0 .. max 251.3 rad/s)
uint8 gear_request                  # 1 or 2; 0 = keep the engaged gear
float64 brake_torque_front          # [N m] service brake torque, front axle, >= 0
float64 brake_torque_rear           # [N m] service brake torque, rear axle, >= 0
bool diff_lock                      # request the central differential lock
bool park_brake_release             # true = release the spring-applied park brake (hydraulic release
                                    # pressure on); false, an absent or a stale command = park brake applied
