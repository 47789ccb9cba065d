"""The Snapbot gym env of the robot-time comparison (snapbot_bench.snapbot_env) on the real sim."""
import math

import numpy as np
import pytest

from dlpg_learner.run import load_policy, policy_cycle
from snapbot_bench.snapbot_env import SnapbotEnv, evaluate_policy
from snapbot_description import share_dir
from snapbot_episode.episode import score_episode
from snapbot_episode.rewards import reward_profile


def run_episode(env, act):
    obs, _ = env.reset()
    rewards, done, info = [], False, {}
    while not done:
        obs, r, term, trunc, info = env.step(act(obs, env.steps))
        assert env.observation_space.shape == obs.shape and np.all(np.isfinite(obs))
        rewards.append(r)
        done = term or trunc
    return rewards, term, trunc, info


@pytest.fixture(scope='module')
def gait():
    """The shipped policy's go_straight cycle, played open loop as actions."""
    trainer = load_policy(share_dir('dlpg_learner') / 'policies' / 'snapbot_gaits')
    env = SnapbotEnv()
    _, q = policy_cycle(trainer, 1, env.table, 20.0)
    cycle = (q[:-1] - env.home) / env.half_range   # first point = last: one period
    env.close()
    return lambda obs, i: cycle[i % len(cycle)]


def wobble(obs, i):
    """A smooth motion that turns and wanders: every reward term moves."""
    return 0.3 * np.sin(0.6 * i + np.arange(8))


@pytest.mark.parametrize('profile', ['curriculum_2', 'curriculum_1'])
def test_step_rewards_add_up_to_the_profiles_reward_of_the_episode(profile):
    env = SnapbotEnv(profile=profile)
    rewards, term, trunc, info = run_episode(env, wobble)
    assert not term and trunc and info['outcome'] == 'valid' and not info['truncated']
    assert len(rewards) == 120
    # The reward node's scoring of the same pose track and tracking error.
    score = score_episode(reward_profile(profile), 'go_straight', env.track, env.max_tracking_error, True,
                          tilts=env.tilts, end_time=env.sim.time, limits=env.limits)
    assert score.outcome == 'valid'
    assert sum(rewards) == pytest.approx(score.reward.total, abs=1e-6)
    assert info['reward'] == pytest.approx(score.reward.total, abs=1e-9)
    # Not a trivial sum: the terms are all there and the steps pay different amounts.
    assert abs(score.reward.r_rot) > 10 and score.reward.r_mov > 1 and score.reward.r_track < 0
    assert np.std(rewards) > 0.1
    # 6 s of steps and the reward node's settle, sampled at the pose rate.
    assert info['sim_seconds'] == pytest.approx(6.0 + env.settings.settle_time, abs=0.02)
    assert env.track[-1, 0] == pytest.approx(6.0 + env.settings.settle_time, abs=0.02)


def test_a_walk_out_of_view_is_truncated_and_scored_on_the_poses_seen(gait):
    env = SnapbotEnv()
    rewards, term, trunc, info = run_episode(env, gait)
    assert not term and trunc and info['truncated'] and info['outcome'] == 'valid'
    score = score_episode(env.profile, 'go_straight', env.track, env.max_tracking_error, True,
                          tilts=env.tilts, end_time=env.sim.time, limits=env.limits)
    assert sum(rewards) == pytest.approx(score.reward.total, abs=1e-6)
    last_x = env.track[-1, 1]
    assert last_x > env.limits.view[1] - env.limits.view_margin   # lost at the edge of the view
    assert info['d_fwd'] > 0.3 and abs(math.degrees(info['heading_change'])) < 15


def test_a_fall_ends_the_episode_and_pays_the_fall_reward():
    env = SnapbotEnv()
    rng = np.random.default_rng(0)
    rewards, term, trunc, info = run_episode(env, lambda obs, i: rng.uniform(-1, 1, 8))
    assert term and not trunc and info['outcome'] == 'fall'
    assert len(rewards) < 120 and info['max_tilt'] > env.limits.fall_tilt
    assert sum(rewards) == pytest.approx(env.profile.fall_reward, abs=1e-6)
    assert env.tilts[-1, 1] > env.limits.fall_tilt >= env.tilts[:-1, 1].max()
    with pytest.raises(RuntimeError, match='reset'):
        env.step(np.zeros(8))


def test_bad_actions_are_refused_and_change_nothing_out_of_range_ones_clipped():
    env = SnapbotEnv()
    env.reset()
    env.step(np.full(8, 0.2))
    t, goal, steps = env.sim.time, env.sim.goal, env.steps
    for bad in (np.full(8, np.nan), np.array([0.0] * 7 + [np.inf]), np.zeros(7), np.zeros((2, 8))):
        with pytest.raises(ValueError):
            env.step(bad)
        assert env.sim.time == t and np.array_equal(env.sim.goal, goal) and env.steps == steps
    obs, *_ = env.step(np.full(8, 5.0))
    assert np.allclose(env.sim.goal, env.sim.quantize(env.table.upper))
    assert np.allclose(obs[-8:], 1.0)   # the previous action, as clipped
    with pytest.raises(ValueError, match='context'):
        SnapbotEnv(context='jump')


def test_the_evaluator_passes_a_walking_gait_and_fails_standing_still(gait):
    walk = iter(range(10 ** 6))
    passed = evaluate_policy(lambda obs: gait(obs, next(walk)), trials=3)
    assert [t['passed'] for t in passed] == [True] * 3
    assert passed[0]['friction_scale'] == 1.0 and passed[1]['friction_scale'] != 1.0
    still = evaluate_policy(lambda obs: np.zeros(8), trials=2)
    assert not any(t['passed'] for t in still) and all(t['outcome'] == 'valid' for t in still)
