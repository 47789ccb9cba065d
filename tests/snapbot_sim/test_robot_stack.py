"""The robot's configuration end to end against the sim: driver_node on the
sim's servos as a Dynamixel bus on a pty (the unmodified dynamixel_sdk), the
localizer on the sim's camera, the reward node waiting for the robot in its
workspace (reset: workspace, no tilt source), the sim's operator carrying a
fallen robot back. Each node in its own process over real DDS, on the wall
clock as on the robot."""
import math
import os
import signal
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from snapbot_interfaces.srv import RunEpisode
from std_msgs.msg import Float64, String
from std_srvs.srv import SetBool

from harness.processes import graph_config
from snapbot_description import load_joint_table
from snapbot_ros.stamps import seconds as stamp_s
from snapbot_ros.trajectory_server import trajectory_msg
from snapbot_description.gaits import trot, turn

pytestmark = pytest.mark.integration
TABLE = load_joint_table()
GROUND_TRUTH = '/snapbot_sim/ground_truth_pose'


def robot_stack(procs, tmp_path, **sim):
    """snapbot_bringup's robot_sim.yaml, the bus's link in this test's directory."""
    port, config = str(tmp_path / 'snapbot_bus'), graph_config('robot_sim.yaml')
    sim_node = procs.launch('snapbot_sim', 'sim_node', args=config, params={
        'servo_bus': port, 'camera_rate': 10.0, **sim})
    # The emulated bus answers from a thread of the sim's process, which on a
    # loaded 2-core host (load 12 measured) can wait over 100 ms for a CPU: a
    # generous SDK timeout (2 x 200 + 2 ms) so that only a silent servo fails.
    driver = procs.launch('snapbot_driver', 'driver_node', args=config,
                          params={'port': port, 'latency_timer_ms': 200.0})
    procs.launch('snapbot_localizer', 'localizer_node', args=config)
    procs.launch('snapbot_episode', 'reward_node', args=config)
    return sim_node, driver


def request(context, times, positions, repeats=3):
    return RunEpisode.Request(context=context, trajectory=trajectory_msg(TABLE.names, times, positions),
                              repeats=repeats, reward_profile='curriculum_1')



def floor(msg):
    q = msg.pose.orientation
    return np.array([msg.pose.position.x, msg.pose.position.y, 2 * math.atan2(q.z, q.w)])


def stamp_of(seen, pose):
    """The stamp of the localizer pose an episode result reports."""
    x, y = pose.pose.position.x, pose.pose.position.y
    return next(stamp_s(m.header.stamp) for m in seen if (m.pose.position.x, m.pose.position.y) == (x, y))


def pose_at(poses, t):
    """The ground-truth pose nearest to stamp t."""
    stamps = np.array([stamp_s(m.header.stamp) for m in poses])
    return floor(poses[int(np.argmin(np.abs(stamps - t)))])


def ready(ros):
    """The episode service, once the robot's stack can move the robot: as on the
    robot, the driver opens the bus (retrying until the pty's link exists) and
    reads every servo; then torque on, by its service if the start-up's
    attempt was lost on a loaded host (the operator's way)."""
    client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)
    ros.wait_for_message(JointState, '/joint_states', timeout=60.0)
    torque = ros.wait_for_service(SetBool, '/snapbot_driver/set_torque')
    ros.spin_until(lambda: ros.call(torque, SetBool.Request(data=True)).success, 60.0, 'torque on')
    return client


