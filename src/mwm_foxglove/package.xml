<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mwm_foxglove</name>
  <version>0.1.0</version>
  <description>Foxglove live view of the mwm-hil emulator: every topic of the graph on a Foxglove WebSocket server, client publishing of the operator's controls and the environment.</description>
  <maintainer email="mwm-hil@example.com">mwm-hil maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>mwm_interfaces</exec_depend>
  <exec_depend>mwm_common</exec_depend>
  <!-- the layouts' gauge ranges: the plant's machine facts -->
  <exec_depend>mwm_plant</exec_depend>
  <!-- foxglove-sdk (the WebSocket server) has no rosdep key: install it with pip
       (pinned in ros2_ws/requirements.txt; `pip install foxglove-sdk` on a stock ROS machine). -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
