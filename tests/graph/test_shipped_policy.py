"""The policy that ships (dlpg_learner/policies/snapbot_gaits) on command,
through the graph in separate processes: deploy mode, the reward node, the
sim. Checked on the sim's ground truth and physics, not on the reward."""
import math
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import Imu
from snapbot_interfaces.msg import EpisodeResult
from snapbot_interfaces.srv import RunEpisode
from std_msgs.msg import String

from harness.processes import graph_config
from snapbot_ros.tilt import tilt

pytestmark = pytest.mark.integration
POLICY = Path(__file__).resolve().parents[2] / 'ros2_ws/src/dlpg_learner/policies/snapbot_gaits'
GROUND_TRUTH = '/snapbot_sim/ground_truth_pose'


def yaw(msg):
    q = msg.pose.orientation
    return 2 * math.atan2(q.z, q.w)


def test_the_shipped_policy_turns_left_then_walks_forward_upright_on_command(ros, procs):
    procs.launch('snapbot_sim', 'sim_node', params={'camera_rate': 0.0})
    procs.launch('snapbot_episode', 'reward_node', params={'reset': 'sim', 'pose_topic': GROUND_TRUTH})
    procs.launch('dlpg_learner', 'learner_node', name='learner',
                 params={'mode': 'deploy', 'run_dir': str(POLICY)})
    truth = ros.collect(PoseStamped, GROUND_TRUTH, 20000, publishers=1)
    tilts = ros.collect(Imu, '/snapbot_sim/imu', 20000, publishers=1)
    episodes = ros.collect(EpisodeResult, '/dlpg/episode', publishers=1)
    ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)
    pub = ros.publisher(String, '/snapbot/command')
    ros.wait_for_subscribers(pub)
    ros.spin_until(lambda: truth, 30, 'a ground-truth pose')

    marks = []   # (index into truth, index into tilts) when each gait was asked for
    for i, command in enumerate(('turn_left', 'go_straight')):   # a turn in place first: the walk leaves the view
        marks.append(len(truth))
        pub.publish(String(data=command))
        ros.spin_until(lambda: len(episodes) > i, 120, f'the {command} episode')
        ros.spin_until(lambda: len(truth) > marks[-1] + 30, 30, 'poses after it')
    assert [e.context for e in episodes] == ['turn_left', 'go_straight']
    assert all(e.outcome == 'valid' for e in episodes), [e.message for e in episodes]
    assert max(tilt(m) for m in tilts) < math.radians(45), 'the robot tipped'

    # turn left: counter-clockwise on the ground truth, by more than 90 degrees, on the spot
    turn = truth[marks[0]:marks[1]]
    dyaw = np.sum(np.angle(np.exp(1j * np.diff([yaw(m) for m in turn]))))
    assert dyaw > math.radians(90)
    # go straight: forward along the heading it started with (the policy played from where it stood)
    walk = truth[marks[1]:]
    x0, y0, h = walk[0].pose.position.x, walk[0].pose.position.y, yaw(walk[0])
    ahead = max((m.pose.position.x - x0) * math.cos(h) + (m.pose.position.y - y0) * math.sin(h) for m in walk)
    assert ahead > 0.3
    assert episodes[1].d_fwd > 0.3 and abs(episodes[1].heading_change) < math.radians(15)


def test_in_deploy_the_robot_walks_back_before_a_gait_that_would_leave_the_view(ros, procs):
    """go_straight from the middle ends 70 cm on, facing the near edge: a second
    go_straight from there would walk out of view. With walk_back the learner
    first walks the robot back (hand-written cycles, no /dlpg/episode of
    theirs), and the second gait is seen to its end."""
    config = graph_config('sim.yaml')   # sim time: a pose gap is a walk out of view, not a burst of poses
    procs.launch('snapbot_sim', 'sim_node', args=config, params={'start_pose': [0.0, 0.0, 0.0]})
    procs.launch('snapbot_episode', 'reward_node', args=config)
    learner = procs.launch('dlpg_learner', 'learner_node', args=config, name='learner',
                           params={'mode': 'deploy', 'run_dir': str(POLICY), 'walk_back': True})
    episodes = ros.collect(EpisodeResult, '/dlpg/episode', publishers=1)
    ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)
    pub = ros.publisher(String, '/snapbot/command')
    ros.wait_for_subscribers(pub)
    for i in range(2):
        pub.publish(String(data='go_straight'))
        ros.spin_until(lambda: len(episodes) > i, 180, f'go_straight {i + 1}')
    assert [e.outcome for e in episodes] == ['valid', 'valid'], [e.message for e in episodes]
    assert not episodes[0].truncated and episodes[0].d_fwd > 0.3
    log = learner.output(100_000)
    assert log.count('walked back') == 1 and 'ready' in log.split('walked back')[1].splitlines()[0], log
    assert not episodes[1].truncated and episodes[1].d_fwd > 0.3
