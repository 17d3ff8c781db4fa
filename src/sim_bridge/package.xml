<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sim_bridge</name>
  <version>0.1.0</version>
  <description>MuJoCo simulation of the thesis's scene (table, can, cup) with a UR5e or a Panda arm, its ROS 2
    nodes (sim_node, track_object) and a scripted kinesthetic teacher that records demonstrations as bags.</description>
  <maintainer email="lfd@example.com">LfD maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>lfd_msgs</exec_depend>
  <exec_depend>dmp_lfd</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
