"""Algorithm 1: the trainer, the synthetic benchmark against REINFORCE, checkpoints, config."""
import numpy as np
import pytest
import torch

from dlpg.grp import GRPSpace
from dlpg.trainer import (
    DLPGConfig,
    RolloutResult,
    Trainer,
    config_dir,
    load_config,
)

torch.set_num_threads(1)


def synthetic_task():
    """reward = minus the mean distance of the path to a hidden target path."""
    space = GRPSpace(2, 9, 1.0, True, 0.15)
    target = space.path(space.sample_prior(np.random.default_rng(123), 0.6)[0] + 0.3)
    t = np.linspace(0.0, 1.0, 40, endpoint=False)
    q_target = target.positions(t)

    def rollout(path, context):
        return -float(np.abs(path.positions(t) - q_target).mean())
    return rollout


def small_config(**kw):
    base = dict(n_joints=2, n_anchors=9, period=1.0, length_ratio=0.15, n_contexts=1, hidden=(64, 64),
                latent_dim=4, activation='softplus', rollouts_per_update=20, n_iters=100, batch_size=64)
    base.update(kw)
    return DLPGConfig(**base)


def rollouts_to_reach(algorithm, threshold, n_updates=15, seed=0):
    rollout = synthetic_task()
    trainer = Trainer(small_config(algorithm=algorithm, seed=seed), rollout)
    dist = []
    for _ in range(n_updates):
        trainer.run(20)
        dist.append(-rollout(trainer.deploy_path(0), 0))
    hit = [i for i, d in enumerate(dist) if d < threshold]
    return (20 * (hit[0] + 1) if hit else np.inf), dist


def test_dlpg_finds_the_hidden_target_faster_than_reinforce():
    """Over five seeds, not one: seed 0 alone reached 0.12 within 300 rollouts
    on one CPU and not on another (the same code, other float results)."""
    start = -synthetic_task()(GRPSpace(2, 9, 1.0, True, 0.15).path(np.zeros((2, 8))), 0)
    assert start > 0.25                    # the target is not the initial guess
    runs = [(rollouts_to_reach('dlpg', 0.12, seed=s), rollouts_to_reach('reinforce', 0.12, seed=s))
            for s in range(5)]
    n_dlpg = [n for (n, _), _ in runs]
    n_rf = [n for _, (n, _) in runs]
    assert np.median(n_dlpg) <= 300 and np.median(n_rf) > np.median(n_dlpg)
    # At every seed DLPG ends nearer the target than REINFORCE ever came.
    assert all(d[-1] < min(d_rf) for (_, d), (_, d_rf) in runs), [(d[-1], min(r)) for (_, d), (_, r) in runs]


def test_prior_is_used_with_probability_half_exp_minus_step_over_two():
    trainer = Trainer(small_config(seed=1), synthetic_task())
    sources = [trainer.propose().source for _ in range(400)]
    assert 0.4 < np.mean([s == 'prior' for s in sources]) < 0.6
    trainer.step = 6                      # 0.5 exp(-3) = 0.025
    sources = [trainer.propose().source for _ in range(400)]
    assert np.mean([s == 'prior' for s in sources]) < 0.06


def test_update_every_n_rollouts_on_previous_and_current_batch():
    seen = []
    trainer = Trainer(small_config(rollouts_per_update=5, n_iters=2), synthetic_task())
    original = trainer.update

    def spy():
        seen.append((len(trainer.d_prev), len(trainer.d_step)))
        return original()
    trainer.update = spy
    trainer.run(17)
    assert seen == [(0, 5), (5, 5), (5, 5)] and trainer.step == 3 and len(trainer.d_step) == 2


