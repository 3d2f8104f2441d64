<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypelevel="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <!-- The one message of tf2_msgs that /tf and /tf_static carry, built into the venv by
       scripts/build_interfaces.py because tf2_msgs has no PyPI wheel. Same name, same definition
       (so the same type hash) as ROS 2 Jazzy's tf2_msgs/msg/TFMessage: a ROS install's package wins. -->
  <name>tf2_msgs</name>
  <version>0.36.14</version>
  <description>tf2_msgs/msg/TFMessage for a venv without a ROS install (neatnav build)</description>
  <maintainer email="dev@neatnav.invalid">neatnav developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
