<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>prpd_perception</name>
  <version>0.1.0</version>
  <description>PRPD perception: rock detector (camera), force detector (FT sensor), bucket state (joint encoders).</description>
  <maintainer email="prpd@example.com">PRPD project</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <!-- prpd_core (the plain modules these nodes call) is a pip package of this repository. -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
