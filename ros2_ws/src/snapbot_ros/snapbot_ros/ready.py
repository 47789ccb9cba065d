"""A server is ready for us once it has answered us.

service_is_ready() and server_is_ready() say that this node has matched the
server's endpoints, not that the server has matched our reply reader. Fast
DDS drops a reply whose reader is not matched within 100 ms
(ros2/rmw_fastrtps#467), and rclpy then only warns "failed to send response
(timeout)": right after start-up a sim's reset reply was lost that way (the
episode failed after 5 s), and a goal response lost so leaves the goal
running with no handle on our side. So a server counts as ready once it has
answered a request that changes nothing there, made after our own client:
discovery announces a participant's endpoints in order on a reliable
channel, so by then the server knows our reply readers.
"""
from __future__ import annotations

import time
import uuid
from collections.abc import Callable

from rcl_interfaces.srv import GetParameters
from rclpy.action import ActionClient
from rclpy.action.client import ClientGoalHandle
from rclpy.node import Node
from rclpy.task import Future
from unique_identifier_msgs.msg import UUID

#: s of wall time between probes (a probe's answer can be lost too).
PROBE_EVERY = 1.0


class Answered:
    """Call it to poll: True once one of the probes that `send` makes is
    answered; `send` returns a future, or None while it cannot send yet."""

    def __init__(self, send: Callable[[], Future | None]):
        self._send, self._probes, self._next = send, [], 0.0

    def __call__(self) -> bool:
        if any(f.done() for f in self._probes):
            return True
        if time.monotonic() >= self._next:
            future = self._send()
            if future is not None:
                self._probes.append(future)
                self._next = time.monotonic() + PROBE_EVERY
        return False

    def answer(self):
        """The reply of the first probe answered (None before any is)."""
        return next((f.result() for f in self._probes if f.done()), None)


def cancel_unknown_goal(client: ActionClient, action_type) -> Callable[[], Future]:
    """Probes of an action server (of ``action_type``, the client's): cancel
    requests for goal IDs it never had."""
    never_sent = action_type.Impl.SendGoalService.Response(accepted=False)

    def send() -> Future:
        goal_id = UUID(uuid=list(uuid.uuid4().bytes))
        return ClientGoalHandle(client, goal_id, never_sent).cancel_goal_async()
    return send


def get_parameters_of(node: Node, service: str, names: tuple[str, ...] = ()) -> Callable[[], Future | None]:
    """Probes of a service: get_parameters of the node that offers it (every
    rclpy node does), once the graph names that node; of ``names`` (none: a
    probe that only asks to be answered)."""
    clients: list = []

    def send() -> Future | None:
        if not clients:
            offering = node_offering(node, service)
            if offering is None:
                return None
            clients.append(node.create_client(GetParameters, f'{offering}/get_parameters'))
        return clients[0].call_async(GetParameters.Request(names=list(names)))
    return send


def node_offering(node: Node, service: str) -> str | None:
    """The full name of a node that offers `service` (resolved as `node` would), or None."""
    full = node.resolve_service_name(service)
    for name, namespace in node.get_node_names_and_namespaces():
        if any(s == full for s, _ in node.get_service_names_and_types_by_node(name, namespace)):
            return f'{namespace.rstrip("/")}/{name}'
    return None


def wait_answered(send: Callable[[], Future | None], timeout: float, ok: Callable[[], bool]):
    """From a thread that no executor runs (another completes the futures):
    the first answer once the server answered, None after `timeout` s or once
    not ok()."""
    answered, deadline = Answered(send), time.monotonic() + timeout
    while ok() and time.monotonic() < deadline:
        if answered():
            return answered.answer()
        time.sleep(0.01)
    return None
