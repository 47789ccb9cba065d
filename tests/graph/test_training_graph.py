"""The whole node graph in separate processes over real DDS: the reward node
scores episodes on the sim, the learner trains through it, survives a killed
reward node, resumes from disk after being killed, and plays the policy on
/snapbot/command."""
import json
import math
import signal
from pathlib import Path

import numpy as np
import pytest
import torch
from geometry_msgs.msg import PoseStamped
from snapbot_interfaces.action import ExecuteTrajectory
from snapbot_interfaces.msg import EpisodeResult, OperatorCall
from snapbot_interfaces.srv import RunEpisode
from std_msgs.msg import Float64, String

from dlpg.trainer import load_config
from dlpg_learner.run import Stage, TrainingRun, read_episodes
from dlpg_learner.settings import LearnerSettings
from harness.ros_client import Params
from snapbot_description import load_joint_table
from snapbot_episode.rewards import load_contexts
from snapbot_ros.operator import OPERATOR_QOS
from snapbot_ros.trajectory_server import trajectory_msg
from snapbot_description.gaits import lean, trot, turn

pytestmark = pytest.mark.integration
TABLE = load_joint_table()
#: What the learner plays by default (learner_node.yaml): rate Hz, repeats.
PLAYED = (LearnerSettings.from_values().rate, LearnerSettings.from_values().repeats)
GROUND_TRUTH = '/snapbot_sim/ground_truth_pose'
SCRIPTS = Path(__file__).resolve().parents[2] / 'scripts'



def reward_node(procs, **kw):
    return procs.launch('snapbot_episode', 'reward_node', **kw)


def start_episode_side(procs, camera=False):
    """sim + reward node; with camera, the localizer scores from rendered images."""
    if camera:
        procs.launch('snapbot_sim', 'sim_node', params={'real_time_factor': 1.0, 'camera_rate': 10.0})
        procs.launch('snapbot_localizer', 'localizer_node')
        return reward_node(procs, params={'reset': 'sim'})
    procs.launch('snapbot_sim', 'sim_node', params={'camera_rate': 0.0})
    return reward_node(procs, params={'reset': 'sim', 'pose_topic': GROUND_TRUTH})


def small_dlpg(tmp_path, per_update=3):
    path = tmp_path / 'dlpg.yaml'
    path.write_text(f'dlpg:\n  hidden: [32, 32]\n  latent_dim: 4\n  rollouts_per_update: {per_update}\n'
                    f'  n_iters: 5\n  batch_size: 8\n')
    return str(path)


def learner(procs, run_dir, config, stages, episodes, **params):
    return procs.launch('dlpg_learner', 'learner_node', name='learner', params={
        'run_dir': str(run_dir), 'dlpg_config': config, 'stage_profiles': stages,
        'stage_episodes': episodes, **params})


def request(context, times, positions, profile='curriculum_1', repeats=3):
    return RunEpisode.Request(context=context, trajectory=trajectory_msg(TABLE.names, times, positions),
                              repeats=repeats, reward_profile=profile)


def yaw(msg):
    q = msg.pose.orientation
    return 2 * math.atan2(q.z, q.w)


def test_reward_node_scores_a_trot_and_a_turn_and_publishes_them(ros, procs):
    start_episode_side(procs)
    client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)
    rewards = ros.collect(Float64, '/dlpg/reward', publishers=1)
    episodes = ros.collect(EpisodeResult, '/dlpg/episode', publishers=1)
    fwd = ros.call(client, request('go_straight', *trot()), timeout=120)
    left = ros.call(client, request('turn_left', *turn('left')), timeout=120)
    assert fwd.success and left.success, (fwd.message, left.message)
    assert fwd.result.d_fwd > 0.05            # the hand-written trot walks forward
    assert fwd.result.r_fwd == pytest.approx(10 * 1000 * fwd.result.d_fwd)
    assert left.result.heading_change > math.radians(20)
    for r in (fwd.result, left.result):
        assert r.reward == pytest.approx(r.r_fwd + r.r_rot + r.r_mov + r.r_track)
        assert r.valid and r.reward_profile == 'curriculum_1'
    ros.spin_until(lambda: len(rewards) >= 2 and len(episodes) >= 2, 10, 'reward topics')
    assert [m.data for m in rewards] == pytest.approx([fwd.result.reward, left.result.reward])
    assert episodes[1].context == 'turn_left'


