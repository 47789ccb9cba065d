<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>snapbot_evaluation</name>
  <version>0.1.0</version>
  <description>None</description>
  <maintainer email="snapbot-dlpg@example.com">Snapbot DLPG team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>dlpg</exec_depend>
  <exec_depend>dlpg_learner</exec_depend>
  <exec_depend>snapbot_description</exec_depend>
  <exec_depend>snapbot_episode</exec_depend>
  <exec_depend>snapbot_ros</exec_depend>
  <exec_depend>snapbot_sim</exec_depend>
  <exec_depend>python3-imageio</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
