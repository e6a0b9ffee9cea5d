<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile of the mwm-hil workspace (FASTRTPS_DEFAULT_PROFILES_FILE, exported by
  `source ros2_ws/install/setup.bash`).

  With the defaults, publisher and subscriber processes on this project's machines often matched
  only after a 2.5-3 s stall; 30 initial announcements every 100 ms brought matching under 0.22 s.
  Locality (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) is set by the environment, not here.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="mwm_hil_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <initialAnnouncements>
            <count>30</count>
            <period>
              <sec>0</sec>
              <nanosec>100000000</nanosec>
            </period>
          </initialAnnouncements>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
