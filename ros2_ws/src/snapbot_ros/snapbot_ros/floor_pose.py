"""Poses on the floor plane as geometry_msgs/PoseStamped (the graph's convention:
z = 0, yaw as a quaternion about z, REP 103), written and read in one place."""
from __future__ import annotations

import math

from geometry_msgs.msg import PoseStamped

from snapbot_ros.frames import FLOOR_FRAME
from snapbot_ros.wire import Wire


def floor_pose_msg(x: float, y: float, yaw: float, frame_id: str = FLOOR_FRAME, stamp=None) -> PoseStamped:
    """A fast publisher sends FloorPoseWire's bytes instead (building the
    message costs as much as publishing it)."""
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.pose.position.x, msg.pose.position.y = float(x), float(y)
    msg.pose.orientation.z, msg.pose.orientation.w = _yaw_zw(yaw)
    return msg


def _yaw_zw(yaw: float) -> tuple[float, float]:
    return math.sin(yaw / 2), math.cos(yaw / 2)


class FloorPoseWire:
    """floor_pose_msg as the bytes a publisher sends (snapbot_ros.wire): the
    sim's ground truth at its pose rate costs a third of a message object."""

    def __init__(self, frame_id: str = FLOOR_FRAME):
        self._wire = Wire(floor_pose_msg(0.0, 0.0, 0.0, frame_id), 'header.stamp.sec', 'header.stamp.nanosec',
                          'pose.position.x', 'pose.position.y', 'pose.orientation.z', 'pose.orientation.w')

    def __call__(self, x: float, y: float, yaw: float, stamp) -> bytes:
        return self._wire.pack(stamp.sec, stamp.nanosec, float(x), float(y), *_yaw_zw(yaw))


def floor_pose(msg: PoseStamped) -> tuple[float, float, float]:
    """(x, y, yaw) of a PoseStamped; yaw from the full quaternion."""
    q = msg.pose.orientation
    yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
    return msg.pose.position.x, msg.pose.position.y, yaw