def test_episodes_through_the_driver_on_the_sims_bus_and_the_localizer(ros, procs, tmp_path):
    sim_node, driver = robot_stack(procs, tmp_path)
    client = ready(ros)
    truth = ros.collect(PoseStamped, GROUND_TRUTH, 5000, publishers=1)
    seen = ros.collect(PoseStamped, '/snapbot/pose', 5000, publishers=1)
    gaits = [('go_straight', trot()), ('turn_left', turn('left')), ('go_straight', trot()),
             ('turn_right', turn('right')), ('go_straight', trot()), ('turn_left', turn('left'))]
    results = []
    for context, (t, q) in gaits:
        for _attempt in range(3):  # as the learner does: an invalid episode is retried
            r = ros.call(client, request(context, t, q), timeout=180)
            if r.result.outcome != 'invalid' or 'no reply' not in r.message:
                break  # a reply lost on the loaded host is the one retried
        assert r.result.outcome in ('valid', 'fall'), (context, r.message)  # run and scored
        results.append(r.result)
    # Real time on a loaded host: a second without a camera frame reads as
    # markers lost while moving (a fall, as on the robot). At least 5 of 6 valid.
    valid = [(c, r) for (c, _), r in zip(gaits, results) if r.outcome == 'valid']
    assert len(valid) >= 5, [r.message for r in results]
    for context, r in valid:
        if context == 'go_straight':
            assert r.d_fwd > 0.05
        else:
            sign = 1 if context == 'turn_left' else -1
            assert sign * r.heading_change > math.radians(20)
        # Scored on the camera, checked on the ground truth at the same instants.
        start, end = (pose_at(truth, stamp_of(seen, p)) for p in (r.start_pose, r.end_pose))
        d = end[:2] - start[:2]
        d_fwd = d[0] * math.cos(start[2]) + d[1] * math.sin(start[2])
        assert r.d_fwd == pytest.approx(d_fwd, abs=0.01), context
        turned = math.remainder(end[2] - start[2], 2 * math.pi)
        assert math.remainder(r.heading_change - turned, 2 * math.pi) == pytest.approx(0.0, abs=math.radians(3)), context
    # Every localizer pose against the ground truth of its instant.
    for m in seen[::5]:
        np.testing.assert_allclose(floor(m)[:2], pose_at(truth, stamp_s(m.header.stamp))[:2], atol=0.01)
    # /diagnostics: every servo's temperature, voltage and load, from the
    # emulated tables the physics' torques warm and drain; a hot servo is an error.
    diag = ros.wait_for_message(DiagnosticArray, '/diagnostics', timeout=30.0, predicate=lambda m: len(m.status) == 8)
    assert all({kv.key for kv in st.values} == {'temperature_c', 'voltage_v', 'load'} for st in diag.status)
    assert all(6.0 < float({kv.key: kv.value for kv in st.values}['voltage_v']) < 8.4 for st in diag.status)
    faults = ros.publisher(String, '/snapbot_sim/servo_fault')
    ros.wait_for_subscribers(faults)
    faults.publish(String(data='temperature 3 64'))
    hot = ros.wait_for_message(DiagnosticArray, '/diagnostics', timeout=30.0,
                               predicate=lambda m: any(st.level == bytes([2]) for st in m.status))
    assert [st.hardware_id for st in hot.status if st.level == bytes([2])] == ['dynamixel 3']
    # A hardware error on request: the driver faults (torque off) and the next
    # episode fails naming the servo, through the unchanged driver.
    faults.publish(String(data='error 3 0x20'))
    t, q = trot()
    r = ros.call(client, request('go_straight', t, q), timeout=180)
    assert not r.success and 'servo 3: hardware error 0x20' in r.message, r.message
    # The third trot ended outside the workspace: the operator carried it back,
    # and the reward node started only from there.
    assert 'carried back' in sim_node.output(100_000)


@pytest.mark.parametrize('stalled', ['driver', 'sim'])
def test_a_driver_or_bus_stopped_for_30_s_mid_episode_and_continued(ros, procs, tmp_path, stalled):
    """A stall (a suspended laptop, a stopped process) within the DDS lease:
    the episode it hit ends with its cause, the next one runs. 'sim' stops
    the servos' bus (and the camera) with it."""
    sim_node, driver = robot_stack(procs, tmp_path)
    client = ready(ros)
    t, q = trot()
    first = client.call_async(request('go_straight', t, q))
    ros.spin_until(lambda: 'executing' in driver.output(100_000) or first.done(), 60.0, 'the trajectory under way')
    victim = driver if stalled == 'driver' else sim_node
    os.kill(victim.pid, signal.SIGSTOP)
    time.sleep(30)
    os.kill(victim.pid, signal.SIGCONT)
    ros.spin_until(first.done, 180.0, 'the stalled episode answered')
    r = first.result()
    # The episode it hit is not scored: what the robot did was not the plan.
    cause = {'driver': 'behind the plan', 'sim': 'no reply (timeout)'}[stalled]
    assert not r.success and r.result.outcome == 'invalid' and cause in r.message, r.message
    again = ros.call(client, request('go_straight', t, q), timeout=180)
    assert again.result.outcome in ('valid', 'fall'), again.message
    assert again.result.d_fwd > 0.05 or again.result.outcome == 'fall'


