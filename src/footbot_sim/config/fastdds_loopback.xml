<?xml version="1.0" encoding="UTF-8" ?>
<!--
  neatnav's Fast DDS profile: every participant talks over shared memory and UDP on 127.0.0.1 only.
  Every socket DDS receives on is bound to 127.0.0.1 (rmw_fastrtps's LOCALHOST mode adds only send-only
  sockets beyond it), and there is no multicast: discovery goes to the unicast ports of the first participants on 127.0.0.1 (maxInitialPeersRange of them per domain).
  Every neatnav start-up (nodes, launchers, the ROS tests) points FASTRTPS_DEFAULT_PROFILES_FILE here,
  with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, unless the caller set a profile (footbot_sim.ros_config).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>neatnav_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>neatnav_udp_loopback</transport_id>
      <type>UDPv4</type>
      <maxInitialPeersRange>64</maxInitialPeersRange>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="neatnav_loopback" is_default_profile="true">
    <rtps>
      <useBuiltinTransports>false</useBuiltinTransports>
      <userTransports>
        <transport_id>neatnav_shm</transport_id>
        <transport_id>neatnav_udp_loopback</transport_id>
      </userTransports>
      <builtin>
        <metatrafficUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </initialPeersList>
      </builtin>
      <defaultUnicastLocatorList>
        <locator>
          <udpv4>
            <address>127.0.0.1</address>
          </udpv4>
        </locator>
      </defaultUnicastLocatorList>
    </rtps>
  </participant>
</profiles>
