cmake_minimum_required(VERSION 3.8)
project(snapbot_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "action/ExecuteTrajectory.action"
  "msg/EpisodeResult.msg"
  "msg/OperatorCall.msg"
  "srv/ResetSim.srv"
  "srv/RunEpisode.srv"
  DEPENDENCIES builtin_interfaces geometry_msgs trajectory_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