def test_a_batch_owes_each_context_its_share_of_episodes():
    trainer = Trainer(small_config(n_contexts=3, rollouts_per_update=8, n_iters=5, batch_size=8))
    assert sorted(trainer.owed_contexts()) == [0, 0, 0, 1, 1, 1, 2, 2]    # 8 = 3 + 3 + 2
    trainer.record(trainer.propose(0), -1.0)
    assert sorted(trainer.owed_contexts(in_flight=[0, 2])) == [0, 1, 1, 1, 2]
    assert sorted(trainer.owed_contexts(in_flight=[0] * 5)) == [1, 1, 1, 2, 2]
    assert sorted(trainer.owed_contexts(in_flight=[0, 0, 1, 1, 1, 2, 2])) == [0, 1, 2]  # all in flight: any
    for c in [0, 0, 1, 1, 1, 2, 2]:
        trainer.record(trainer.propose(c), -1.0)
    assert trainer.step == 1 and sorted(trainer.owed_contexts()) == [0, 0, 1, 1, 1, 2, 2, 2]  # the extra moves on


def test_invalid_episodes_are_not_learned_from_and_paths_respect_limits():
    lower, upper = np.array([-0.3, 0.2]), np.array([0.5, 1.2])
    trainer = Trainer(small_config(prior_std=3.0, seed=2), lambda p, c: 0.0, lower=lower, upper=upper)
    for _ in range(30):
        p = trainer.propose()
        assert np.all(p.path.anchors >= lower[:, None] - 1e-12) and np.all(p.path.anchors <= upper[:, None] + 1e-12)
    assert trainer.record(p, RolloutResult(1.0, valid=False)) is None and trainer.n_episodes == 0
    with pytest.raises(ValueError):
        trainer.record(p, float('nan'))


def test_contexts_and_joints_are_generic():
    cfg = small_config(n_joints=5, n_anchors=6, n_contexts=4, periodic=False, rollouts_per_update=8, n_iters=3)
    got = []
    trainer = Trainer(cfg, lambda path, c: got.append((path.anchors.shape, c)) or float(c))
    trainer.run(16)
    assert {s for s, _ in got} == {(5, 6)} and {c for _, c in got} <= {0, 1, 2, 3}
    assert trainer.step == 2 and trainer.deploy_path(3).positions([0.0, 0.5]).shape == (2, 5)


def test_save_then_resume_gives_the_same_next_update(tmp_path):
    """Interrupted mid-batch and resumed: the same data, policy and optimiser after the next update."""
    cfg = small_config(seed=7, rollouts_per_update=10, n_iters=20)
    straight = Trainer(cfg, synthetic_task())
    straight.run(36)

    first = Trainer(cfg, synthetic_task())
    first.run(23)
    first.save(tmp_path / 'ckpt.pt')
    del first
    resumed = Trainer.load(tmp_path / 'ckpt.pt', synthetic_task())
    assert resumed.step == 2 and len(resumed.d_step) == 3
    resumed.run(13)

    assert resumed.step == straight.step == 3
    for a, b in zip(straight.policy.state_dict().values(), resumed.policy.state_dict().values()):
        assert torch.equal(a, b)
    assert [e['reward'] for e in resumed.episodes] == [e['reward'] for e in straight.episodes]
    np.testing.assert_array_equal(resumed.propose().tau, straight.propose().tau)
    sa, sb = straight.optimizer.state_dict()['state'], resumed.optimizer.state_dict()['state']
    assert all(torch.equal(sa[k]['exp_avg'], sb[k]['exp_avg']) for k in sa)


def test_a_different_seed_gives_a_different_run():
    a, b = Trainer(small_config(seed=1)), Trainer(small_config(seed=2))
    assert not np.array_equal(a.propose().tau, b.propose().tau)
    a2 = Trainer(small_config(seed=1))
    a.__init__(small_config(seed=1))
    np.testing.assert_array_equal(a.propose().tau, a2.propose().tau)


def test_config_loading(tmp_path):
    cfg = load_config()
    assert (cfg.n_joints, cfg.n_anchors, cfg.period, cfg.n_contexts) == (8, 10, 2.0, 3)
    assert cfg.hidden == (256, 256) and cfg.activation == 'tanh'
    assert load_config(kl_weight=0.7).kl_weight == 0.7
    bad = tmp_path / 'bad.yaml'
    bad.write_text('dlpg:\n  n_anchor: 3\n')
    with pytest.raises(ValueError, match='n_anchor'):
        load_config(bad)
    with pytest.raises(ValueError):
        DLPGConfig(algorithm='ppo')


