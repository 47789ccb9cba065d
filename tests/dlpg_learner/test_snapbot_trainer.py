"""Learning from mirror images: the joint table's mirror map is the robot's
real symmetry (the sim plays a mirrored gait as the mirror image of the
original), the reward profiles pay a mirrored episode what they paid the
original, and the trainer's mirrored copies are what it learns from."""
import copy
import math

import numpy as np
import pytest
import yaml

from dlpg.trainer import Trainer, load_config
from snapbot_description import load_joint_table, make_plan, share_dir
from snapbot_description.joints import _table_from_dict
from snapbot_episode.rewards import EpisodeMeasurement, load_mirror_contexts, load_reward_profiles
from snapbot_description import gaits
from snapbot_sim.simulator import SnapbotSim

TABLE = load_joint_table()
CONTEXTS = ['turn_left', 'go_straight', 'turn_right']


def test_a_mirrored_gait_moves_the_sim_as_the_mirror_image_of_the_original():
    sim = SnapbotSim()
    ends = []
    for t, q in (gaits.turn('left', table=TABLE), ):
        for traj in (q, TABLE.mirrored(q)):
            sim.reset()
            sim.execute(make_plan(TABLE.names, t, traj, 3, TABLE))
            ends.append(sim.last_run.pose[-1])
    sim.close()
    (x, y, yaw), (mx, my, myaw) = ends
    assert yaw > math.radians(45)
    assert (mx, my, myaw) == pytest.approx((x, -y, -yaw), abs=1e-6)


def test_every_profile_pays_a_mirrored_episode_what_it_paid_the_original():
    m = EpisodeMeasurement(0.2, 0.5, math.radians(70), 0.1)
    mm = EpisodeMeasurement(0.2, 0.5, -math.radians(70), 0.1)
    mirror = load_mirror_contexts()
    for profile in load_reward_profiles().values():
        for i, c in enumerate(CONTEXTS):
            assert profile(CONTEXTS[mirror[i]], mm).total == pytest.approx(profile(c, m).total)


def test_a_mirror_map_that_is_not_the_robots_symmetry_is_refused():
    with open(share_dir('snapbot_description') / 'config' / 'joints.yaml') as f:
        good = yaml.safe_load(f)
    bad = copy.deepcopy(good)
    bad['mirror']['fl_hip'] = ['rl_hip', 1]           # not an involution
    with pytest.raises(ValueError, match='pair joints'):
        _table_from_dict(bad)
    lopsided = copy.deepcopy(good)
    lopsided['joints'][0]['upper'] = 0.5               # fl_hip's range no longer fr_hip's
    with pytest.raises(ValueError, match='limits'):
        _table_from_dict(lopsided)


def test_the_trainer_learns_from_each_episode_and_its_mirror_image():
    t = Trainer.from_joint_table(load_config(mirror=True, mirror_self_shift=0.0), TABLE,
                                 mirror_contexts=load_mirror_contexts())
    p = t.propose(context=0)
    d = {'tau': p.tau.ravel(), 'context': 0, 'reward': 5.0, 'source': 'policy', 'group': 'g'}
    m = t.mirrored(d)
    assert m['context'] == 2 and m['reward'] == 5.0
    # the mirrored anchors decode to the mirrored joint path
    t_s = np.linspace(0, 2, 41)
    np.testing.assert_allclose(t.to_path(m['tau'].reshape(p.tau.shape)).positions(t_s),
                               TABLE.mirrored(p.path.positions(t_s)), atol=1e-9)
    assert t.mirrored(m)['tau'] == pytest.approx(d['tau'])   # twice is the original
    with pytest.raises(ValueError, match='mirror map'):
        Trainer.from_joint_table(load_config(mirror=True), TABLE)   # no context map given


def test_going_straight_is_mirrored_half_a_period_later():
    t = Trainer.from_joint_table(load_config(mirror=True), TABLE, mirror_contexts=load_mirror_contexts())
    phase = np.arange(8)[:, None] * 0.7
    tau = 0.5 * np.sin(2 * np.pi * t.space.times / t.space.duration + phase)   # a smooth gait
    m = t.mirrored({'tau': tau.ravel(), 'context': 1, 'reward': 1.0, 'source': 'policy'})
    assert m['context'] == 1
    ts = np.linspace(0, 2, 41)
    expected = TABLE.mirrored(t.to_path(tau).positions(ts + 1.0))   # mirror image, T/2 = 1 s later
    # within what re-interpolating through the shifted anchors (4.5 anchor gaps) costs
    np.testing.assert_allclose(t.to_path(m['tau'].reshape(tau.shape)).positions(ts), expected, atol=0.02)


def test_snapbot_defaults_from_the_joint_table():
    table = load_joint_table()
    trainer = Trainer.from_joint_table(load_config(seed=3, mirror=False), table)
    p = trainer.propose()
    assert p.path.anchors.shape == (8, 9) and p.context in (0, 1, 2)
    t, q = p.path.sample(rate=20.0, repeats=3)
    assert len(t) == 121 and q.shape == (121, 8)
    # p0 starts at the home pose; every anchor is inside the limits
    prior = next(x for x in iter(trainer.propose, None) if x.source == 'prior')
    np.testing.assert_allclose(prior.path.positions([0.0])[0], table.home, atol=1e-3)
    assert np.all(table.within_limits(prior.path.anchors.T))
    with pytest.raises(ValueError):
        Trainer.from_joint_table(load_config(n_joints=6), table)
