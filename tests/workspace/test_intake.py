"""snapbot_ros.intake over real DDS: messages are taken by whoever looks, on
the owner's topic names, in order, and only what arrived."""
import time

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header

from snapbot_ros.intake import Intake


def taken_until(intake, got, n, timeout=5.0):
    deadline = time.monotonic() + timeout
    while len(got) < n and time.monotonic() < deadline:
        intake.take()
        time.sleep(0.01)
    return got


def test_intake_takes_on_the_owners_resolved_topics_in_order(ros_context, ros):
    # The owner remaps its pose topic and lives in a namespace: the intake follows both.
    owner = Node('reward', namespace='/w7', context=ros_context,
                 cli_args=['--ros-args', '-r', 'snapbot/pose:=/elsewhere/pose'])
    intake = Intake(owner)
    try:
        poses, headers = [], []
        intake.subscribe(PoseStamped, 'snapbot/pose', lambda m: poses.append(m.pose.position.x), 100)
        intake.subscribe(Header, 'frames', lambda m: headers.append(m.frame_id), 100)
        assert intake.node.get_fully_qualified_name() == '/w7/reward_intake'
        remapped = ros.node.create_publisher(PoseStamped, '/elsewhere/pose', 100)
        unremapped = ros.node.create_publisher(PoseStamped, '/w7/snapbot/pose', 100)
        frames = ros.node.create_publisher(Header, '/w7/frames', 100)
        ros.spin_until(lambda: remapped.get_subscription_count() and frames.get_subscription_count(), 10.0,
                       'the intake to match')
        assert unremapped.get_subscription_count() == 0
        assert intake.take() == 0  # nothing has come
        for i in range(50):
            msg = PoseStamped()
            msg.pose.position.x = float(i)
            remapped.publish(msg)
            unremapped.publish(PoseStamped())
        frames.publish(Header(frame_id='a'))
        taken_until(intake, poses, 50)
        taken_until(intake, headers, 1)
        assert poses == [float(i) for i in range(50)]
        assert headers == ['a']
        time.sleep(0.2)
        assert intake.take() == 0  # each message once
    finally:
        intake.destroy()
        owner.destroy_node()


def test_the_intake_node_offers_no_services(ros_context, ros):
    """Nobody spins it: a service there would never answer."""
    owner = Node('owner', context=ros_context)
    intake = Intake(owner)
    try:
        ros.spin_until(lambda: {('owner', '/'), ('owner_intake', '/')} <= set(
            ros.node.get_node_names_and_namespaces()), 10.0, 'the owner and its intake in the graph')
        assert ros.node.get_service_names_and_types_by_node('owner_intake', '/') == []
        assert ros.node.get_service_names_and_types_by_node('owner', '/') != []
    finally:
        intake.destroy()
        owner.destroy_node()


def test_under_sim_time_the_owners_clock_is_what_the_intake_took(ros_context, ros):
    owner = Node('timed', context=ros_context, parameter_overrides=[Parameter('use_sim_time', value=True)])
    intake = Intake(owner)
    try:
        intake.take_clock()
        assert not [s for s in owner.subscriptions if s.msg_type is Clock]  # its executor takes none
        clock = ros.node.create_publisher(Clock, '/clock', 10)
        ros.spin_until(lambda: clock.get_subscription_count() > 0, 10.0, 'the intake on /clock')
        for sec in (5, 6, 7):
            clock.publish(Clock(clock=Time(sec=sec)))
        time.sleep(0.3)
        assert owner.get_clock().now().nanoseconds == 0  # nothing taken yet
        intake.take()
        assert owner.get_clock().now().nanoseconds == 7 * 10**9  # the latest
    finally:
        intake.destroy()
        owner.destroy_node()


def test_on_the_wall_clock_take_clock_changes_nothing(ros_context):
    owner = Node('walled', context=ros_context)
    intake = Intake(owner)
    try:
        intake.take_clock()
        assert intake.take() == 0 and owner.get_clock().now().nanoseconds > 10**18
    finally:
        intake.destroy()
        owner.destroy_node()