@pytest.mark.parametrize('change, reason', [
    (dict(context='moonwalk'), "unknown context 'moonwalk'"),
    (dict(profile='curriculum_3'), "unknown reward profile 'curriculum_3'"),
    (dict(nan=True), 'position is nan'),
    (dict(repeats=0), 'repeats'),
])
def test_reward_node_refuses_bad_requests_and_the_robot_does_not_move(ros, procs, change, reason):
    start_episode_side(procs)
    client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)
    t, q = trot()
    if change.get('nan'):
        q[5, 2] = np.nan
    req = request(change.get('context', 'go_straight'), t, q, change.get('profile', 'scratch'),
                  change.get('repeats', 3))
    episodes = ros.collect(EpisodeResult, '/dlpg/episode', publishers=1)
    before = ros.wait_for_message(PoseStamped, GROUND_TRUTH)
    resp = ros.call(client, req, timeout=60)
    assert not resp.success and reason in resp.message
    assert not resp.result.valid
    ros.spin_until(lambda: episodes, 10, 'the refused episode on /dlpg/episode')
    assert episodes[0].outcome == 'invalid' and reason in episodes[0].message
    after = ros.wait_for_message(PoseStamped, GROUND_TRUTH,
                                 predicate=lambda m: m.header.stamp.sec > before.header.stamp.sec)
    assert after.pose.position.x == pytest.approx(before.pose.position.x, abs=1e-6)
    assert yaw(after) == pytest.approx(yaw(before), abs=1e-6)


def test_reward_node_with_the_camera_and_localizer_in_the_loop(ros, procs):
    start_episode_side(procs, camera=True)
    client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)
    truth = ros.collect(PoseStamped, GROUND_TRUTH, publishers=1)
    resp = ros.call(client, request('go_straight', *trot(), repeats=1), timeout=120)
    n = len(truth)
    ros.spin_until(lambda: len(truth) >= n + 3, 10, 'ground truth from after the episode')
    assert resp.success, resp.message
    # The localizer's start and end poses agree with the sim's ground truth.
    end_truth = truth[-1].pose.position
    assert resp.result.end_pose.pose.position.x == pytest.approx(end_truth.x, abs=0.01)
    assert resp.result.end_pose.pose.position.y == pytest.approx(end_truth.y, abs=0.01)
    assert resp.result.d_fwd > 0.02


def test_learner_trains_through_the_graph_with_the_curriculum(ros, procs, tmp_path):
    start_episode_side(procs)
    rewards = ros.collect(Float64, '/dlpg/reward', publishers=1)
    run = tmp_path / 'run'
    node = learner(procs, run, small_dlpg(tmp_path), ['curriculum_1', 'curriculum_2'], [4, 2])
    ros.spin_until(lambda: not node.alive(), 300, 'the learner to finish its run')
    assert node.proc.returncode == 0, node.output()
    log = read_episodes(run)
    assert [e['profile'] for e in log if e['valid']] == ['curriculum_1'] * 4 + ['curriculum_2'] * 2
    assert (run / 'checkpoint.pt').exists()
    updates = [json.loads(line) for line in (run / 'updates.jsonl').read_text().splitlines()]
    assert [u['step'] for u in updates] == [1, 2]
    ros.spin_until(lambda: len(rewards) >= len(log), 10, 'one /dlpg/reward per episode')
    assert sorted(m.data for m in rewards) == pytest.approx(sorted(e['reward'] for e in log))


def test_learner_keeps_its_run_through_a_killed_reward_node_and_resumes_after_being_killed(ros, procs, tmp_path):
    start_episode_side(procs)
    run = tmp_path / 'run'
    config = small_dlpg(tmp_path, per_update=4)
    args = (run, config, ['curriculum_1'], [40])
    first = learner(procs, *args, episode_timeout=4.0)
    ros.spin_until(lambda: len(read_episodes(run)) >= 3, 120, 'three episodes')

    stop(procs, 'reward_node', signal.SIGKILL)        # the reward node dies mid-run
    ros.spin_until(lambda: sum(not e['valid'] for e in read_episodes(run)) >= 2, 60, 'failed episodes')
    assert first.alive()                              # the learner waits it out, recording each
    stop(procs, 'learner', signal.SIGKILL)            # then the learner dies
    # Its successors start on a fresh graph, as the supervisor's stop and
    # --resume would: a node started among the peers of a SIGKILLed one can
    # lose its shared-memory port to the dead one's (docs/graph.md, faults).
    stop(procs, 'sim_node', signal.SIGINT)
    lines_before = (run / 'episodes.jsonl').read_text().splitlines()
    done_before = max(e['episodes_done'] for e in read_episodes(run))
    start_episode_side(procs)
    second = learner(procs, *args, resume=True)
    ros.spin_until(lambda: 'resumed at' in second.output(), 60, 'the learner to resume')
    resumed_at = int(second.output().split('resumed at ')[1].split()[0])
    # The log line is written just before the checkpoint: at most one behind,
    # and the resume cuts the log back to the checkpoint.
    assert done_before - 1 <= resumed_at <= done_before
    ros.spin_until(lambda: max(e['episodes_done'] for e in read_episodes(run)) >= done_before + 3, 120,
                   'episodes after the resume')
    # Nothing written before the kill is lost: each line is still in the log or,
    # past what the checkpoint covered, in episodes.jsonl.dropped.
    dropped = run / 'episodes.jsonl.dropped'
    cut = dropped.read_text().splitlines() if dropped.exists() else []
    assert len(cut) <= 1
    kept = (run / 'episodes.jsonl').read_text().splitlines()
    assert kept[:len(lines_before) - len(cut)] + cut == lines_before
    assert sum(not json.loads(line)['valid'] for line in lines_before) >= 2   # failed episodes recorded
    log = read_episodes(run)
    assert all(e['message'] for e in log if not e['valid'])
    done = [e['episodes_done'] for e in log if e['valid']]
    assert done == list(range(1, len(done) + 1))               # none counted twice, none lost


