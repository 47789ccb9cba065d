<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>snapbot_bringup</name>
  <version>0.1.0</version>
  <description>The node graph's configurations as parameter files: the sim on ground truth or with the camera, in sim time or on the wall clock, rollout workers, the robot and the robot against the sim.</description>
  <maintainer email="snapbot-dlpg@example.com">Snapbot DLPG team</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
