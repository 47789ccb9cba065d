<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS defaults for every node of the graph (scripts/env.sh points
     FASTRTPS_DEFAULT_PROFILES_FILE here unless it is set; with the scripts' network option, at
     fastdds-network.xml, this file without the transports). ROS QoS (history,
     depth, reliability, durability) still comes from each node; this file sets
     only what ROS QoS cannot.

     Transports: UDP on the loopback interface only, and shared memory.
     Discovery on this host (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) decides
     whom a node looks for, not where it listens: with Fast DDS's built-in
     transports every receiving socket binds 0.0.0.0. Here they bind
     127.0.0.1 (docs/graph.md, network, has what `ss` shows).

     heartbeatPeriod: how soon a reliable writer offers again what a reader
     missed. On one host the data go through shared memory, whose port queue
     holds 512 messages a participant; a node that stalls (a loaded host)
     overflows it, and a reliable reader then holds back every later message
     until the writer's next heartbeat repairs the gap: 3 s by default, which
     the reward node saw as "no pose for N s while upright" (docs/speed.md).
     At 0.1 s a stalled reader catches up within a tenth of a second.

     leaseDuration: how long the others wait for a silent participant before
     they drop it (Fast DDS: 20 s). A process stopped for longer (SIGSTOP, a
     suspended machine) is dropped by its peers but, when it comes back, it
     has not dropped them; they never match its endpoints again
     (eProsima/Fast-DDS#155) and the link is gone for good: every reset timed
     out after a 20 s stall. 60 s absorbs a stall of up to a minute (a test
     stops the sim for 30 s); after a longer one the reward node stops with
     the cause (snapbot_episode reward_node, Unanswered). A longer lease would
     also keep a killed node's ghost on the graph that long. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>loopback_udp</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>shared_memory</transport_id>
      <type>SHM</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="snapbot_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>loopback_udp</transport_id>
        <transport_id>shared_memory</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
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