def test_each_stage_restarts_the_exploration_schedule_and_survives_a_checkpoint(tmp_path):
    t = Trainer(small_config(noise_std=0.2, noise_decay=0.5, noise_min=0.05, prior_prob=0.5))
    t.step = 6
    assert t.noise_std == 0.05 and t.prior_probability < 0.03   # stage 1 has decayed
    t.begin_stage(1, noise_std=0.3, prior_prob=0.4)
    assert t.noise_std == pytest.approx(0.3) and t.prior_probability == pytest.approx(0.4)
    t.step = 7
    assert t.noise_std == pytest.approx(0.15)
    t.save(tmp_path / 'c.pt')
    back = Trainer.load(tmp_path / 'c.pt')
    assert back.stage == t.stage and back.noise_std == pytest.approx(0.15)


def test_rewards_of_two_profiles_are_never_weighted_against_each_other():
    t = Trainer(small_config(weight_transform='exp'))
    rewards = np.array([1.0, 2.0, 3.0, 1000.0, 2000.0, 3000.0])
    contexts = np.zeros(6, dtype=int)
    w = t.training_weights(rewards, contexts, ['c1'] * 3 + ['c2'] * 3)
    # each profile's group is weighted on its own: same ranks, same weights
    np.testing.assert_allclose(w[:3], w[3:])
    assert w[:3].mean() == pytest.approx(1.0)
    mixed = t.training_weights(rewards, contexts)
    assert mixed[:3].max() < 0.05   # one pool: the smaller profile's episodes would count for nothing


def test_an_exported_policy_deploys_the_same_paths_without_optimiser_or_data(tmp_path):
    t = Trainer(small_config(n_contexts=2), synthetic_task())
    t.run(40)
    t.export_policy(tmp_path / 'policy.pt', note='test')
    s = torch.load(tmp_path / 'policy.pt', weights_only=True)
    assert 'optimizer' not in s and 'd_prev' not in s and s['episodes'] == 40
    back = Trainer.from_policy(tmp_path / 'policy.pt')
    for c in range(2):
        np.testing.assert_array_equal(back.deploy_path(c).anchors, t.deploy_path(c).anchors)


def covariate_sets(n=60, seed=0):
    """Two sets whose rewards are a path quality plus three times a start state's linear effect."""
    rng = np.random.default_rng(seed)
    beta = np.array([1.0, -2.0, 0.5])
    sets, quality = [], []
    for offset in (0.0, 5.0):                  # the two sets come from different policies
        q = rng.normal(size=n)
        s = rng.normal(size=(n, 3)) * [1.0, 0.1, 10.0]
        r = offset + q + 3.0 * (s / [1.0, 0.1, 10.0]) @ beta
        sets.append([{'tau': np.zeros(4), 'context': 0, 'reward': float(ri), 'source': 'policy', 'group': '',
                      'covariates': si} for ri, si in zip(r, s)])
        quality.append(q)
    return sets, quality


def test_covariate_baseline_leaves_the_path_quality_and_never_fits_an_episode_to_itself():
    (d_prev, d_step), (q_prev, q_step) = covariate_sets()
    for ridge, least in ((0.0, 0.9), (0.1, 0.7)):             # the ridge shrinks the slope a little
        trainer = Trainer(small_config(covariate_baseline=True, covariate_ridge=ridge), synthetic_task())
        a, b = trainer.baseline_rewards(d_prev, d_step)
        for adj, raw, q in ((a, d_prev, q_prev), (b, d_step, q_step)):
            r_adj, r_raw = np.array([d['reward'] for d in adj]), np.array([d['reward'] for d in raw])
            assert np.corrcoef(r_raw, q)[0, 1] < 0.5
            assert np.corrcoef(r_adj, q)[0, 1] > least
            assert r_adj.mean() == pytest.approx(r_raw.mean(), abs=1.0)   # each set's level kept
    assert d_prev[0]['reward'] != a[0]['reward']                      # the inputs are not changed
    # an episode's own reward only fits the other set's correction
    d_step[0] = {**d_step[0], 'reward': d_step[0]['reward'] + 10.0}
    a2, b2 = trainer.baseline_rewards(d_prev, d_step)
    assert b2[0]['reward'] == pytest.approx(b[0]['reward'] + 10.0)
    assert [d['reward'] for d in b2[1:]] == pytest.approx([d['reward'] for d in b[1:]])
    assert [d['reward'] for d in a2] != pytest.approx([d['reward'] for d in a])
    # too few episodes of a key in one set: left as they are
    a3, b3 = trainer.baseline_rewards(d_prev[:1], d_step)
    assert [d['reward'] for d in b3] == [d['reward'] for d in d_step]


