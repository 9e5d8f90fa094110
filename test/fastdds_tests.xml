<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant defaults for the test suite (test/conftest.py points
  FASTRTPS_DEFAULT_PROFILES_FILE here unless it is set). A participant announces
  itself every 0.25 s instead of every 3 s: when the five initial announcements
  of a node process just started are missed, the test saw its first message
  ~3.6 s after the start instead of ~1.2 s (every other imu_sim test, issue 16).
  Everything else is Fast DDS's default, as for a user.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="insalign_tests" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseAnnouncement>
            <sec>0</sec>
            <nanosec>250000000</nanosec>
          </leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
