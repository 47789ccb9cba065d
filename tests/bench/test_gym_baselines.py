"""Step-based baselines of the MuJoCo comparison: episode accounting, parameter-space noise, tuned settings, the metric."""

import numpy as np
import pytest
import torch
from torch import nn

from snapbot_bench import bench_gym
from snapbot_bench import gym_baselines as gb
from snapbot_bench.gym_tasks import make_ppo_env

torch.set_num_threads(1)


# --- episode accounting ---

def test_episode_log_records_raw_paper_rewards_below_vec_normalize():
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize
    log = gb.EpisodeLog(make_ppo_env('HalfCheetah-v5'))
    venv = VecNormalize(DummyVecEnv([lambda: log]), norm_obs=True, norm_reward=True)
    venv.seed(0)
    venv.reset()
    rng = np.random.default_rng(0)
    raw, seen = [], []
    ret = 0.0
    for _ in range(250):
        r_norm = venv.step(rng.uniform(-1, 1, (1, 6)))[1]
        ret += float(venv.get_original_reward()[0])
        seen.append(float(r_norm[0]))
        if len(log.returns) > len(raw):
            raw.append(ret)
            ret = 0.0
    assert log.lengths == [100, 100]                 # 5 s at 20 Hz; the half-finished third is not counted
    assert log.returns == pytest.approx(raw)          # the paper's reward, not the normalised one
    assert not np.allclose(np.cumsum(seen)[99], raw[0])


def test_run_baseline_stops_at_the_episode_budget_with_early_terminations():
    out = gb.run_baseline('sac', 'ant', 'Ant-v5', seed=0, episodes=4)   # warm-up: random actions
    assert len(out['rewards']) == 4 and len(out['steps']) == 4
    assert all(1 <= s <= 100 for s in out['steps'])
    assert out['config']['kwargs']['learning_starts'] == 10000


@pytest.mark.parametrize('method', gb.RESUMABLE)
def test_a_paused_run_goes_on_where_it_stopped(method, tmp_path, monkeypatch):
    """Learning starts before the pause (a short warm-up here), so the resumed
    learner must bring its weights, optimisers and replay buffer along."""
    cls, kw, norm = gb.HYPERPARAMS[(method, 'halfcheetah')]
    monkeypatch.setitem(gb.HYPERPARAMS, (method, 'halfcheetah'), (cls, {**kw, 'learning_starts': 150}, norm))
    whole = gb.run_baseline(method, 'halfcheetah', 'HalfCheetah-v5', seed=3, episodes=4)
    state = tmp_path / 'state'
    first = gb.run_baseline(method, 'halfcheetah', 'HalfCheetah-v5', seed=3, episodes=4, state=state, more=2)
    assert not first['done'] and len(first['rewards']) == 2
    assert first['rewards'] == whole['rewards'][:2]   # the same run up to the pause
    assert {p.name for p in state.iterdir()} == {'model.zip', 'replay_buffer.npz', 'episodes.json'}
    saved = getattr(__import__('stable_baselines3'), cls).load(state / 'model.zip', device='cpu')
    assert saved.num_timesteps == 201   # past learning_starts: it had learned (+1: the step into episode 3)
    second = gb.run_baseline(method, 'halfcheetah', 'HalfCheetah-v5', seed=3, episodes=4, state=state, more=1)
    assert not second['done'] and second['rewards'][:2] == first['rewards'] and len(second['rewards']) == 3
    # The replay buffer came along: every transition of the 3 episodes, none of the uncounted steps.
    saved = getattr(__import__('stable_baselines3'), cls).load(state / 'model.zip', device='cpu')
    gb.load_buffer(saved.replay_buffer, state / 'replay_buffer.npz')
    assert saved.replay_buffer.size() == 300 and saved.num_timesteps == 302
    stored = saved.replay_buffer.rewards[:300, 0]
    assert np.count_nonzero(stored) == 300 and not saved.replay_buffer.rewards[300:].any()
    third = gb.run_baseline(method, 'halfcheetah', 'HalfCheetah-v5', seed=3, episodes=4, state=state, more=10)
    assert third['done'] and len(third['rewards']) == 4 and third['steps'] == [100] * 4
    assert third['rewards'][:3] == second['rewards']
    assert third['cpu_s'] > second['cpu_s'] > first['cpu_s']
    with pytest.raises(ValueError, match='cannot pause'):
        gb.run_baseline('ppo_zoo', 'halfcheetah', 'HalfCheetah-v5', seed=3, episodes=4, state=state, more=1)


