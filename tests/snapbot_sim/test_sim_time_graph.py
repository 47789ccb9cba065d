"""The graph under use_sim_time, each node in its own process: the same
episode scored on the ground truth gives the same result whatever the sim's
real-time factor, a trajectory that tips the robot over is stopped by the
reward node's tilt guard, and with the camera in the loop the localizer
publishes at the camera rate while the robot stands idle, right within 5 mm
and 2 degrees of the ground truth."""
import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import Image
from snapbot_interfaces.srv import RunEpisode
from std_msgs.msg import Header

from snapbot_description import load_joint_table
from snapbot_ros.stamps import seconds as stamp_s
from snapbot_ros.trajectory_server import trajectory_msg
from snapbot_description.gaits import flip, lean, trot

pytestmark = pytest.mark.integration
TABLE = load_joint_table()
SIM_TIME = {'use_sim_time': True}


def floor(msg):
    q = msg.pose.orientation
    return np.array([msg.pose.position.x, msg.pose.position.y, 2 * math.atan2(q.z, q.w)])


def episode(ros, procs, factor, gait=trot):
    sim = procs.launch('snapbot_sim', 'sim_node', name=f'sim_{factor:g}',
                       params={**SIM_TIME, 'real_time_factor': factor, 'camera_rate': 0.0})
    reward = procs.launch('snapbot_episode', 'reward_node', name=f'reward_{factor:g}', params={
        **SIM_TIME, 'reset': 'sim', 'pose_topic': '/snapbot_sim/ground_truth_pose'})
    client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)
    t, q = gait()
    r = ros.call(client, RunEpisode.Request(context='go_straight', trajectory=trajectory_msg(TABLE.names, t, q),
                                            repeats=3, reward_profile='curriculum_1'), timeout=180)
    for p in (reward, sim):
        p.stop()
        procs.procs.remove(p)
    ros.node.destroy_client(client)
    return r


def test_an_episode_scores_the_same_at_any_real_time_factor(ros, procs):
    # Not far faster: a timeout in ROS time (5 s for a reset) is 5 s / factor of wall
    # time, and a loaded host can take that long to answer a service.
    results = [episode(ros, procs, f) for f in (1.0, 8.0)]
    for r in results:
        assert r.success and r.result.valid, r.message
    a, b = (r.result for r in results)
    assert a.d_fwd > 0.05
    assert b.d_fwd == pytest.approx(a.d_fwd, abs=2e-3)
    assert b.heading_change == pytest.approx(a.heading_change, abs=math.radians(0.5))
    assert b.reward == pytest.approx(a.reward, rel=0.02)


def test_a_trajectory_that_tips_the_robot_over_is_stopped_before_it_falls(ros, procs):
    """gaits.flip (seed 2) throws the robot on its back when played to the end
    (test_sim_episodes checks that, in-process); through the graph the reward
    node's guard cancels it past guard_tilt, the sim holds, the robot stays
    on its feet, and the episode is a fall to learn from, said to be caught."""
    r = episode(ros, procs, 8.0, gait=lambda: flip(seed=2))
    assert r.success, r.message
    e = r.result
    assert e.outcome == 'fall' and e.valid and e.message.startswith('caught: tilted'), e.message
    assert math.radians(35) < e.max_tilt < math.radians(60)


