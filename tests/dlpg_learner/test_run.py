"""A training run on disk: curriculum stages, failed episodes kept but not
learned from, trajectories the executors accept, and resume from disk."""
import numpy as np
import pytest
import torch

from dlpg_learner.rewards import load_contexts
from dlpg_learner.run import Stage, TrainingRun, read_episodes
from dlpg_learner.trainer import load_config
from snapbot_description import load_joint_table, make_plan

TABLE = load_joint_table()
CONTEXTS = load_contexts()


def small_config(**kw):
    return load_config(**{'hidden': (32, 32), 'latent_dim': 4, 'rollouts_per_update': 4,
                          'n_iters': 5, 'batch_size': 8, **kw})


def fake_reward(ep):
    """Reward a hip swing in the first joint (a stand-in, no robot needed)."""
    return float(np.ptp(ep.positions[:, 0]))


def test_contexts_in_one_hot_order_of_the_paper():
    assert CONTEXTS == ['turn_left', 'go_straight', 'turn_right']


def test_episodes_are_trajectories_the_executors_accept(tmp_path):
    run = TrainingRun(tmp_path, small_config(), [Stage('curriculum_1', 10)], CONTEXTS, TABLE)
    for _ in range(10):
        ep = run.next_episode()
        assert ep.context in CONTEXTS and ep.profile == 'curriculum_1'
        assert ep.times[0] == 0.0 and ep.times[-1] == pytest.approx(2.0) and len(ep.times) == 41
        np.testing.assert_allclose(ep.positions[0], ep.positions[-1], atol=1e-9)
        make_plan(TABLE.names, ep.times, ep.positions, 3, TABLE)
        run.record(ep, fake_reward(ep), True)


def test_stages_advance_on_valid_episodes_only_and_failures_are_logged(tmp_path):
    run = TrainingRun(tmp_path, small_config(), [Stage('curriculum_1', 3), Stage('curriculum_2', 2)],
                      CONTEXTS, TABLE)
    profiles = []
    for i in range(6):
        ep = run.next_episode()
        profiles.append(ep.profile)
        run.record(ep, fake_reward(ep), valid=(i != 1), info={'message': 'markers lost' if i == 1 else ''})
    assert profiles == ['curriculum_1'] * 4 + ['curriculum_2'] * 2
    assert run.done()
    with pytest.raises(RuntimeError, match='complete'):
        run.next_episode()
    log = read_episodes(tmp_path)
    assert len(log) == 6
    assert [e['valid'] for e in log].count(False) == 1
    assert log[1]['message'] == 'markers lost'
    assert run.status()['done'] and run.episodes_done == 5


def test_a_run_resumes_from_disk_where_it_stopped(tmp_path):
    stages = [Stage('curriculum_1', 12)]
    straight = TrainingRun(tmp_path / 'a', small_config(), stages, CONTEXTS, TABLE)
    for _ in range(6):
        ep = straight.next_episode()
        straight.record(ep, fake_reward(ep), True)

    first = TrainingRun(tmp_path / 'b', small_config(), stages, CONTEXTS, TABLE)
    for _ in range(3):
        ep = first.next_episode()
        first.record(ep, fake_reward(ep), True)
    del first   # the learner was killed here
    resumed = TrainingRun(tmp_path / 'b', small_config(), stages, CONTEXTS, TABLE)
    assert resumed.resumed and resumed.episodes_done == 3
    for _ in range(3):
        ep = resumed.next_episode()
        resumed.record(ep, fake_reward(ep), True)

    assert resumed.trainer.step == straight.trainer.step == 1
    a, b = straight.trainer.policy.state_dict(), resumed.trainer.policy.state_dict()
    for k in a:
        torch.testing.assert_close(a[k], b[k])
    ra = [e['reward'] for e in read_episodes(tmp_path / 'a')]
    rb = [e['reward'] for e in read_episodes(tmp_path / 'b')]
    assert ra == rb


def test_deploy_trajectory_refuses_an_unknown_context(tmp_path):
    run = TrainingRun(tmp_path, small_config(), [Stage('curriculum_1', 1)], CONTEXTS, TABLE)
    t, q = run.deploy_trajectory('turn_left')
    make_plan(TABLE.names, t, q, 3, TABLE)
    with pytest.raises(ValueError, match='moonwalk'):
        run.deploy_trajectory('moonwalk')


def test_a_config_that_does_not_fit_the_robot_is_refused(tmp_path):
    with pytest.raises(ValueError, match='joints'):
        TrainingRun(tmp_path, small_config(n_joints=6), [Stage('scratch', 1)], CONTEXTS, TABLE)


def test_episodes_in_flight_count_towards_the_budget(tmp_path):
    run = TrainingRun(tmp_path, small_config(), [Stage('curriculum_1', 2)], CONTEXTS, TABLE)
    a, b = run.next_episode(), run.next_episode()     # two workers busy
    assert not run.can_propose() and not run.done()
    run.record(a, fake_reward(a), valid=False)          # one fails: room for a retry
    assert run.can_propose()
    c = run.next_episode()
    run.record(b, fake_reward(b), True)
    run.record(c, fake_reward(c), True)
    assert run.done() and run.episodes_done == 2


def test_stage_exploration_settings_repeat_their_last_value_and_refuse_extra_entries():
    from dlpg_learner.run import Stage, stages_from_params
    p = {'stage_profiles': ['curriculum_1', 'curriculum_2'], 'stage_episodes': [10, 20],
         'stage_noise_std': [0.3], 'stage_prior_prob': [0.5, 0.1]}
    assert stages_from_params(p) == [Stage('curriculum_1', 10, 0.3, 0.5), Stage('curriculum_2', 20, 0.3, 0.1)]
    assert stages_from_params({**p, 'stage_noise_std': []})[1].noise_std is None
    with pytest.raises(ValueError, match='more entries'):
        stages_from_params({**p, 'stage_profiles': ['scratch'], 'stage_episodes': [5]})
    with pytest.raises(ValueError, match=r'\[0, 1\]'):
        stages_from_params({**p, 'stage_noise_std': [1.5]})
