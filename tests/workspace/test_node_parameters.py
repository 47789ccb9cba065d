"""Every node's parameters through the real rclpy parameter services, from
this process to a node in its own: a bad value is refused with its reason and
changes nothing, a read-only one is refused, an accepted change takes effect;
`--params-file` with the node's own config/ file works; a bad value at
start-up stops the node with exit code 2 and the reason."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from snapbot_interfaces.srv import RunEpisode

from dlpg.trainer import load_config
from dlpg_learner.run import Stage, TrainingRun
from dlpg_learner.settings import LearnerSettings
from harness.driver_rig import IDS, START_TICKS, XL
from harness.ros_client import Params
from snapbot_description import load_joint_table
from snapbot_driver.emulator import BusEmulator
from snapbot_episode.rewards import load_contexts
from snapbot_ros.frames import FLOOR_FRAME
from snapbot_ros.trajectory_server import trajectory_msg
from snapbot_description.gaits import trot

pytestmark = pytest.mark.integration
SRC = Path(__file__).resolve().parents[2] / 'ros2_ws' / 'src'
TABLE = load_joint_table()
#: What the learner plays by default (learner_node.yaml): rate Hz, repeats.
PLAYED = (LearnerSettings.from_values().rate, LearnerSettings.from_values().repeats)


def deploy_run(tmp_path) -> dict:
    """A learner in deploy mode on a fresh small run: it starts quickly on a loaded
    machine and sends no episodes (there is no reward node here)."""
    config = tmp_path / 'dlpg.yaml'
    config.write_text('dlpg:\n  hidden: [32, 32]\n  latent_dim: 4\n')
    run = tmp_path / 'run'
    TrainingRun(run, load_config(str(config)), [Stage('curriculum_2', 10)], load_contexts(), TABLE, *PLAYED).close()
    return {'mode': 'deploy', 'run_dir': str(run), 'dlpg_config': str(config),
            'stage_profiles': ['curriculum_2'], 'stage_episodes': [10]}


def test_sim(ros, procs):
    procs.launch('snapbot_sim', 'sim_node', params={'camera_rate': 0.0})
    p = Params(ros, 'sim')
    p.refused('pose_rate', -5.0, 'Parameter pose_rate out of range')
    p.refused('joint_state_rate', 1e9, 'Parameter joint_state_rate out of range')
    p.refused('pose_rate', 'fast', "pose_rate must be a number, got 'fast'")
    p.refused('camera_rate', 10.0, 'would start or stop its publisher')
    p.refused('timestep', 0.001, 'read-only')
    p.refused('marker_view_limit', 120.0, 'marker_view_limit must be in [0, 90] deg, got 120.0')
    p.accepted('pose_rate', 10)  # an integer for a float: as `ros2 param set` sends "10"
    poses = ros.collect(PoseStamped, '/snapbot_sim/ground_truth_pose', 100)
    ros.spin_until(lambda: len(poses) > 6, 30, 'poses at the new rate')
    gaps = np.diff([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in poses[1:]])
    assert 0.08 < float(np.median(gaps)) < 0.2  # 10 Hz now, not the default 30
    assert {m.header.frame_id for m in poses} == {FLOOR_FRAME}


def test_sim_with_the_training_yaml_draws_a_floor_and_a_robot_at_each_reset(ros, procs):
    """train_sim.sh's sim: config/training.yaml over sim.yaml (a floor drawn at
    each reset, a heavier robot), the scales named by the reset service; a
    change of range applies from the next reset."""
    from snapbot_interfaces.srv import ResetSim
    training = SRC / 'snapbot_sim' / 'config' / 'training.yaml'
    procs.launch('snapbot_sim', 'sim_node', args=['--ros-args', '--params-file', str(training)],
                 params={'camera_rate': 0.0, 'seed': 7})
    p = Params(ros, 'sim')
    assert p.get('friction_scale') == [0.8, 1.2] and p.get('mass_scale') == [1.25, 1.25]
    reset = ros.wait_for_service(ResetSim, '/snapbot_sim/reset', timeout=60)

    def scales():
        res = ros.call(reset, ResetSim.Request(), timeout=30)
        assert res.success, res.message
        return res.friction_scale, res.mass_scale

    drawn = [scales() for _ in range(3)]
    assert all(0.8 <= f <= 1.2 and m == 1.25 for f, m in drawn) and len({f for f, _ in drawn}) == 3
    p.refused('mass_scale', [1.2, 0.8], 'mass_scale must be [lo, hi] with 0 < lo <= hi')
    p.accepted('friction_scale', [1.0, 1.0])
    p.accepted('mass_scale', [1.1, 1.1])
    assert scales() == (1.0, 1.1)


def test_reward_node(ros, procs):
    procs.launch('snapbot_sim', 'sim_node', params={'camera_rate': 0.0})
    procs.launch('snapbot_episode', 'reward_node', params={
        'reset': 'sim', 'pose_topic': '/snapbot_sim/ground_truth_pose'})
    p = Params(ros, 'reward')
    p.refused('min_poses', -5, 'Parameter min_poses out of range. Min: 2, Max: 100000, value: -5')
    p.refused('pose_timeout', 1e308, 'Parameter pose_timeout out of range')
    p.refused('pose_timeout', float('nan'), 'Parameter pose_timeout out of range')
    described = p.describe('min_poses')
    assert 'fewer poses in an episode: invalid' in described.description
    assert (described.integer_range[0].from_value, described.integer_range[0].to_value) == (2, 100_000)
    p.refused('default_profile', 'bogus',
              "default_profile must be 'curriculum_1', 'curriculum_2' or 'scratch', got 'bogus'")
    p.refused('reset', 'sometimes', "reset must be 'sim', 'workspace' or 'none', got 'sometimes'")
    p.refused('view', [0.5, -0.5, 0.0, 1.0], 'view must be [xmin, xmax, ymin, ymax]')
    p.refused('pose_topic', '/elsewhere', 'read-only')
    p.accepted('default_profile', 'scratch')
    # An episode that names no profile is scored with the new default.
    t, q = trot()
    client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)
    resp = ros.call(client, RunEpisode.Request(context='go_straight', repeats=1, reward_profile='',
                                               trajectory=trajectory_msg(TABLE.names, t, q)), timeout=120)
    assert resp.success, resp.message
    assert resp.result.reward_profile == 'scratch'


def test_localizer(ros, procs):
    procs.launch('snapbot_localizer', 'localizer_node')
    p = Params(ros, 'localizer')
    p.refused('yellow_hsv_low', [40, 90, 50], 'must not exceed yellow_hsv_high')
    p.refused('open_kernel', 4, 'open_kernel must be an odd number')
    p.refused('max_speed', 0.0, 'max_speed must be positive')
    p.refused('image_reliability', 'best_effort', 'read-only')
    p.accepted('max_speed', 0.8)


def test_learner(ros, procs, tmp_path):
    node = procs.launch('dlpg_learner', 'learner_node', params={**deploy_run(tmp_path), 'torch_threads': 2})
    p = Params(ros, 'learner')
    p.refused('on_busy', 'sometimes', "on_busy must be 'queue' or 'replace', got 'sometimes'")
    p.refused('episode_timeout', -1.0, 'Parameter episode_timeout out of range')
    p.refused('seed', 3, 'read-only')
    p.refused('torch_threads', 1, 'read-only')
    p.accepted('max_failures_in_a_row', 5)
    assert '2 torch thread(s)' in node.output(None)   # set at start, whatever the machine's default


def test_driver(ros, procs):
    emu = BusEmulator(XL, IDS, speed_rad_s=2.0, initial_ticks=START_TICKS).start()
    try:
        procs.launch('snapbot_driver', 'driver_node', params={'port': emu.port})
        p = Params(ros, 'snapbot_driver')
        p.refused('home_speed', -0.3, 'Parameter home_speed out of range')
        p.refused('max_read_failures', 0, 'Parameter max_read_failures out of range')
        p.refused('port', '/dev/ttyUSB9', 'read-only')
        p.accepted('home_speed', 0.6)
    finally:
        procs.stop_all()
        emu.close()


# (package, executable, node name, config file, what the node needs besides)
NODES = [
    ('snapbot_sim', 'sim_node', 'sim', 'sim.yaml', {'camera_rate': 0.0}),
    ('snapbot_episode', 'reward_node', 'reward', 'reward_node.yaml', {}),
    ('snapbot_localizer', 'localizer_node', 'localizer', 'localizer.yaml', {}),
    ('dlpg_learner', 'learner_node', 'learner', 'learner_node.yaml', {}),
    ('snapbot_driver', 'driver_node', 'snapbot_driver', 'driver.yaml', {}),
]


@pytest.mark.parametrize('package, exe, node, config, extra', NODES, ids=[n[1] for n in NODES])
def test_params_file_of_the_node_s_own_config(ros, procs, tmp_path, package, exe, node, config, extra):
    emu = BusEmulator(XL, IDS).start() if exe == 'driver_node' else None
    try:
        if emu is not None:
            extra = {**extra, 'port': emu.port}
        if exe == 'learner_node':
            extra = {**extra, **deploy_run(tmp_path)}
        path = SRC / package / 'config' / config
        procs.launch(package, exe, args=['--ros-args', '--params-file', str(path)], params=extra)
        import yaml
        values = next(iter(yaml.safe_load(path.read_text()).values()))['ros__parameters']
        name = next(k for k, v in values.items() if k not in extra and isinstance(v, (int, float)))
        assert Params(ros, node).get(name) == values[name]
    finally:
        procs.stop_all()
        if emu is not None:
            emu.close()


@pytest.mark.parametrize('package, exe, params, reason', [
    ('snapbot_sim', 'sim_node', {'pose_rate': -5.0}, 'pose_rate must be in [0, 1000], got -5.0'),
    ('snapbot_episode', 'reward_node', {'default_profile': 'bogus'}, 'default_profile must be'),
    ('snapbot_localizer', 'localizer_node', {'open_kernel': 4}, 'open_kernel must be an odd number'),
    ('dlpg_learner', 'learner_node', {'mode': 'deploy'}, 'deploy: run_dir is required'),
    ('dlpg_learner', 'learner_node', {'torch_threads': 0}, 'torch_threads must be in [1, 256], got 0'),
    ('snapbot_driver', 'driver_node', {'state_rate': 5.0}, 'state_rate must be in [20, 1000], got 5.0'),
], ids=['sim_node', 'reward_node', 'localizer_node', 'learner_node', 'learner_threads', 'driver_node'])
def test_a_bad_value_at_start_up_stops_the_node_with_its_reason(procs, package, exe, params, reason):
    node = procs.launch(package, exe, params=params)
    node.expected_codes.add(2)
    assert node.proc.wait(120) == 2, node.output()
    assert reason in node.output()