@pytest.mark.parametrize('method, task', sorted(gb.HYPERPARAMS))
def test_each_baseline_builds_with_its_published_settings(method, task):
    model, log, used = gb.build_model(method, task, {'halfcheetah': 'HalfCheetah-v5', 'ant': 'Ant-v5'}[task], 0, 10)
    assert isinstance(log, gb.EpisodeLog) and log.env.max_steps == 100
    if method == 'ppo_zoo':
        assert type(model.get_env()).__name__ == 'VecNormalize'
        assert model.gamma == (0.98 if task == 'halfcheetah' else 0.99)
    if method == 'td3':
        assert model.action_noise is not None and model.learning_rate == 1e-3
    if method == 'ddpg_pn':
        sizes = [m.out_features for m in model.actor.mu if isinstance(m, nn.Linear)]
        assert sizes == [64, 64, log.action_space.shape[0]] and model.action_noise is None


# --- adaptive parameter-space noise ---

def test_adaptive_param_noise_moves_the_std_towards_the_target_distance():
    n = gb.AdaptiveParamNoise(std=0.1, target=0.2, coef=1.01)
    assert n.adapt(0.5) == pytest.approx(0.1 / 1.01)     # too far: shrink
    assert n.adapt(0.1) == pytest.approx(0.1)            # too close: grow
    with pytest.raises(ValueError):
        n.adapt(float('nan'))
    assert n.std == pytest.approx(0.1)                   # a bad distance changes nothing
    with pytest.raises(ValueError):
        gb.AdaptiveParamNoise(std=0.1, target=0.2, coef=1.0)


def test_perturb_leaves_the_actor_alone_and_adapting_reaches_the_target():
    torch.manual_seed(0)
    actor = nn.Sequential(nn.Linear(17, 64), nn.ReLU(), nn.Linear(64, 64), nn.ReLU(), nn.Linear(64, 6), nn.Tanh())
    twin = nn.Sequential(nn.Linear(17, 64), nn.ReLU(), nn.Linear(64, 64), nn.ReLU(), nn.Linear(64, 6), nn.Tanh())
    before = [p.clone() for p in actor.parameters()]
    gen = torch.Generator().manual_seed(1)
    gb.perturb(actor, twin, 0.05, gen)
    assert all(torch.equal(a, b) for a, b in zip(before, actor.parameters()))
    diff = torch.cat([(t - a).ravel() for t, a in zip(twin.parameters(), actor.parameters())])
    assert diff.std().item() == pytest.approx(0.05, rel=0.05)
    obs = torch.randn(256, 17)
    noise = gb.AdaptiveParamNoise(std=0.01, target=0.2, coef=1.05)
    ds = []
    for _ in range(300):
        gb.perturb(actor, twin, noise.std, gen)
        d = gb.action_distance(actor, twin, obs)
        noise.adapt(d)
        ds.append(d)
    assert ds[0] < 0.1                                    # started far below the target
    assert np.mean(ds[-100:]) == pytest.approx(0.2, rel=0.25)


def test_param_noise_ddpg_explores_with_a_perturbed_actor_and_adapts():
    model, log, _ = gb.build_model('ddpg_pn', 'halfcheetah', 'HalfCheetah-v5', 0, 5)
    model.learning_starts = 200
    model.adapt_interval = 50
    model.learn(total_timesteps=500)
    assert len(model.noise_log) >= 5                      # every 50 steps after the warm-up
    assert model.param_noise.std != pytest.approx(0.1)
    assert model.n_perturbations == 3                     # re-drawn at the start of episodes 3, 4, 5
    obs = torch.as_tensor(model.replay_buffer.observations[450:460, 0])
    stored = model.replay_buffer.actions[450:460, 0]
    with torch.no_grad():
        clean = model.actor(obs).numpy()
    assert not np.allclose(stored, clean, atol=1e-3)      # exploration came from the perturbed copy
    assert np.all(np.abs(stored) <= 1.0)


# --- the report's metric ---

def ramp(top, reach, n, start=0.0):
    """Rewards rising linearly from ``start`` to ``top`` at episode ``reach``, flat after."""
    e = np.arange(1, n + 1)
    return start + (top - start) * np.minimum(e / reach, 1.0)


def step(top, at, n):
    """Rewards 0 up to episode ``at``, ``top`` after."""
    return np.where(np.arange(1, n + 1) > at, float(top), 0.0)


