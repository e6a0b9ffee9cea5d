<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mwm_can_bridge</name>
  <version>0.1.0</version>
  <description>Bridge between the ROS 2 graph and a J1939 CAN bus (SocketCAN on a real machine, a python-can remote hub in tests).</description>
  <maintainer email="mwm-hil@example.com">mwm-hil maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>mwm_interfaces</exec_depend>
  <exec_depend>mwm_common</exec_depend>
  <exec_depend>mwm_plant</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-can</exec_depend>
  <!-- cantools (DBC encode/decode) has no rosdep key used here: install it with pip
       (pinned in ros2_ws/requirements.txt; `pip install cantools` on a stock ROS machine). -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