def stop(procs, name, sig):
    """End one process of the test's graph with `sig` and forget it."""
    p = next(p for p in procs.procs if p.name == name)
    p.signal(sig)
    p.proc.wait(15)
    procs.procs.remove(p)


def test_a_second_learner_on_a_run_in_use_is_refused_and_the_first_run_loses_nothing(ros, procs, tmp_path):
    start_episode_side(procs)
    run = tmp_path / 'run'
    config = small_dlpg(tmp_path, per_update=4)
    first = learner(procs, run, config, ['curriculum_1'], [500])   # far more than the test runs
    ros.spin_until(lambda: len(read_episodes(run)) >= 2, 120, 'the first learner under way')
    for resume in (True, False):
        second = procs.launch('dlpg_learner', 'learner_node', name='second', params={
            'run_dir': str(run), 'dlpg_config': config, 'stage_profiles': ['curriculum_1'],
            'stage_episodes': [500], 'resume': resume})
        assert second.proc.wait(60) == 2, second.output()
        assert f'in use by another learner (pid {first.pid})' in second.output()
        procs.procs.remove(second)
    assert first.alive()
    n = len(read_episodes(run))
    ros.spin_until(lambda: len(read_episodes(run)) >= n + 2, 120, 'the first learner to go on')
    first.signal(signal.SIGINT)
    assert first.proc.wait(30) == 0, first.output()
    procs.procs.remove(first)
    # Every episode of the first run is in the log once, and log and checkpoint agree.
    stages = [Stage(*st) for st in torch.load(run / 'checkpoint.pt', weights_only=True)['run']['stages']]
    assert [(st.profile, st.episodes) for st in stages] == [('curriculum_1', 500)]
    reopened = TrainingRun(run, load_config(config), stages, load_contexts(), TABLE, *PLAYED, resume=True)
    assert reopened.dropped_lines == 0
    log = read_episodes(run)
    assert [e['episodes_done'] for e in log if e['valid']] == list(range(1, reopened.episodes_done + 1))
    assert len({e['proposal'] for e in log}) == len(log) >= n + 2
    reopened.close()


def test_deploy_mode_plays_the_policy_for_a_command(ros, procs, tmp_path):
    run = tmp_path / 'run'
    untrained = learner(procs, run, small_dlpg(tmp_path), ['curriculum_2'], [10], mode='deploy')
    assert untrained.proc.wait(60) == 2          # no checkpoint: nothing to deploy
    assert 'no checkpoint' in untrained.output()
    procs.procs.remove(untrained)
    TrainingRun(run, load_config(small_dlpg(tmp_path)), [Stage('curriculum_2', 10)], load_contexts(),
                TABLE, *PLAYED).close()   # an untrained run: its creation checkpoint
    start_episode_side(procs)
    episodes = ros.collect(EpisodeResult, '/dlpg/episode', publishers=1)
    deploy = learner(procs, run, small_dlpg(tmp_path), ['curriculum_2'], [10], mode='deploy')
    ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)
    pub = ros.publisher(String, '/snapbot/command')
    ros.wait_for_subscribers(pub)
    pub.publish(String(data='moonwalk'))      # refused: nothing runs
    send = procs.run(['bash', str(SCRIPTS / 'send_command.sh'), 'turn_left'], 'send_command',
                     expect_exit=True)
    ros.spin_until(lambda: episodes, 120, 'an episode for the command')
    assert send.proc.wait(30) == 0
    # moonwalk came first: once the learner has refused it, every episode there will be is in.
    ros.spin_until(lambda: 'moonwalk' in deploy.output(), 10, 'the learner to refuse moonwalk')
    assert [e.context for e in episodes] == ['turn_left']
    assert episodes[0].reward_profile == 'curriculum_2'


