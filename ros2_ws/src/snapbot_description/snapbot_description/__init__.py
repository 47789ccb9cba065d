"""Snapbot's robot facts, shared by every package: joints, limits, model files,
and the trajectory contract that the driver and the sim both enforce.

ROS-free: imports without rclpy or any message package; the ROS glue that
every node shares (node main, the action server, pose messages) is snapbot_ros.
"""
from snapbot_description.joints import JointTable, load_joint_table, share_dir
from snapbot_description.trajectory import (
    MAX_REPEATS,
    ExecutionResult,
    Plan,
    Progress,
    TrajectoryError,
    TrajectoryPlayer,
    make_plan,
)

__all__ = [
    'JointTable', 'load_joint_table', 'share_dir',
    'MAX_REPEATS', 'ExecutionResult', 'Plan', 'Progress', 'TrajectoryError', 'TrajectoryPlayer', 'make_plan',
]