def test_localizer_in_sim_time_publishes_idle_poses_at_the_camera_rate(ros, procs):
    # Real time: far faster, the localizer must keep up with 10 x factor frames a
    # second of wall time, and frames it cannot take are dropped (publisher depth 2).
    procs.launch('snapbot_sim', 'sim_node', params={**SIM_TIME, 'real_time_factor': 1.0, 'camera_rate': 10.0})
    procs.launch('snapbot_localizer', 'localizer_node', params=SIM_TIME)
    seen = ros.collect(PoseStamped, '/snapbot/pose', 1000, publishers=1)
    truth = ros.collect(PoseStamped, '/snapbot_sim/ground_truth_pose', 1000, publishers=1)
    ros.spin_until(lambda: len(seen) > 20, 60.0, 'localizer poses of the idle robot')
    stamps = np.array([stamp_s(m.header.stamp) for m in seen])
    # The frames of the idle robot gave poses 0.1 s apart in sim time (2 ms physics
    # steps); on a loaded host the odd frame may still be late and dropped.
    gaps = np.diff(stamps)[-15:]
    assert np.mean(np.abs(gaps - 0.1) < 0.0021) >= 0.8, gaps
    ros.spin_until(lambda: len(truth) > 60, 30.0, 'ground-truth poses')
    truth_t = np.array([stamp_s(m.header.stamp) for m in truth])
    both = [m for m in seen if truth_t[0] <= stamp_s(m.header.stamp) <= truth_t[-1]]
    assert len(both) > 10
    for m in both:
        i = int(np.argmin(np.abs(truth_t - stamp_s(m.header.stamp))))
        assert abs(truth_t[i] - stamp_s(m.header.stamp)) < 0.0025  # the same physics step
        gt, got = floor(truth[i]), floor(m)
        assert np.hypot(*(got[:2] - gt[:2])) < 0.005
        assert abs(math.remainder(got[2] - gt[2], 2 * math.pi)) < math.radians(2)


def test_camera_frames_in_sim_time_wait_for_the_localizer_to_answer(ros, procs):
    # The test plays the localizer: it answers each frame on the ack topic, or not.
    procs.launch('snapbot_sim', 'sim_node', params={
        **SIM_TIME, 'real_time_factor': 0.0, 'camera_rate': 10.0,
        'camera_ack_topic': '/test_camera_acks', 'camera_ahead': 1})
    acks = ros.publisher(Header, '/test_camera_acks')
    answering = [False]
    frames = []

    def on_frame(msg):
        frames.append(stamp_s(msg.header.stamp))
        if answering[0]:
            acks.publish(Header(stamp=msg.header.stamp))

    ros.node.create_subscription(Image, '/camera/image_raw', on_frame, 10)
    ros.spin_until(lambda: acks.get_subscription_count() >= 1 and frames, 60.0, 'the sim subscribed, a frame')
    # Unanswered, one frame in flight: the next waits GATE_TIMEOUT (0.5 s) of wall time.
    n0 = len(frames)
    ros.spin_for(2.0)
    silent = len(frames) - n0
    # Answered, frames come at the idle world's pace (real time: 10 a second).
    answering[0] = True
    acks.publish(Header(stamp=Time(sec=10**6)))   # whatever is in flight
    n1 = len(frames)
    ros.spin_for(2.0)
    answered = len(frames) - n1
    assert silent <= 6, f'{silent} frames in 2 s without an answer'
    assert answered >= 12, f'only {answered} frames in 2 s, each answered'
    assert np.all(np.diff(frames) > 0)   # in order, none twice


def test_a_gait_from_where_a_leaning_robot_stands_straightens_it_first(ros, procs):
    """A walk-back step or a deploy gait (skip_reset) from a robot that the last
    gait's end posture leaves leaning past start_tilt (here 20 deg on its legs):
    the reward node moves its legs home first and the gait plays. Refused for
    the lean, walk-backs stopped and the operator was called for robots a
    learned turn had left leaning 16-22 degrees."""
    procs.launch('snapbot_sim', 'sim_node', params={**SIM_TIME, 'real_time_factor': 8.0, 'camera_rate': 0.0})
    reward = procs.launch('snapbot_episode', 'reward_node', params={
        **SIM_TIME, 'reset': 'sim', 'pose_topic': '/snapbot_sim/ground_truth_pose'})
    client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)

    def play(gait, repeats, skip_reset):
        t, q = gait()
        return ros.call(client, RunEpisode.Request(context='go_straight', trajectory=trajectory_msg(TABLE.names, t, q),
                                                   repeats=repeats, reward_profile='curriculum_1',
                                                   skip_reset=skip_reset), timeout=180)
    leaning = play(lean, 1, False)
    assert leaning.success and leaning.result.outcome == 'valid', leaning.message
    assert math.radians(16) < leaning.result.max_tilt < math.radians(30)
    step = play(trot, 1, True)
    assert step.success and step.result.outcome == 'valid', step.message
    assert 'legs home' in reward.output(20_000)