@pytest.mark.parametrize('on_busy, played, note', [
    ('queue', ['turn_left', 'go_straight'], "busy: 'turn_right' dropped"),
    ('replace', ['turn_left', 'turn_right'], "'go_straight' replaced by 'turn_right'"),
])
def test_deploy_plays_where_the_robot_stands_and_queues_or_replaces_a_command_mid_gait(
        ros, procs, tmp_path, on_busy, played, note):
    run = tmp_path / 'run'
    TrainingRun(run, load_config(small_dlpg(tmp_path)), [Stage('curriculum_2', 10)], load_contexts(),
                TABLE, *PLAYED).close()
    start_episode_side(procs)
    episodes = ros.collect(EpisodeResult, '/dlpg/episode', publishers=1)
    # Walk the robot off the origin first: a reset before a gait would put it back.
    action = ros.wait_for_action(ExecuteTrajectory, '/snapbot/execute_trajectory')
    _, walked = ros.execute(action, ExecuteTrajectory.Goal(trajectory=trajectory_msg(TABLE.names, *trot()),
                                                           repeats=3))
    assert walked.success, walked.message
    truth = ros.collect(PoseStamped, GROUND_TRUTH, publishers=1)
    ros.spin_until(lambda: truth, 10, 'the pose after the walk')
    here = truth[-1].pose.position
    assert here.x > 0.03

    # Long gaits (20 cycles), so that two commands arrive while the first plays.
    deploy = learner(procs, run, small_dlpg(tmp_path), ['curriculum_2'], [10], mode='deploy',
                     on_busy=on_busy, repeats=20)
    pub = ros.publisher(String, '/snapbot/command')
    ros.wait_for_subscribers(pub)
    pub.publish(String(data='turn_left'))
    ros.spin_until(lambda: "playing 'turn_left'" in deploy.output(), 60, 'the first gait under way')
    pub.publish(String(data='go_straight'))
    pub.publish(String(data='turn_right'))
    ros.spin_until(lambda: len(episodes) >= 2, 120, 'two gaits played')
    # The learner logs an answer after the reward node has published its episode.
    ros.spin_until(lambda: 'turn_left: reward' in deploy.output(), 30, 'the first gait logged')
    out = deploy.output()
    assert out.index(note) < out.index('turn_left: reward')     # decided while the first played
    ros.spin_until(lambda: f'{played[1]}: reward' in deploy.output(), 30, 'the second gait logged')
    assert deploy.output().count('playing') == 2 and [e.context for e in episodes] == played
    # No reset: each gait starts where the robot stood.
    first, second = (e.start_pose.pose.position for e in episodes)
    assert (first.x, first.y) == pytest.approx((here.x, here.y), abs=0.02)
    end = episodes[0].end_pose.pose.position
    assert (second.x, second.y) == pytest.approx((end.x, end.y), abs=0.02)


def test_deploy_refuses_an_unknown_on_busy(procs, tmp_path):
    run = tmp_path / 'run'
    TrainingRun(run, load_config(small_dlpg(tmp_path)), [Stage('curriculum_2', 10)], load_contexts(),
                TABLE, *PLAYED).close()
    node = learner(procs, run, small_dlpg(tmp_path), ['curriculum_2'], [10], mode='deploy', on_busy='stack')
    assert node.proc.wait(60) == 2
    node.expected_codes.add(2)
    assert "on_busy must be 'queue' or 'replace', got 'stack'" in node.output()


@pytest.mark.parametrize('workspace, runs', [([-0.4, 0.4, -0.3, 0.3], True), ([1.0, 2.0, 1.0, 2.0], False)])
def test_robot_reset_waits_for_the_robot_inside_the_workspace(ros, procs, workspace, runs):
    """The robot's reset hook (no sim service): an episode starts only once the
    robot is seen at rest inside the camera's workspace; outside it the
    operator is called and waited for, past reset_timeout."""
    procs.launch('snapbot_sim', 'sim_node', params={'camera_rate': 0.0})
    reward_node(procs, params={
        'reset': 'workspace', 'workspace': workspace, 'reset_timeout': 4.0, 'pose_topic': GROUND_TRUTH})
    client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)
    calls = ros.collect(OperatorCall, '/snapbot/operator', OPERATOR_QOS)
    pending = client.call_async(request('go_straight', *trot(), repeats=1))
    if runs:
        resp = ros.wait_future(pending, 60.0, 'the episode')
        assert resp.success, resp.message
        assert not calls
        return
    ros.spin_until(lambda: calls, 30.0, 'the operator call')
    assert calls[0].needed and calls[0].reason == 'outside_workspace'
    ros.spin_for(3 * 4.0)   # three reset_timeouts (the sim runs at real time here)
    assert not pending.done()


