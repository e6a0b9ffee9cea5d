cmake_minimum_required(VERSION 3.8)
project(mwm_interfaces)

# Message definitions of the mwm-hil emulator. All fields are SI units (REP 103);
# the unit of each field is written in its comment (`ros2 interface show` prints it).

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

# The generators: by default only those the Python nodes need (the type descriptions, the C
# types, their Fast DDS and introspection type supports, the C type support dispatch, the
# Python bindings). The C++ ones (rosidl_generator_cpp and the three C++ type supports) took
# most of this package's build time and no node here is C++: -DMWM_INTERFACES_CPP=ON runs them
# as well (all of rosidl_default_generators), e.g. for a C++ node using these messages.
option(MWM_INTERFACES_CPP "also generate the C++ message types and type supports" OFF)
if(NOT MWM_INTERFACES_CPP)
  list(FILTER AMENT_EXTENSIONS_rosidl_generate_idl_interfaces EXCLUDE REGEX
    "^rosidl_(generator_cpp|typesupport_cpp|typesupport_fastrtps_cpp|typesupport_introspection_cpp):")
endif()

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
