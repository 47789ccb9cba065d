<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>dlpg</name>
  <version>0.1.0</version>
  <description>Deep latent policy gradient (Choi and Kim), ROS-free and robot-free: Gaussian random paths, the latent policy, the DLPG and REINFORCE updates, the trainer.</description>
  <maintainer email="snapbot-dlpg@example.com">Snapbot DLPG team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