def test_robot_reset_moves_the_legs_home_of_a_robot_that_leans_in_the_wait(ros, procs):
    """A robot that comes to lean while the reset waits for it has its legs
    moved home then: held as it is, it leans wherever it is put back (a sim
    operator carried one back every second, for ever). Here the lean is under
    start_tilt when the wait begins, outside the workspace; the operator then
    lowers the limit and widens the workspace."""
    procs.launch('snapbot_sim', 'sim_node', params={'camera_rate': 0.0})
    reward = reward_node(procs, params={'reset': 'workspace', 'start_tilt': 0.6, 'pose_topic': GROUND_TRUTH})
    client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)
    calls = ros.collect(OperatorCall, '/snapbot/operator', OPERATOR_QOS)
    leaning = client.call_async(RunEpisode.Request(
        context='go_straight', repeats=1, reward_profile='curriculum_1', skip_reset=True,
        trajectory=trajectory_msg(TABLE.names, *lean())))
    leaning = ros.wait_future(leaning, 120.0, 'the leaning gait')
    assert leaning.success and math.radians(16) < leaning.result.max_tilt < math.radians(30), leaning.message
    params = Params(ros, 'reward')
    assert params.set('workspace', [1.0, 2.0, 1.0, 2.0]).successful
    pending = client.call_async(request('go_straight', *trot(), repeats=1))
    ros.spin_until(lambda: calls, 30.0, 'the operator call')
    assert calls[0].reason == 'outside_workspace' and 'legs home' not in reward.output(20_000)
    assert params.set('start_tilt', 0.2618).successful and params.set('workspace', [-0.4, 0.4, -0.3, 0.3]).successful
    resp = ros.wait_future(pending, 120.0, 'the episode')
    assert resp.success, resp.message
    assert 'legs home' in reward.output(20_000)


def test_learner_sends_episodes_to_several_workers_at_once(ros, procs, tmp_path):
    """Rollout workers: sim + reward node pairs under namespaces (relative names)."""
    rewards = {}
    for ns in ('w1', 'w2'):
        procs.launch('snapbot_sim', 'sim_node', params={'camera_rate': 0.0}, remap={'__ns': f'/{ns}'},
                     name=f'sim_{ns}')
        reward_node(procs, name=f'reward_{ns}', remap={'__ns': f'/{ns}'},
                     params={'reset': 'sim', 'pose_topic': 'snapbot_sim/ground_truth_pose'})
        rewards[ns] = ros.collect(Float64, f'/{ns}/dlpg/reward', publishers=1, timeout=60)
    run = tmp_path / 'run'
    node = learner(procs, run, small_dlpg(tmp_path), ['curriculum_1'], [8], workers=['w1', 'w2'])
    ros.spin_until(lambda: not node.alive(), 300, 'the learner to finish with two workers')
    assert node.proc.returncode == 0, node.output()
    assert sum(e['valid'] for e in read_episodes(run)) == 8
    ros.spin_until(lambda: len(rewards['w1']) + len(rewards['w2']) >= 8, 10, 'a reward per episode')
    assert rewards['w1'] and rewards['w2'], 'both workers ran episodes'
    assert len(rewards['w1']) + len(rewards['w2']) >= 8


def test_reward_node_stops_promptly_on_sigterm_mid_episode(ros, procs):
    """A shutdown must not wait out the episode in progress (start_graph.sh stops nodes so)."""
    procs.launch('snapbot_sim', 'sim_node', params={'camera_rate': 0.0, 'real_time_factor': 1.0})
    reward = reward_node(procs, params={'reset': 'sim', 'pose_topic': GROUND_TRUTH})
    client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)
    t, q = trot()
    # 25 cycles in real time: 50 s, far longer than the test waits.
    future = client.call_async(request('go_straight', t, q, repeats=25))
    poses = ros.collect(PoseStamped, GROUND_TRUTH)
    ros.spin_until(lambda: len(poses) > 60, 30, 'the episode to be under way')
    reward.signal(signal.SIGTERM)
    ros.spin_until(lambda: not reward.alive(), 10, 'the reward node to exit on SIGTERM')
    assert reward.proc.returncode == 0, reward.output()   # clean, not a crash
    assert not future.done() or not future.result().success
