<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mwm_bringup</name>
  <version>0.1.0</version>
  <description>Launch files and parameter files that start the mwm-hil emulator (plant, controller, CAN bridge).</description>
  <maintainer email="mwm-hil@example.com">mwm-hil maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>mwm_interfaces</exec_depend>
  <exec_depend>mwm_common</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>mwm_plant</exec_depend>
  <exec_depend>mwm_hst_controller</exec_depend>
  <exec_depend>mwm_can_bridge</exec_depend>
  <exec_depend>mwm_cycles</exec_depend>
  <!-- the graph with the Foxglove server (foxglove:=true) starts its foxglove_node -->
  <exec_depend>mwm_foxglove</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-pandas</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ros2launch</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
