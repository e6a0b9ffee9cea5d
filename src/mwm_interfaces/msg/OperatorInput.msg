# Operator input (cab controls) to the HST controller.
# Ratios are in [1]; the thesis gives pedal and joystick in %.

uint8 DRIVE_MODE_NORMAL=0           # accelerator pedal sets engine speed, manual gear shift (thesis 5.2)
uint8 DRIVE_MODE_OPTIMAL=1          # joystick sets the demand, automatic gear shift (thesis 5.2)
int8 DIRECTION_REVERSE=-1
int8 DIRECTION_NEUTRAL=0
int8 DIRECTION_FORWARD=1

std_msgs/Header header
uint8 drive_mode                    # DRIVE_MODE_*
bool work_mode                      # work mode: blocks the automatic gear shift in optimal mode
int8 direction                      # DIRECTION_*
float64 accelerator_pedal           # [1] 0..1 accelerator pedal position epsilon_CE
float64 joystick                    # [1] -1..1 drive joystick position eta (forward positive)
float64 brake_pedal                 # [1] 0..1 brake pedal position gamma
bool gear_up                        # gear up request (rising edge counts; normal mode)
bool gear_down                      # gear down request (rising edge counts; normal mode)
bool diff_lock                      # differential lock switch
