"""snapbot_ros.wire: a message written into its serialized bytes is the message
rclpy would have serialized, field for field, for the sim's high-rate topics."""
import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from snapbot_ros.floor_pose import FloorPoseWire, floor_pose, floor_pose_msg
from snapbot_ros.stamps import time_msg
from snapbot_ros.tilt import ImuWire, imu_msg
from snapbot_ros.wire import Wire

rng = np.random.default_rng(7)


def same(data: bytes, msg) -> bool:
    """What a subscriber reads from `data` is `msg`. Not bytes == serialize_message(msg):
    CDR's padding bytes are left as they were in memory, so they differ run to run."""
    return len(data) == len(serialize_message(msg)) and deserialize_message(data, type(msg)) == msg


def draws(n=20):
    for _ in range(n):
        yield float(rng.uniform(0, 2e9)), *rng.normal(0.0, 3.0, 3)


@pytest.mark.parametrize('frame_id', ['floor', 'a_much_longer_frame_name', 'w'])
def test_a_floor_pose_on_the_wire_is_the_message_serialized(frame_id):
    wire = FloorPoseWire(frame_id)
    for t, x, y, yaw in draws():
        stamp = time_msg(t)
        data = wire(x, y, yaw, stamp)
        assert same(data, floor_pose_msg(x, y, yaw, frame_id, stamp))
        back = deserialize_message(data, PoseStamped)
        assert back.header.frame_id == frame_id and back.header.stamp == stamp
        assert floor_pose(back) == pytest.approx((x, y, np.arctan2(np.sin(yaw), np.cos(yaw))))


def test_an_imu_on_the_wire_is_the_message_serialized():
    wire = ImuWire()
    for t, *_ in draws():
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        stamp = time_msg(t)
        assert same(wire(q, stamp), imu_msg(q, stamp))


def test_joint_states_and_the_clock_on_the_wire():
    names = [f'joint_{i}' for i in range(8)]
    template = JointState(name=names, position=[0.0] * 8, velocity=[0.0] * 8)
    wire = Wire(template, 'header.stamp.sec', 'header.stamp.nanosec', 'position', 'velocity')
    clock = Wire(Clock(), 'clock.sec', 'clock.nanosec')
    for t, *_ in draws():
        q, dq = rng.normal(size=8), rng.normal(size=8)
        stamp = time_msg(t)
        expected = JointState(name=names, position=q.tolist(), velocity=dq.tolist())
        expected.header.stamp = stamp
        assert same(wire.pack(stamp.sec, stamp.nanosec, q, dq), expected)
        assert same(clock.pack(stamp.sec, stamp.nanosec), Clock(clock=stamp))


def test_a_field_without_a_fixed_place_is_refused():
    with pytest.raises(ValueError, match='not a fixed-size number'):
        Wire(String(data='x'), 'data')
    with pytest.raises(ValueError, match='empty'):
        Wire(JointState(), 'position')   # no length to hold values in
    with pytest.raises(ValueError, match='no field'):
        Wire(PoseStamped(), 'pose.position.w')
    with pytest.raises(ValueError, match='overlaps'):
        Wire(PoseStamped(), 'pose.position.x', 'pose.position.x')


def test_values_must_match_the_fields():
    wire = Wire(Clock(), 'clock.sec', 'clock.nanosec')
    with pytest.raises(ValueError, match='2 values expected'):
        wire.pack(1)
    joints = Wire(JointState(name=['a', 'b'], position=[0.0, 0.0]), 'position')
    with pytest.raises(Exception):
        joints.pack([1.0, 2.0, 3.0])   # a sequence longer than the template's


def test_a_float32_field_reads_back():
    """Its markers must be exact in float32, or the read-back check refuses the field."""
    from std_msgs.msg import Float32
    wire = Wire(Float32(), 'data')
    v = float(np.float32(0.1))
    assert same(wire.pack(v), Float32(data=v))
