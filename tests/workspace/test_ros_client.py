"""The test client's own guards against lost service replies (ros2/rmw_fastrtps#467)."""
import signal
import sys
from contextlib import contextmanager
from pathlib import Path

import pytest
from snapbot_interfaces.action import ExecuteTrajectory
from std_srvs.srv import Trigger

from harness.ros_client import WaitTimeout

SRC = Path(__file__).resolve().parents[2] / 'ros2_ws' / 'src' / 'snapbot_ros'

# An action server whose first goal meets what Fast DDS does to a reply whose
# reader has not matched yet (ros2/rmw_fastrtps#467): rclpy's server logs the
# failed send and drops the goal unexecuted. That race cannot be made to
# happen on demand, so the first request takes rclpy's own failure branch.
SERVER = f'''
import sys
sys.path.insert(0, {str(SRC)!r})
from rclpy.action import ActionServer
from rclpy.node import Node
from snapbot_interfaces.action import ExecuteTrajectory
from snapbot_ros.node_main import run_node


class DropsFirstResponse(ActionServer):
    dropped = 0

    async def _execute_goal_request(self, request_header_and_message):
        if self.dropped == 0:
            self.dropped += 1
            self._logger.warn('Failed to send goal response (the client may have gone away)')
            return
        await super()._execute_goal_request(request_header_and_message)


class Server(Node):
    def __init__(self):
        super().__init__('drops_first')
        self.executed = 0
        self.server = DropsFirstResponse(self, ExecuteTrajectory, 'drops_first', self.execute)

    def execute(self, goal_handle):
        self.executed += 1
        self.get_logger().info(f'executed goal {{self.executed}}')
        goal_handle.succeed()
        return ExecuteTrajectory.Result(success=True, message=f'goal {{self.executed}}')


run_node(Server)
'''


def test_a_goal_whose_response_was_dropped_is_sent_again_and_runs_once(procs, ros):
    server = procs.run([sys.executable, '-c', SERVER], 'drops_first')
    client = ros.wait_for_action(ExecuteTrajectory, 'drops_first')
    status, result = ros.execute(client, ExecuteTrajectory.Goal(repeats=1), timeout=30.0)
    assert result.success and result.message == 'goal 1', result.message
    log = server.output()
    assert log.count('Failed to send goal response') == 1 and log.count('executed goal') == 1, log
    # A second goal goes through at once: nothing is dropped or sent twice any more.
    status, result = ros.execute(client, ExecuteTrajectory.Goal(repeats=1), timeout=30.0)
    assert result.message == 'goal 2', result.message
    assert server.output().count('Failed to send goal response') == 1


TRIGGER_SERVER = f'''
import sys
sys.path.insert(0, {str(SRC)!r})
from rclpy.node import Node
from std_srvs.srv import Trigger
from snapbot_ros.node_main import run_node


class Server(Node):
    def __init__(self):
        super().__init__('counts_calls', namespace='/probe')
        self.calls = 0
        self.create_service(Trigger, 'count', self.count)

    def count(self, _request, response):
        self.calls += 1
        response.success, response.message = True, f'call {{self.calls}}'
        return response


run_node(Server)
'''


@contextmanager
def stopped(server):
    server.signal(signal.SIGSTOP)
    try:
        yield
    finally:
        server.signal(signal.SIGCONT)


# Our graph can list a server that cannot answer us yet: there, one that has
# not matched our reply reader; here, one that is stopped.

def test_an_action_server_counts_as_ready_only_once_it_has_answered(procs, ros):
    server = procs.run([sys.executable, '-c', SERVER], 'drops_first')
    ros.wait_for_action(ExecuteTrajectory, 'drops_first')
    with stopped(server), pytest.raises(WaitTimeout, match='an answer from action server drops_first'):
        ros.wait_for_action(ExecuteTrajectory, 'drops_first', timeout=3.0)
    client = ros.wait_for_action(ExecuteTrajectory, 'drops_first', timeout=10.0)
    # The probes were cancels of goals the server never had: the first goal
    # to run is ours.
    assert 'executed goal' not in server.output()
    status, result = ros.execute(client, ExecuteTrajectory.Goal(repeats=1), timeout=30.0)
    assert result.message == 'goal 1', result.message


def test_a_service_counts_as_ready_only_once_its_node_has_answered(procs, ros):
    server = procs.run([sys.executable, '-c', TRIGGER_SERVER], 'counts_calls')
    ros.wait_for_service(Trigger, '/probe/count')
    with stopped(server), pytest.raises(WaitTimeout, match='the node of service /probe/count'):
        ros.wait_for_service(Trigger, '/probe/count', timeout=3.0)
    client = ros.wait_for_service(Trigger, '/probe/count', timeout=10.0)
    # The probes asked the node for parameters: the first call is ours.
    assert ros.call(client, Trigger.Request(), timeout=10.0).message == 'call 1'
