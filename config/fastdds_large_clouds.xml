<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile for 848x480 and 1280x720 organized clouds (8-30 MB at 30 Hz) between the
  processes of one machine: a 100 MB shared-memory segment, so that a whole cloud fits in it
  instead of being fragmented through UDP. Use it with
    export FASTRTPS_DEFAULT_PROFILES_FILE=<share>/config/fastdds_large_clouds.xml
  for every process of the cell (the camera driver included), before they start.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profile">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>large_shm</transport_id>
      <type>SHM</type>
      <segment_size>104857600</segment_size>
      <maxMessageSize>104857600</maxMessageSize>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="large_clouds" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>large_shm</transport_id>
        <transport_id>udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