def test_metric_on_synthetic_curves():
    bench = bench_gym
    w = 100
    rewards = {'dlpg': [step(100, 300, 2000), step(100, 300, 2000)],
               'sac': [step(100, 700, 2000), step(100, 900, 2000)],
               'ppo': [ramp(50, 500, 3000)]}
    met = bench.level_metric(rewards, window=w)
    assert met['best_final'] == pytest.approx(100.0)
    assert met['level'] == pytest.approx(95.0)
    # the trailing mean over 100 holds 95 episodes of 100 at episode 300 + 95
    assert met['methods']['dlpg']['episodes_to_level'] == 395
    assert met['methods']['sac']['per_seed_episodes_to_level'] == [795, 995]
    assert met['methods']['sac']['episodes_to_level'] == 990          # seed mean: (100 + 90) / 2 at 900 + 90
    assert met['methods']['sac']['ratio'] == round(990 / 395, 2)
    ppo = met['methods']['ppo']
    assert ppo['episodes_to_level'] is None and ppo['ratio'] == f'>{3000 / 395:.2f}'
    assert ppo['best_running_mean'] == pytest.approx(50.0) and ppo['best_fraction_of_level'] == pytest.approx(50 / 95)
    assert met['best_baseline'] == {'method': 'sac', 'ratio': round(990 / 395, 2), 'unsettled_by': []}
    assert met['common_budget'] == 2000 and ppo['at_common_budget'] == pytest.approx(50.0)


def test_metric_bounds_when_no_baseline_reaches_and_seeds_are_cut_to_the_shortest():
    bench = bench_gym
    rewards = {'dlpg': [ramp(80, 400, 1500), ramp(80, 400, 1200)], 'sac': [ramp(40, 100, 1000)]}
    met = bench.level_metric(rewards, window=50)
    assert met['methods']['dlpg']['budget'] == 1200
    assert met['best_baseline']['method'] is None
    assert met['best_baseline']['ratio'].startswith('>')
    with pytest.raises(ValueError):
        bench.level_metric({'dlpg': [np.zeros(10)]}, window=50)


def test_metric_when_a_baseline_beats_dlpg():
    bench = bench_gym
    # DLPG plateaus at 70 after 300 episodes; the baseline reaches 90 after 500 in a shorter run
    rewards = {'dlpg': [step(70, 300, 3000)], 'sac': [step(90, 500, 1000)]}
    met = bench.level_metric(rewards, window=100)
    assert met['level'] == pytest.approx(85.5)
    assert met['methods']['dlpg']['episodes_to_level'] is None
    assert met['methods']['sac']['episodes_to_level'] == 595             # 95 of 100 episodes at 90
    assert met['methods']['sac']['ratio'] == f'<{595 / 3000:.2f}'         # DLPG needs more than its 3000
    assert met['best_baseline']['method'] == 'sac'
    # at DLPG's own level (66.5) both are timed: 395 for DLPG, 574 for the baseline (74 x 90 / 100 >= 66.5)
    assert met['ref_level'] == pytest.approx(66.5)
    assert met['methods']['dlpg']['episodes_to_ref_level'] == 395
    assert met['methods']['sac']['episodes_to_ref_level'] == 574
    assert met['best_baseline_ref_level']['ratio'] == round(574 / 395, 2)


def test_run_files_round_trip(tmp_path):
    bench = bench_gym
    path = bench.run_path(tmp_path, 'ant', 'ddpg_pn', 3, 4)
    bench.write_run(path, {'rewards': [1.0, -2.5, 3.25, 99.99999], 'steps': [100, 37, 100, 100], 'cpu_s': 2.0})
    run = bench.read_run(path)
    assert (run['task'], run['method'], run['seed'], run['episodes']) == ('ant', 'ddpg_pn', 3, 4)
    assert run['rewards'] == pytest.approx([1.0, -2.5, 3.25, 100.0], abs=1e-4)
    assert list(run['steps']) == [100, 37, 100, 100] and run['cpu_s'] == 2.0
    with pytest.raises(ValueError):
        bench.read_run(tmp_path / 'nonsense.csv.gz')


def test_bench_runs_sac_in_segments_and_writes_the_run_once_complete(tmp_path, capsys):
    bench = bench_gym
    state = tmp_path / 'state'
    assert bench.run_one('ant', 'sac', 1, 5, tmp_path, segment=3, state_root=state) is None
    assert 'paused at 3 of 5 episodes' in capsys.readouterr().out
    assert not (tmp_path / 'runs').exists() and (state / 'ant_sac_seed1_ep5' / 'model.zip').exists()
    path = bench.run_one('ant', 'sac', 1, 5, tmp_path, segment=3, state_root=state)
    run = bench.read_run(path)
    assert len(run['rewards']) == 5 and 'done' not in run
    assert not (state / 'ant_sac_seed1_ep5').exists()   # the learner's state goes once the run is written
    # PPO is not resumable: --segment leaves it a run in one piece.
    assert bench.run_one('ant', 'ppo', 1, 2, tmp_path, segment=1, state_root=state) is not None
