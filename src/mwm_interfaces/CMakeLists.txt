cmake_minimum_required(VERSION 3.8)
project(mwm_interfaces)

# Message definitions of the mwm-hil emulator. All fields are SI units (REP 103);
# the unit of each field is written in its comment (`ros2 interface show` prints it).

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

# Listed explicitly; a message used inside another one comes first
# (MachineState contains an EnergyBalance).
set(msg_files
  "msg/EnergyBalance.msg"
  "msg/MachineState.msg"
  "msg/ActuatorCommand.msg"
  "msg/OperatorInput.msg"
  "msg/WorkEnvironment.msg"
  "msg/ControllerStatus.msg"
  "srv/InjectFault.srv"
)

rosidl_generate_interfaces(${PROJECT_NAME}
  ${msg_files}
  DEPENDENCIES builtin_interfaces std_msgs
)

ament_export_dependencies(rosidl_default_runtime)

ament_package()
