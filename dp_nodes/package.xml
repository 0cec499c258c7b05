<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>dp_nodes</name>
  <version>0.1.0</version>
  <description>rclpy nodes of the dp-stand graph: thin adapters between dp_msgs topics and the sim_plant / static_tool cores.</description>
  <!-- catkin_pkg rejects package.xml files whose maintainer e-mail does not look like an address -->
  <maintainer email="maintainers@dp-stand.example.org">dp-stand maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>dp_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