def test_a_hot_servo_pauses_training_and_it_resumes_once_cooled(ros, procs, tmp_path):
    """The learner on the robot's stack: a servo reported too hot on
    /diagnostics holds the next episode back (said once, in the log and in
    RUN/events.jsonl); once it is cool again the training goes on by itself."""
    import json
    robot_stack(procs, tmp_path)
    ready(ros)
    run = tmp_path / 'run'
    learner = procs.launch('dlpg_learner', 'learner_node', args=graph_config('robot_sim.yaml'), params={
        'run_dir': str(run), 'stage_profiles': ['curriculum_1'], 'stage_episodes': [40]})

    def episodes():
        path = run / 'episodes.jsonl'
        return len(path.read_text().splitlines()) if path.exists() else 0
    ros.spin_until(lambda: episodes() >= 1, 180.0, 'a first episode')
    faults = ros.publisher(String, '/snapbot_sim/servo_fault')
    ros.wait_for_subscribers(faults)
    faults.publish(String(data='temperature 3 64'))
    ros.spin_until(lambda: 'paused before the next episode' in learner.output(100_000), 60.0, 'the pause')
    assert 'servo 3' in learner.output(100_000) and 'cool' in learner.output(100_000)
    held = episodes()
    time.sleep(8.0)   # longer than an episode: none starts while the servo is hot
    assert episodes() <= held + 1          # at most the one that was already playing
    faults.publish(String(data='temperature 3 40'))
    ros.spin_until(lambda: 'resumed after a pause' in learner.output(100_000), 60.0, 'the resume')
    after = episodes()
    ros.spin_until(lambda: episodes() >= after + 1, 180.0, 'an episode after the pause')
    events = [e for e in map(json.loads, (run / 'events.jsonl').read_text().splitlines())
              if e['event'] != 'walk_back']   # the robot may walk back between episodes too
    assert [e['event'] for e in events] == ['pause', 'resume']
    assert any('servo 3' in r and 'hot' in r for r in events[0]['reasons']) and events[1]['paused'] > 5.0


def test_the_robot_walks_itself_back_between_episodes(ros, procs, tmp_path):
    """Started where an episode would leave the view (30 cm from the centre,
    facing the near edge), the robot stands still through a first episode of
    the untrained policy (no exploration), and the learner then walks it
    back, gait cycle by gait cycle on the localizer's poses, before the next:
    RUN/events.jsonl says so, with its steps and robot time, and neither
    /dlpg/reward nor episodes.jsonl counts those cycles."""
    import json
    robot_stack(procs, tmp_path, start_pose=[0.3, 0.05, 0.0])
    ready(ros)
    rewards = ros.collect(Float64, '/dlpg/reward')
    run = tmp_path / 'run'
    learner = procs.launch('dlpg_learner', 'learner_node', args=graph_config('robot_sim.yaml'), params={
        'run_dir': str(run), 'stage_profiles': ['curriculum_1'], 'stage_episodes': [40],
        'stage_noise_std': [0.01], 'stage_prior_prob': [0.0]})

    def lines(name):
        path = run / name
        return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []
    ros.spin_until(lambda: len(lines('episodes.jsonl')) >= 2, 300.0, 'two episodes')
    walks = [e for e in lines('events.jsonl') if e['event'] == 'walk_back']
    assert walks and walks[0]['episodes_done'] == 1 and walks[0]['ready'], walks
    walk = walks[0]
    assert walk['steps'] and set(walk['steps']) <= {'turn_left', 'turn_right', 'go_straight'}
    assert walk['robot_time'] >= 2.0 * len(walk['steps']) - 0.1   # a 2 s cycle each
    assert walk['start'][0] > 0.2 and abs(math.remainder(walk['end'][2] - walk['start'][2], 2 * math.pi)) > 0.35
    ros.spin_until(lambda: len(rewards) >= 2, 10.0, 'the rewards')
    assert len(rewards) == len(lines('episodes.jsonl'))   # a reward an episode, none a walk-back step
    assert 'walked back' in learner.output(100_000)
