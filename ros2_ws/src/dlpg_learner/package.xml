<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>dlpg_learner</name>
  <version>0.1.0</version>
  <description>The DLPG learner on Snapbot: the run directory (checkpoints, episode log, lock) and the learner node that trains and deploys.</description>
  <maintainer email="snapbot-dlpg@example.com">Snapbot DLPG team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>dlpg</exec_depend>
  <exec_depend>snapbot_description</exec_depend>
  <exec_depend>snapbot_episode</exec_depend>
  <exec_depend>snapbot_interfaces</exec_depend>
  <exec_depend>snapbot_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <test_depend>snapbot_sim</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-yaml</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
