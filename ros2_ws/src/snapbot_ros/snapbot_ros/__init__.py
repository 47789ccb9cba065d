"""What every Snapbot node shares on the ROS side: the one main(), the
/snapbot/execute_trajectory action server and a race-free client, floor poses
as PoseStamped, and the loading of node defaults from config/ YAML.

Nothing is imported here, so the ROS-free module (params) loads without rclpy;
the robot's facts themselves live in snapbot_description.
"""
