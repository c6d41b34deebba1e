<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tf2_msgs</name>
  <version>0.36.0</version>
  <description>The TFMessage interface of ROS 2 Jazzy's tf2_msgs (the message on /tf and /tf_static) alone, for Python environments without a tf2_msgs wheel; same type name and definition, so it talks to any tf publisher.</description>
  <maintainer email="maintainers@active-vision-retrieval.org">Active-vision retrieval maintainers</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
