<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypelevel="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>neatgru_controller</name>
  <version>0.1.0</version>
  <description>NEAT and NEAT-GRU: genomes, file formats, batched networks, evolution operators, genome controller node</description>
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
