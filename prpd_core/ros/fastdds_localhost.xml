<?xml version="1.0" encoding="UTF-8" ?>
<!-- PRPD default Fast DDS participant profile (set through FASTRTPS_DEFAULT_PROFILES_FILE by
     prpd_core.ros.launcher): a 16 MB shared-memory segment so that 640x480 colour/depth frames fit
     (the default 0.5 MB does not), and a UDPv4 transport restricted to the loopback interface, with
     the built-in transports off. Discovery stays on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>prpd_shm_16mb</transport_id>
        <type>SHM</type>
        <segment_size>16777216</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>prpd_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="prpd_localhost" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>prpd_shm_16mb</transport_id>
          <transport_id>prpd_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
