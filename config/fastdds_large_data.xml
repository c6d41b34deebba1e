<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile for ROS 2 processes (rclpy, rclcpp, ros2 CLI) that receive
  large messages (range images, subscan sets, point clouds) from the Rust nodes.

  RustDDS sends a large sample as a burst of UDP datagrams; with the kernel's
  default receive buffer Fast DDS drops most of them and samples over about
  200 KiB never arrive. A 4 MiB receive buffer fixes that. Use it with
    export FASTRTPS_DEFAULT_PROFILES_FILE=<repo>/config/fastdds_large_data.xml
  and allow the kernel to grant it (once per machine, as root):
    sysctl -w net.core.rmem_max=4194304
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>udp_large_buffers</transport_id>
      <type>UDPv4</type>
      <receiveBufferSize>4194304</receiveBufferSize>
      <sendBufferSize>4194304</sendBufferSize>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>shm_default</transport_id>
      <type>SHM</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="retrieval_large_data" is_default_profile="true">
    <rtps>
      <listenSocketBufferSize>4194304</listenSocketBufferSize>
      <sendSocketBufferSize>4194304</sendSocketBufferSize>
      <userTransports>
        <transport_id>udp_large_buffers</transport_id>
        <transport_id>shm_default</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
