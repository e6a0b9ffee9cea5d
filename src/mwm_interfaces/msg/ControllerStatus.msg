# Internal state of the HST controller and its PWM output stage (diagnostics beyond diagnostic_msgs).

std_msgs/Header header
uint8 drive_mode                    # OperatorInput.DRIVE_MODE_*
int8 direction                      # engaged travel direction, OperatorInput.DIRECTION_*
float64 engine_speed_demand         # [rad/s] demanded engine speed n_DE
float64 pump_displacement_demand    # [1] -1..1 demanded pump displacement ratio
float64 motor_displacement_demand   # [1] 0..1 demanded motor displacement ratio
uint8 gear_demand                   # gear the controller wants (1 or 2)
float64 hst_brake_fraction          # [1] 0..1 share of the brake pedal taken by HST braking
# PWM output stage (24 V driver), per solenoid: EDC A, EDC B, D8
float64 pwm_frequency_pump          # [Hz] EDC PWM frequency
float64 pwm_frequency_motor         # [Hz] D8 PWM frequency
float64 duty_pump_a                 # [1] 0..1 PWM duty cycle
float64 duty_pump_b                 # [1]
float64 duty_motor                  # [1]
bool supply_limited                 # a commanded current needs more than the supply voltage can drive
bool plant_state_stale              # no plant state within the timeout: outputs in the safe state
uint32 rejected_inputs              # operator inputs rejected (NaN / out of range) since start
