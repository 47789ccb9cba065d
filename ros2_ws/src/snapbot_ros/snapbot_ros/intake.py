"""Subscriptions that the thread which reads them takes itself, no executor.

rclpy's executor spends about a quarter of a millisecond of Python on every
message it hands to a callback (a wait set rebuilt for every one, then the
callback's task); the sim's ground truth and tilt at 30 Hz of sim time, 50 to
100 times faster than real time, are thousands of messages a wall second,
and they were most of the reward node's CPU (docs/speed.md). A thread that
polls anyway, as the reward node's episode does, takes what has arrived
each time it looks, at about a fifth of that cost: ``Intake.take()``
(``Subscription.handle.take_message``, as rclpy's own wait_for_message).

The subscriptions live on a node of their own that no executor spins (on
the owner's node its executor would take them first). Topic names are
resolved by the owner, so its namespace and remappings hold; the intake node
itself ignores the command line (a ``__node`` remap would give it the
owner's name) and offers no services. Between two looks the messages wait in
each subscription's history, as they would for an executor.

``Intake.take_clock()`` moves the owner's /clock there too (use_sim_time):
its ROS time is then as fresh as the last look, not as the last message its
executor got round to.
"""
from __future__ import annotations

import threading
from collections.abc import Callable

from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.time_source import TimeSource
from rosgraph_msgs.msg import Clock


class Intake:
    def __init__(self, owner: Node, suffix: str = 'intake'):
        self.owner = owner
        self.node = Node(f'{owner.get_name()}_{suffix}', namespace=owner.get_namespace(),
                         context=owner.context, use_global_arguments=False, start_parameter_services=False,
                         enable_rosout=False,
                         parameter_overrides=[Parameter('start_type_description_service', value=False)])
        self._subs: list = []
        self._lock = threading.Lock()

    def subscribe(self, msg_type, topic: str, callback: Callable, qos: int | QoSProfile):
        """Like Node.create_subscription, but ``callback`` runs in take(), in
        the thread that calls it."""
        sub = self.node.create_subscription(msg_type, self.owner.resolve_topic_name(topic), callback, qos)
        self._subs.append(sub)
        return sub

    def take(self) -> int:
        """Hand every message that has arrived to its callback, oldest first
        per topic; returns how many."""
        n = 0
        with self._lock:
            for sub in self._subs:
                with sub.handle:
                    while (taken := sub.handle.take_message(sub.msg_type, sub.raw)) is not None:
                        sub.callback(taken[0])
                        n += 1
        return n

    def take_clock(self) -> None:
        """The owner's ROS time from /clock as taken here, under use_sim_time.

        Its own TimeSource's subscription goes (each /clock message, 400 a
        wall second from the fast sim, cost its executor a callback); a
        TimeSource without a node sets the owner's clock from what take()
        finds, with the same QoS: the latest message only."""
        if not self.owner.get_parameter('use_sim_time').value:
            return
        drop_clock_subscription(self.owner)
        source = TimeSource()
        source.ros_time_is_active = True
        source.attach_clock(self.owner.get_clock())
        self.subscribe(Clock, '/clock', source.clock_callback,
                       QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))

    def destroy(self) -> None:
        self.node.destroy_node()


def drop_clock_subscription(node: Node) -> None:
    """Destroy the /clock subscription of the node's TimeSource, whatever the remapping."""
    for sub in list(node.subscriptions):
        if sub.msg_type is Clock:
            node.destroy_subscription(sub)
