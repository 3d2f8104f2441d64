<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypelevel="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ibug_controller</name>
  <version>0.1.0</version>
  <description>I-Bug 2 baseline controller and its reusable wall follower, as a batched policy and a ROS node</description>
  <maintainer email="dev@neatnav.invalid">neatnav developers</maintainer>
  <license>MIT</license>
  <exec_depend>footbot_sim</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
