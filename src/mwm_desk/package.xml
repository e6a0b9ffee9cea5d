<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mwm_desk</name>
  <version>0.1.0</version>
  <description>Live control desk (web page) of the mwm-hil emulator.</description>
  <maintainer email="mwm-hil@example.com">mwm-hil maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>mwm_interfaces</exec_depend>
  <exec_depend>mwm_common</exec_depend>
  <exec_depend>mwm_plant</exec_depend>
  <exec_depend>mwm_hst_controller</exec_depend>
  <exec_depend>mwm_cycles</exec_depend>
  <exec_depend>mwm_bringup</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- NiceGUI (the web page; it brings FastAPI and uvicorn) has no rosdep key used here:
       install it with pip (pinned in ros2_ws/requirements.txt; `pip install nicegui`). -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
