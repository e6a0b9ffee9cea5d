<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mwm_common</name>
  <version>0.1.0</version>
  <description>Shared core of the mwm-hil nodes: configuration errors reported in one line with exit code 2; the one entry-point shape of every node (clean exit on SIGINT/SIGTERM, unknown parameters refused); one dataclass per mwm_interfaces message with its conversion to and from ROS messages.</description>
  <maintainer email="mwm-hil@example.com">mwm-hil maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <!-- ros_messages.py only (imported when first converting); messages.py is plain Python -->
  <exec_depend>mwm_interfaces</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
