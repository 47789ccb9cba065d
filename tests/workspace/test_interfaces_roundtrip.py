"""The project's interfaces across real DDS between separate processes: a
RunEpisode call with a typed response, an ExecuteTrajectory goal with feedback
and result, and a malformed goal refused with the reason sent to the client."""
import sys
from pathlib import Path

import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from snapbot_interfaces.action import ExecuteTrajectory
from snapbot_interfaces.msg import EpisodeResult
from snapbot_interfaces.srv import RunEpisode

from snapbot_description import load_joint_table
from snapbot_ros.trajectory_server import trajectory_msg

pytestmark = pytest.mark.integration
DOUBLES = Path(__file__).resolve().parents[1] / 'doubles'
TABLE = load_joint_table()


def sway(n=21, period=1.0, amplitude=0.3):
    """One cycle of the hips swaying, first point equal to the last."""
    t = np.linspace(0.0, period, n)
    q = np.zeros((n, len(TABLE)))
    q[:, 0::2] = amplitude * np.sin(2 * np.pi * t / period)[:, None]
    return t, q


@pytest.fixture
def episode_server(procs):
    return procs.run([sys.executable, str(DOUBLES / 'run_episode_node.py')], 'run_episode_double')


@pytest.fixture
def trajectory_server(procs):
    return procs.run([sys.executable, str(DOUBLES / 'ideal_trajectory_node.py'),
                      '--ros-args', '-p', 'time_scale:=0.2'], 'ideal_trajectory')


def test_run_episode_returns_a_typed_result_across_processes(ros, episode_server):
    client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode')
    t, q = sway()
    q[:, 0] = 0.1
    req = RunEpisode.Request(context='go_straight', trajectory=trajectory_msg(TABLE.names, t, q),
                             repeats=3, reward_profile='curriculum_1')
    first = ros.call(client, req)
    second = ros.call(client, req)
    assert first.success, first.message
    assert isinstance(first.result, EpisodeResult)
    assert first.result.context == 'go_straight'
    assert first.result.reward_profile == 'curriculum_1'
    assert first.result.d_fwd == pytest.approx(0.1)
    assert first.result.reward == pytest.approx(100.0)
    assert first.result.valid
    assert second.result.episode_id == first.result.episode_id + 1


def test_run_episode_refuses_an_unknown_context_with_a_reason(ros, episode_server):
    client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode')
    t, q = sway()
    resp = ros.call(client, RunEpisode.Request(
        context='moonwalk', trajectory=trajectory_msg(TABLE.names, t, q), repeats=1,
        reward_profile='scratch'))
    assert not resp.success
    assert 'moonwalk' in resp.message


def test_execute_trajectory_goal_feedback_and_result_round_trip(ros, trajectory_server):
    client = ros.wait_for_action(ExecuteTrajectory, '/snapbot/execute_trajectory')
    t, q = sway()
    goal = ExecuteTrajectory.Goal(trajectory=trajectory_msg(TABLE.names, t, q), repeats=2)
    feedback = []
    status, result = ros.execute(client, goal, feedback=feedback)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    assert result.success and result.message == ''
    assert result.points_executed == 21 + 20
    assert result.duration == pytest.approx(2.0)
    assert list(result.joint_names) == list(TABLE.names)
    assert len(result.joint_tracking_errors) == len(TABLE)
    # Feedback and result travel apart (a topic, a service): the last feedback may come second.
    ros.spin_until(lambda: feedback and feedback[-1].progress == pytest.approx(1.0), 5.0, 'the last feedback')
    progress = [f.progress for f in feedback]
    assert progress == sorted(progress)
    assert {f.repeat_index for f in feedback} == {0, 1}


def test_malformed_goal_is_refused_with_the_reason_sent_to_the_client(ros, trajectory_server):
    client = ros.wait_for_action(ExecuteTrajectory, '/snapbot/execute_trajectory')
    t, q = sway()
    msg = trajectory_msg(TABLE.names, t, q)
    msg.points[4].positions = msg.points[4].positions[:6]   # names no longer match the point
    status, result = ros.execute(client, ExecuteTrajectory.Goal(trajectory=msg, repeats=1))
    assert status == GoalStatus.STATUS_ABORTED
    assert not result.success
    assert result.message.startswith('refused:')
    assert 'point 4 has 6 positions for 8 joint names' in result.message
    assert result.points_executed == 0


def test_second_goal_is_refused_while_one_runs_and_cancel_stops_the_first(ros, trajectory_server):
    client = ros.wait_for_action(ExecuteTrajectory, '/snapbot/execute_trajectory')
    t, q = sway()
    goal = ExecuteTrajectory.Goal(trajectory=trajectory_msg(TABLE.names, t, q), repeats=20)
    feedback = []
    first = ros.send_goal(client, goal, feedback)
    assert first.accepted
    ros.spin_until(lambda: feedback, 30.0, 'first feedback')
    status, result = ros.execute(client, goal)
    assert status == GoalStatus.STATUS_ABORTED
    assert 'another trajectory is executing' in result.message
    ros.wait_future(first.cancel_goal_async(), 30.0, 'cancel response')
    status, result = ros.get_result(first)
    assert status == GoalStatus.STATUS_CANCELED
    assert 0 < result.points_executed < 20 * 20


def test_topic_echo_prints_what_a_node_publishes(ros, procs):
    """scripts/topic_echo.sh stands in for `ros2 topic echo` on the wheels."""
    from std_msgs.msg import Float64
    script = Path(__file__).resolve().parents[2] / 'scripts' / 'topic_echo.sh'
    echo = procs.run(['bash', str(script), '/dlpg/reward', '--count', '1'], 'topic_echo',
                     expect_exit=True)
    pub = ros.publisher(Float64, '/dlpg/reward')
    ros.spin_until(lambda: pub.get_subscription_count() >= 1, 60, 'topic_echo to subscribe')
    ros.spin_until(lambda: (pub.publish(Float64(data=123.5)), not echo.alive())[1], 30, 'topic_echo to exit')
    assert echo.proc.returncode == 0
    assert 'data: 123.5' in echo.output()


def test_topic_echo_with_no_publisher_names_the_domain_it_looked_on():
    import os
    import subprocess
    script = Path(__file__).resolve().parents[2] / 'scripts' / 'topic_echo.sh'
    r = subprocess.run(['bash', str(script), '/nobody/publishes/this', '--wait', '1'], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 1
    assert f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}" in r.stderr and 'export ROS_DOMAIN_ID' in r.stderr
