<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>snapbot_description</name>
  <version>0.1.0</version>
  <description>Snapbot's robot facts: joint names and order, limits, the MJCF model, default servo calibration, and the trajectory contract shared by driver and sim.</description>
  <maintainer email="snapbot-dlpg@example.com">Snapbot DLPG team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
