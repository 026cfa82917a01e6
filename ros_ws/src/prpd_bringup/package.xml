<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>prpd_bringup</name>
  <version>0.1.0</version>
  <description>PRPD bringup: launch files and parameter sets for the sim and rig node sets.</description>
  <maintainer email="prpd@example.com">PRPD project</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>prpd_sim_node</exec_depend>
  <exec_depend>prpd_policy_node</exec_depend>
  <exec_depend>prpd_perception</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
