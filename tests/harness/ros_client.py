"""A test-side rclpy node that waits on conditions, spun only by the test thread.

No background spin thread: each wait spins the executor until its condition
holds or its timeout passes, and checks on the way that the node processes
under test are still alive (a dead node fails the wait with its log).
"""
from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import rclpy
from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.qos import QoSProfile

from harness.processes import ProcessGroup
from snapbot_ros.ready import Answered, cancel_unknown_goal, get_parameters_of


class WaitTimeout(AssertionError):
    """A condition did not hold in time."""


class RosClient:
    _count = 0

    def __init__(self, context, procs=None, name: str = 'test_client'):
        RosClient._count += 1  # one rosout publisher per node name
        self.node = Node(f'{name}_{RosClient._count}', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self._procs = procs

    def destroy(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()

    # -- waiting ---------------------------------------------------------------
    def spin_until(self, condition: Callable[[], bool], timeout: float, what: str):
        deadline = time.monotonic() + timeout
        while True:
            value = condition()
            if value:
                return value
            if self._procs is not None:
                try:
                    self._procs.check_alive()
                except RuntimeError:
                    # The condition may be that very exit (a node that finishes).
                    value = condition()
                    if value:
                        return value
                    raise
            if time.monotonic() > deadline:
                logs = f'\n{self._procs.log_tails()}' if self._procs is not None else ''
                raise WaitTimeout(f'timed out after {timeout:.1f} s waiting for {what}{logs}')
            self.executor.spin_once(timeout_sec=0.05)

    def spin_for(self, seconds: float) -> None:
        """Process callbacks for a while (to observe that something does NOT happen)."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))

    def wait_future(self, future, timeout: float, what: str):
        self.spin_until(future.done, timeout, what)
        return future.result()

    # -- services and actions --------------------------------------------------
    # A server that our graph lists may not have matched our reply reader yet;
    # its reply would be lost: a server is ready once it has answered us
    # (snapbot_ros.ready). CI lost a goal response half a second after
    # server_is_ready().

    def wait_for_service(self, srv_type, name: str, timeout: float = 30.0):
        """A client whose server's node has answered a get_parameters."""
        deadline = time.monotonic() + timeout
        client = self.node.create_client(srv_type, name)
        self.spin_until(client.service_is_ready, timeout, f'service {name}')
        self.spin_until(Answered(get_parameters_of(self.node, name)), max(0.0, deadline - time.monotonic()),
                        f'an answer from the node of service {name}')
        return client

    def call(self, client, request, timeout: float = 60.0):
        return self.wait_future(client.call_async(request), timeout, f'response of {client.srv_name}')

    def wait_for_action(self, action_type, name: str, timeout: float = 30.0) -> ActionClient:
        """A client whose server has answered a cancel of a goal it never had."""
        deadline = time.monotonic() + timeout
        client = ActionClient(self.node, action_type, name)
        self.spin_until(client.server_is_ready, timeout, f'action server {name}')
        self.spin_until(Answered(cancel_unknown_goal(client, action_type)), max(0.0, deadline - time.monotonic()),
                        f'an answer from action server {name}')
        return client

    #: What rclpy's action server logs when rmw could not send a goal response
    #: (Fast DDS: our reply reader not matched within 100 ms, ros2/rmw_fastrtps#467).
    #: The goal is then dropped unexecuted (rclpy.action.server), so it is safe to send again.
    DROPPED_GOAL_RESPONSE = 'Failed to send goal response'

    def send_goal(self, client: ActionClient, goal, feedback: list | None = None,
                  timeout: float = 30.0):
        """Send a goal; return its handle (accepted or not).

        Sent again, under a new goal ID, if a server of this test's processes
        logs that it could not send the response: CI once waited 30 s for a
        goal response that a driver started seconds before had dropped."""
        cb = (lambda fb: feedback.append(fb.feedback)) if feedback is not None else None
        deadline = time.monotonic() + timeout
        while True:
            dropped = self._dropped_goal_responses()
            future = client.send_goal_async(goal, feedback_callback=cb)
            next_look = [time.monotonic() + 0.5]

            def answered_or_dropped():
                if future.done():
                    return True
                if time.monotonic() < next_look[0]:
                    return False
                next_look[0] = time.monotonic() + 0.5
                return self._dropped_goal_responses() > dropped

            self.spin_until(answered_or_dropped, max(0.0, deadline - time.monotonic()), 'goal response')
            if future.done():
                return future.result()
            self.node.get_logger().warning('the server dropped its goal response: sending the goal again')

    def _dropped_goal_responses(self) -> int:
        return self._procs.count_in_logs(self.DROPPED_GOAL_RESPONSE) if self._procs is not None else 0

    def get_result(self, goal_handle, timeout: float = 60.0):
        """(status, result) of an accepted goal."""
        res = self.wait_future(goal_handle.get_result_async(), timeout, 'action result')
        return res.status, res.result

    def execute(self, client: ActionClient, goal, timeout: float = 60.0, feedback=None):
        """Send a goal and wait for its result: (status, result)."""
        handle = self.send_goal(client, goal, feedback)
        assert handle.accepted, 'goal was not accepted'
        return self.get_result(handle, timeout)

    # -- topics ------------------------------------------------------------------
    def collect(self, msg_type, topic: str, qos: QoSProfile | int = 10, publishers: int = 0,
                timeout: float = 30.0) -> list:
        """Subscribe and return the list that received messages are appended to.

        With ``publishers``, wait until that many publishers are matched: a
        message published before its subscriber is matched is never delivered.
        """
        box: list = []
        sub = self.node.create_subscription(msg_type, topic, box.append, qos)
        if publishers:
            self.spin_until(lambda: sub.get_publisher_count() >= publishers, timeout,
                            f'{publishers} publisher(s) on {topic}')
        return box

    def wait_for_message(self, msg_type, topic: str, timeout: float = 30.0,
                         predicate: Callable | None = None, qos: QoSProfile | int = 10):
        box = self.collect(msg_type, topic, qos)

        def ready():
            return next((m for m in box if predicate is None or predicate(m)), None)
        return self.spin_until(ready, timeout, f'a message on {topic}')

    def publisher(self, msg_type, topic: str, qos: QoSProfile | int = 10):
        return self.node.create_publisher(msg_type, topic, qos)

    def wait_for_subscribers(self, pub, count: int = 1, timeout: float = 30.0):
        self.spin_until(lambda: pub.get_subscription_count() >= count, timeout,
                        f'{count} subscriber(s) on {pub.topic_name}')


def init_context():
    context = rclpy.Context()
    rclpy.init(context=context)
    return context


@contextmanager
def ros_session(log_dir: Path, name: str = 'bench') -> Iterator[tuple[ProcessGroup, RosClient]]:
    """Nodes and a client outside pytest (the benchmarks): a private context, a
    ProcessGroup logging under log_dir, a RosClient on both; all stopped on exit."""
    context = init_context()
    procs = ProcessGroup(Path(log_dir))
    ros = RosClient(context, procs, name=name)
    try:
        yield procs, ros
    finally:
        ros.destroy()
        procs.stop_all()
        context.try_shutdown()


class Params:
    """A node's parameter services, called as `ros2 param set/get` would."""

    def __init__(self, ros, node: str):
        self.ros = ros
        self.set_client = ros.wait_for_service(SetParameters, f'/{node}/set_parameters', timeout=60)
        self.get_client = ros.wait_for_service(GetParameters, f'/{node}/get_parameters', timeout=60)
        self.describe_client = ros.wait_for_service(DescribeParameters, f'/{node}/describe_parameters', timeout=60)

    def set(self, name: str, value):
        req = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
        return self.ros.call(self.set_client, req, timeout=30).results[0]

    def get(self, name: str):
        res = self.ros.call(self.get_client, GetParameters.Request(names=[name]), timeout=30)
        value = parameter_value_to_python(res.values[0])
        return list(value) if isinstance(value, (list, tuple)) or hasattr(value, 'tolist') else value

    def refused(self, name: str, value, reason: str) -> None:
        """Refused with the reason, and the node keeps its old value."""
        before = self.get(name)
        res = self.set(name, value)
        assert not res.successful, f'{name} := {value!r} was accepted'
        assert reason in res.reason, res.reason
        assert self.get(name) == before

    def describe(self, name: str):
        """Its ParameterDescriptor, as `ros2 param describe` shows it."""
        res = self.ros.call(self.describe_client, DescribeParameters.Request(names=[name]), timeout=30)
        return res.descriptors[0]

    def accepted(self, name: str, value) -> None:
        res = self.set(name, value)
        assert res.successful, res.reason
        assert self.get(name) == value
