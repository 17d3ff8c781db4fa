<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS participant profile: every DDS socket of a ROS process on loopback.
  Loaded through FASTRTPS_DEFAULT_PROFILES_FILE (scripts/env.sh, dmp_lfd.ros.ros_isolation).
  Transports and locators only: no QoS, so every endpoint keeps the QoS its node codes.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- Shared memory binds no network socket and carries user data between local processes. -->
      <transport_descriptor>
        <transport_id>shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
      <!-- UDP sockets (listening and sending) only on 127.0.0.1; 32 participants per domain,
           as rmw_fastrtps uses for localhost discovery. -->
      <transport_descriptor>
        <transport_id>udp_loopback</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="loopback" is_default_profile="true">
      <rtps>
        <!-- These first: rmw_fastrtps appends its own transports after them. -->
        <userTransports>
          <transport_id>shm</transport_id>
          <transport_id>udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <!-- No default unicast locators: each transport offers its own (SHM and 127.0.0.1);
             a UDP-only list would turn shared memory off for user data. -->
        <builtin>
          <!-- A unicast locator and no multicast ones: no multicast socket is opened. -->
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
      </rtps>
    </participant>
  </profiles>
</dds>