def covariate_task(seed=0):
    """The synthetic task plus a start-state term the path cannot change."""
    score, rng = synthetic_task(), np.random.default_rng(seed)

    def rollout(path, context):
        s = rng.normal(size=2)
        return RolloutResult(score(path, context) + 0.3 * s[0] - 0.2 * s[1], covariates=s)
    return rollout


def test_covariate_baseline_needs_covariates_and_survives_a_checkpoint(tmp_path):
    cfg = small_config(seed=4, rollouts_per_update=10, n_iters=20, covariate_baseline=True)
    trainer = Trainer(cfg, synthetic_task())
    with pytest.raises(ValueError, match='covariates'):
        trainer.record(trainer.propose(), RolloutResult(1.0))
    with pytest.raises(ValueError, match='covariates'):
        trainer.record(trainer.propose(), RolloutResult(1.0, covariates=[0.0, float('nan')]))
    assert trainer.n_episodes == 0 and trainer.d_step == []
    with pytest.raises(ValueError):
        small_config(covariate_ridge=-1.0)

    straight = Trainer(cfg, covariate_task())
    straight.run(36)
    first = Trainer(cfg, covariate_task())
    first.run(23)
    first.save(tmp_path / 'ckpt.pt')
    rollout = covariate_task()
    for _ in range(23):                       # the resumed rollout continues the same start states
        rollout(first.deploy_path(0), 0)
    resumed = Trainer.load(tmp_path / 'ckpt.pt', rollout)
    np.testing.assert_array_equal(resumed.d_prev[0]['covariates'], first.d_prev[0]['covariates'])
    resumed.run(13)
    for x, y in zip(straight.policy.state_dict().values(), resumed.policy.state_dict().values()):
        assert torch.equal(x, y)


def test_contexts_that_meet_their_criteria_give_their_episodes_to_those_that_do_not(tmp_path):
    """met_weight: p(c) is 1 less the share of a context's last met_window policy
    episodes that met its criteria, at least met_weight; uniform until a window is full,
    for p0's episodes and unjudged ones, after a stage change, and when off."""
    import dataclasses
    cfg = small_config(n_contexts=3, prior_prob=0.0, rollouts_per_update=12, n_iters=2, batch_size=8,
                       met_weight=0.25, met_window=4)
    t = Trainer(cfg)

    def play(context, met, source=None):
        p = t.propose(context)
        p = p if source is None else dataclasses.replace(p, source=source)
        t.record(p, RolloutResult(-1.0, met=met))

    for met in (True, True, True):
        play(0, met)
    play(0, True, source='prior')                    # p0's path says nothing of the policy's
    play(1, None)                                    # not judged (truncated)
    assert t.context_weights == pytest.approx([1 / 3] * 3)   # no window full yet
    play(0, True)
    play(1, False)
    for met in (True, False, True, False):
        play(2, met)
    assert t.met == [[True] * 4, [False], [True, False, True, False]]
    assert t.context_weights == pytest.approx(np.array([0.25, 1.0, 0.5]) / 1.75)
    # 12 split 1.71 : 6.86 : 3.43 -> 2 : 7 : 3, less the batch's 5 : 2 : 4 so far
    assert t.step == 0 and sorted(t.owed_contexts()) == [1] * 5
    draws = [t.propose().context for _ in range(700)]
    assert np.bincount(draws, minlength=3) / 700 == pytest.approx(np.array([0.25, 1.0, 0.5]) / 1.75, abs=0.05)
    t.save(tmp_path / 'c.pt')
    assert Trainer.load(tmp_path / 'c.pt').met == t.met
    t.begin_stage(1)
    assert t.met == [[], [], []] and t.context_weights == pytest.approx([1 / 3] * 3)
    off = Trainer(small_config(n_contexts=3, met_window=1))   # met_weight 1: the paper's uniform p(c)
    off.record(off.propose(0), RolloutResult(-1.0, met=True))
    assert off.met[0] == [True] and off.context_weights == pytest.approx([1 / 3] * 3)
    with pytest.raises(ValueError, match='met_weight'):
        small_config(met_weight=0.0)


