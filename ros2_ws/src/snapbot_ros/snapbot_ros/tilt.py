"""The torso's orientation as sensor_msgs/Imu, and its tilt, in one place.

The sim publishes the torso's orientation as an IMU on the torso would
(orientation only: angular velocity and acceleration marked not provided,
REP 145), stamped in the clock of its poses, so that a client can put each
tilt in the episode it belongs to. The tilt is the angle between the
torso's up axis and the world's: 0 upright, pi on its back."""
from __future__ import annotations

import math

from sensor_msgs.msg import Imu

from snapbot_ros.frames import TORSO_FRAME


def imu_msg(quaternion_wxyz, stamp, frame_id: str = TORSO_FRAME) -> Imu:
    """An orientation-only Imu of the torso in the world frame (w, x, y, z);
    a fast publisher sends ImuWire's bytes instead."""
    msg = Imu()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    o = msg.orientation
    o.w, o.x, o.y, o.z = (float(v) for v in quaternion_wxyz)
    msg.angular_velocity_covariance[0] = -1.0      # not provided
    msg.linear_acceleration_covariance[0] = -1.0   # not provided
    return msg


#: rad^2, an Imu's orientation variance about an axis that is not observed.
UNOBSERVED = 1e6


def marker_tilt_msg(yaw: float, tilt: float, stamp, frame_id: str = TORSO_FRAME) -> Imu:
    """The localizer's tilt (snapbot_localizer.localizer.marker_tilt) as an Imu:
    the torso turned by ``yaw``, then tipped by ``tilt`` about its lateral
    axis, so that ``tilt(msg)`` gives it back. The markers show neither the
    sign of that tip nor a roll about the forward axis: both are declared in
    the covariance (roll UNOBSERVED)."""
    cy, sy, ct, st = math.cos(yaw / 2), math.sin(yaw / 2), math.cos(tilt / 2), math.sin(tilt / 2)
    msg = imu_msg((cy * ct, -sy * st, cy * st, sy * ct), stamp, frame_id)
    msg.orientation_covariance[0] = UNOBSERVED
    return msg


class ImuWire:
    """imu_msg as the bytes a publisher sends (snapbot_ros.wire), for the sim's
    pose rate. The wire needs rclpy: imported here, so the rest of this
    module stays ROS-free."""

    def __init__(self, frame_id: str = TORSO_FRAME):
        from snapbot_ros.wire import Wire
        self._wire = Wire(imu_msg((1.0, 0.0, 0.0, 0.0), Imu().header.stamp, frame_id), 'header.stamp.sec', 'header.stamp.nanosec',
                          'orientation.w', 'orientation.x', 'orientation.y', 'orientation.z')

    def __call__(self, quaternion_wxyz, stamp) -> bytes:
        return self._wire.pack(stamp.sec, stamp.nanosec, *(float(v) for v in quaternion_wxyz))


def tilt(msg: Imu) -> float:
    """rad between the up axis of an Imu's orientation and the vertical."""
    q = msg.orientation
    n = q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z
    up_z = 1.0 - 2.0 * (q.x * q.x + q.y * q.y) / n if n > 0 else 1.0
    return math.acos(max(-1.0, min(1.0, up_z)))
