<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>dmp_core</name>
  <version>0.1.0</version>
  <description>ROS-free Dynamic Movement Primitives: positional and Cartesian (position + unit quaternion) DMPs, learning from one demonstration, closed-loop stepping and batch rollouts.</description>
  <maintainer email="dev@example.com">dmp_core maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
