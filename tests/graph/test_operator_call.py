"""The operator is called, told what to do, and the episode goes on: the
reward node with the robot's reset (reset: workspace) on the sim in sim
time, nobody carrying the robot back. A robot left outside the workspace is
announced once on /snapbot/operator (latched: a late subscriber sees the
call), with what to do; the operator's word on /snapbot/operator_done ends
the wait, and so does the camera seeing the robot back in place."""
import math

import pytest
from snapbot_interfaces.msg import OperatorCall
from snapbot_interfaces.srv import ResetSim, RunEpisode
from std_srvs.srv import Trigger

from harness.processes import graph_config
from snapbot_description import load_joint_table
from snapbot_description.gaits import trot
from snapbot_ros.operator import OPERATOR_QOS
from snapbot_ros.trajectory_server import trajectory_msg

pytestmark = pytest.mark.integration
TABLE = load_joint_table()


def test_a_robot_out_of_place_calls_the_operator_once_and_the_answer_lets_it_go_on(ros, procs):
    config = graph_config('sim.yaml')
    procs.launch('snapbot_sim', 'sim_node', args=config, params={
        'start_pose': [0.55, 0.0, math.pi], 'real_time_factor': 20.0})   # in view, outside the workspace
    procs.launch('snapbot_episode', 'reward_node', args=config, params={'reset': 'workspace'})
    client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)
    calls = ros.collect(OperatorCall, '/snapbot/operator', OPERATOR_QOS)
    t, q = trot(table=TABLE)
    request = RunEpisode.Request(context='go_straight', trajectory=trajectory_msg(TABLE.names, t, q), repeats=1,
                                 reward_profile='curriculum_1')
    pending = client.call_async(request)
    ros.spin_until(lambda: calls, 60.0, 'the operator call')
    call = calls[0]
    assert call.needed and call.reason == 'outside_workspace' and call.source == 'reward'
    assert 'inside the workspace' in call.what_to_do
    late = ros.collect(OperatorCall, '/snapbot/operator', OPERATOR_QOS)    # latched: the call is there for it
    ros.spin_until(lambda: late, 10.0, 'the latched call')
    assert late[0].needed and late[0].reason == 'outside_workspace'
    assert not pending.done()                                          # the episode waits for the robot
    done = ros.wait_for_service(Trigger, '/snapbot/operator_done')
    answer = ros.call(done, Trigger.Request())
    assert answer.success, answer.message
    result = ros.wait_future(pending, 120.0, 'the episode after the answer')
    assert result.success, result.message
    over = [c for c in calls if not c.needed]
    assert len(over) == 1 and over[0].how == 'confirmed' and over[0].waited > 0
    assert len([c for c in calls if c.needed]) == 1                    # said once
    assert not ros.call(done, Trigger.Request()).success               # nothing left to confirm

    # The trot walked it on towards the edge; the sim's reset stands for the
    # person carrying it back: the camera sees it back, and the call is over.
    pending = client.call_async(request)
    ros.spin_until(lambda: len([c for c in calls if c.needed]) == 2, 60.0, 'a second call')
    reset = ros.wait_for_service(ResetSim, '/snapbot_sim/reset')
    assert ros.call(reset, ResetSim.Request()).success
    assert ros.wait_future(pending, 120.0, 'the episode after the carry-back').success
    assert calls[-1].how == 'seen back in place' and not calls[-1].needed


def test_the_learner_waits_for_the_operator_past_its_episode_timeout(ros, procs, tmp_path):
    """A person on their way is no failed episode: with the call open for longer
    than the learner's episode_timeout (and the reward node's reset_timeout),
    the first episode is played once the operator confirms, and is valid;
    no episode is logged as unanswered meanwhile."""
    import time

    from dlpg_learner.run import read_episodes
    config = graph_config('sim.yaml')
    procs.launch('snapbot_sim', 'sim_node', args=config, params={
        'start_pose': [0.55, 0.0, math.pi], 'real_time_factor': 20.0})   # in view, outside the workspace
    procs.launch('snapbot_episode', 'reward_node', args=config, params={'reset': 'workspace', 'reset_timeout': 2.0})
    calls = ros.collect(OperatorCall, '/snapbot/operator', OPERATOR_QOS)
    run = tmp_path / 'run'
    learner = procs.launch('dlpg_learner', 'learner_node', args=config, params={
        'run_dir': str(run), 'stage_profiles': ['curriculum_1'], 'stage_episodes': [3], 'episode_timeout': 4.0})
    ros.spin_until(lambda: calls, 60.0, 'the operator call')
    called = time.monotonic()
    ros.spin_for(8.0)                                      # twice the learner's episode_timeout
    assert not read_episodes(run)
    done = ros.wait_for_service(Trigger, '/snapbot/operator_done')
    assert ros.call(done, Trigger.Request()).success
    ros.spin_until(lambda: read_episodes(run), 60.0, 'the first episode')
    first = read_episodes(run)[0]
    assert first['valid'], first
    assert time.monotonic() - called > 8.0
    assert 'no answer' not in learner.output(100_000)