def test_a_batch_splits_by_p_of_c_largest_remainders_first():
    t = Trainer(small_config(n_contexts=3, rollouts_per_update=8, met_weight=0.25, met_window=1, prior_prob=0.0))
    t.record(t.propose(0), RolloutResult(-1.0, met=True))
    # 0.25 : 1 : 1 -> quotas 0.89, 3.56, 3.56 -> 0, 3, 3, and the two left to the largest
    # remainders: 0, then 1 before 2 (the turn at step 0); less the one of 0 played
    assert sorted(t.owed_contexts()) == [1, 1, 1, 1, 2, 2, 2]


def test_the_shipped_config_states_every_setting():
    """Nothing of dlpg.yaml falls back on DLPGConfig's code silently."""
    import dataclasses

    import yaml
    stated = yaml.safe_load((config_dir() / 'dlpg.yaml').read_text())['dlpg']
    assert set(stated) == {f.name for f in dataclasses.fields(DLPGConfig)}


def test_a_fall_narrows_its_contexts_band_until_updates_without_one_widen_it_back(tmp_path, monkeypatch):
    """fall_shrink: a policy episode that fell narrows the band of its context and of the
    context's mirror image; p0's falls, and every band when it is off, are left alone."""
    import dataclasses
    cfg = small_config(n_contexts=3, mirror=True, prior_prob=0.0, rollouts_per_update=6,
                       fall_shrink=0.5, fall_regrow=2.0, fall_floor=0.2)
    t = Trainer(cfg, mirror={'joints': [1, 0], 'signs': [1, 1], 'contexts': [2, 1, 0]})
    stds, band = [], GRPSpace.sample_band
    monkeypatch.setattr(GRPSpace, 'sample_band', lambda sp, rng, mu, std: (stds.append(std), band(sp, rng, mu, std))[1])

    def play(context, fall=False, source=None):
        p = t.propose(context)
        p = p if source is None else dataclasses.replace(p, source=source)
        return t.record(p, RolloutResult(-1.0, fall=fall))

    play(0, fall=True)
    assert t.band_scale == [0.5, 1.0, 0.5]          # turn left fell: left and right narrow
    play(0, fall=True)
    play(1, fall=True, source='prior')              # a random path's fall says nothing of the policy's band
    assert t.band_scale == [0.25, 1.0, 0.25]
    play(2)
    assert stds[-1] == pytest.approx(0.25 * t.noise_std)
    play(0, fall=True)
    assert t.band_scale == [0.2, 1.0, 0.2]          # the floor
    t.save(tmp_path / 'c.pt')
    back = Trainer.load(tmp_path / 'c.pt')
    assert back.band_scale == t.band_scale and back.fell == {0, 2}

    play(1)                                         # the batch's sixth episode: an update
    assert t.step == 1 and t.band_scale == [0.2, 1.0, 0.2] and not t.fell   # they fell in it
    for c in (0, 1, 2, 0, 1, 2):
        play(c)
    assert t.step == 2 and t.band_scale == [0.4, 1.0, 0.4]
    t.begin_stage(1)
    assert t.band_scale == [1.0, 1.0, 1.0]

    off = Trainer(small_config())
    off.record(off.propose(0), RolloutResult(-1.0, fall=True))
    assert off.band_scale == [1.0]
    with pytest.raises(ValueError, match='fall_shrink'):
        small_config(fall_shrink=0.0)
