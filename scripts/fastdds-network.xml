<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS defaults for a graph open to the network (the scripts' network option,
     SNAPBOT_NETWORK=1): scripts/fastdds.xml with Fast DDS's built-in
     transports (UDP on every interface, and shared memory) instead of the
     loopback interface. Why each value: fastdds.xml; a test keeps the two
     files' values equal. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="snapbot_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseDuration><sec>60</sec><nanosec>0</nanosec></leaseDuration>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
  <data_writer profile_name="snapbot_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
