"""The MuJoCo comparison tasks: actuator mapping, sub-step PD tracking, the paper's rewards, the benchmark script."""
import json

import numpy as np
import pytest
import torch

from dlpg.grp import GRPSpace
from dlpg.trainer import load_config
from snapbot_bench import CONFIG, bench_gym
from snapbot_bench.gym_tasks import GymTask, TaskConfig, make_ppo_env

torch.set_num_threads(1)


def sine_path(task, period, amplitude=0.5, seed=0):
    space = GRPSpace(task.n_joints, 20, period, True, 0.083 * period)
    phase = np.random.default_rng(seed).uniform(0, 2 * np.pi, task.n_joints)
    u = amplitude * np.sin(2 * np.pi * space.times[None, :] / period + phase[:, None])
    return space.path(u, 0.5 * (task.lower + task.upper), 0.5 * (task.upper - task.lower))


def test_ant_trajectory_columns_drive_their_own_joints_by_name():
    task = GymTask(TaskConfig('Ant-v5'))
    m = task.model
    assert task.joint_names == tuple(f'{p}_{i}' for i in range(1, 5) for p in ('hip', 'ankle'))
    for j, name in enumerate(task.joint_names):
        assert m.joint(int(m.actuator_trnid[task.actuator_of[j], 0])).name == name
    assert list(task.actuator_of) != list(range(8))   # Ant-v5's actuator order differs


@pytest.mark.parametrize('env_id, period', [('HalfCheetah-v5', 1 / 3), ('Ant-v5', 0.5)])
def test_pd_at_every_substep_tracks_the_gait_and_reward_terms_add_up(env_id, period):
    task = GymTask(TaskConfig(env_id))
    res = task.rollout(sine_path(task, period))
    assert res.info['steps'] == 100                         # 5 s at 20 Hz, no fall
    assert res.info['tracking_error'] < 0.15                 # rad, mean over joints and sub-steps (soft gains)
    terms = [k for k in ('forward', 'ctrl', 'heading', 'contact', 'survive') if k in res.info]
    assert res.reward == pytest.approx(sum(res.info[k] for k in terms))
    assert res.info['forward'] <= 100.0 + 1e-9               # min(x_d / dt, 1) per step
    if env_id == 'Ant-v5':
        assert res.info['survive'] == 100.0
        assert res.info['contact'] < 0.0                     # cfrc_ext is filled in (mj_rnePostConstraint)
    # holding the home pose earns about nothing but the survive bonus
    still = task.rollout(GRPSpace(task.n_joints, 20, period, True, 0.03).path(
        np.zeros((task.n_joints, 19)), 0.5 * (task.lower + task.upper), 0.5 * (task.upper - task.lower)))
    assert abs(still.info['forward']) < 15.0


@pytest.mark.parametrize('env_id, period', [('HalfCheetah-v5', 1 / 3), ('Ant-v5', 0.5)])
def test_stiff_pd_tracks_only_when_run_at_every_substep(env_id, period):
    errors = {}
    for sub in (True, False):
        task = GymTask(TaskConfig(env_id, kp=10.0, kd=0.15, substep_control=sub))
        errors[sub] = task.rollout(sine_path(task, period)).info['tracking_error']
    assert errors[True] < 0.08 and errors[False] > 2.0 * errors[True]


def test_ppo_env_uses_the_paper_reward_and_5_s_episodes():
    env = make_ppo_env('HalfCheetah-v5')
    env.reset(seed=0)
    n, total, done = 0, 0.0, False
    while not done:
        _, r, term, trunc, _ = env.step(np.full(6, 0.5))
        assert r <= 1.0 + 1e-9 - 0.1 * 6 * 0.25 + 1e-6
        total += r
        n += 1
        done = term or trunc
    assert n == 100


def test_bench_gym_quick_path_runs_and_reports(tmp_path):
    bench = bench_gym
    methods = ['dlpg', 'reinforce', 'ppo', 'ddpg_pn']
    summary = bench.main(['--quick', '--tasks', 'halfcheetah', 'ant', '--episodes', '20', '--methods', *methods,
                          '--rollouts-per-update', '10', '--window', '10', '--out', str(tmp_path)])
    for task in ('halfcheetah', 'ant'):
        assert set(summary[task]['methods']) == set(methods)
        assert (tmp_path / f'dlpg_bench_{task}.png').stat().st_size > 1000
        for method in methods:
            run = bench.read_run(tmp_path / 'runs' / f'{task}_{method}_seed0_ep20.csv.gz')
            assert len(run['rewards']) == 20 and np.all(np.isfinite(run['rewards']))
            assert run['cpu_s'] > 0 and np.all((run['steps'] >= 1) & (run['steps'] <= 100))
        assert summary['halfcheetah']['methods']['dlpg']['env_steps_per_episode'] == 100
        first = np.mean([bench.read_run(tmp_path / 'runs' / f'{task}_dlpg_seed0_ep20.csv.gz')['rewards'][:10]], 0)
        ep = summary[task]['methods']['dlpg']['earliest_possible']
        assert ep['first_batch'] == 10 and ep['first_batch_mean'] == pytest.approx(first.mean())
        assert ep['episode'] == bench.earliest_possible(first, bench.REWARD_CAP[task], summary[task]['level'], 10)
    text = (tmp_path / 'summary.txt').read_text()
    assert 'level (95 %)' in text and 'running mean over 10 episodes' in text
    # the report alone, from the files, gives the same numbers
    again = bench.main(['--report', '--window', '10', '--out', str(tmp_path)])
    assert json.dumps(again, sort_keys=True) == json.dumps(summary, sort_keys=True)


def test_bench_gym_variant_settings_run_as_a_tagged_row_beside_the_default(tmp_path):
    bench = bench_gym
    common = ['--tasks', 'halfcheetah', '--episodes', '20', '--methods', 'dlpg', '--seeds', '5',
              '--rollouts-per-update', '10', '--window', '10', '--out', str(tmp_path)]
    bench.main(common + ['--no-report'])
    summary = bench.main(common + ['--set', 'noise_min=0.02', '--set', 'task.kp=1.5', '--set', 'noise_decay=0.8',
                                   '--tag', 'quiet'])
    runs = tmp_path / 'runs'
    default, variant = (bench.read_run(runs / f'halfcheetah_{m}_seed5_ep20.csv.gz') for m in ('dlpg', 'dlpg-quiet'))
    assert variant['method'] == 'dlpg-quiet' and variant['seed'] == 5 and len(variant['rewards']) == 20
    assert variant['config']['noise_min'] == 0.02 and variant['config']['noise_decay'] == 0.8
    assert variant['gains'][0] == 1.5 and variant['sets'] == {'noise_min': 0.02, 'task.kp': 1.5, 'noise_decay': 0.8}
    assert default['config']['noise_min'] == 0.05 and default['sets'] == {}
    # the band decays by the variant's own schedule: 0.2 x 0.8 per update
    assert [h['noise_std'] for h in variant['history']] == pytest.approx([0.2, 0.16])
    met = summary['halfcheetah']['methods']
    assert list(met) == ['dlpg', 'dlpg-quiet']
    assert 'best_baseline' in met['dlpg-quiet']        # a variant is DLPG, never a baseline
    assert summary['halfcheetah']['best_baseline'] is None
    assert 'DLPG (quiet)' in (tmp_path / 'summary.md').read_text()


def test_every_method_s_run_file_name_reads_back():
    bench = bench_gym
    for method in bench.METHODS:  # td3's digit once made its runs unreadable by --report
        for key in (method, f'{method}-quiet2'):
            m = bench.RUN_RE.match(f'ant_{key}_seed3_ep40.csv.gz')
            assert m and (m['task'], m['method'], m['seed'], m['episodes']) == ('ant', key, '3', '40'), key


def test_bench_gym_reports_the_longest_runs_of_a_method_beside_its_seeds_cut_to_the_shortest(tmp_path):
    bench = bench_gym
    common = ['--tasks', 'halfcheetah', '--methods', 'dlpg', '--rollouts-per-update', '10', '--window', '10',
              '--out', str(tmp_path)]
    bench.main(common + ['--seeds', '0', '--episodes', '20', '--no-report'])
    summary = bench.main(common + ['--seeds', '1', '--episodes', '30'])
    met = summary['halfcheetah']['methods']
    assert list(met) == ['dlpg', 'dlpg-30 ep']
    assert (met['dlpg']['seeds'], met['dlpg']['budget']) == (2, 20)
    assert (met['dlpg-30 ep']['seeds'], met['dlpg-30 ep']['budget'], met['dlpg-30 ep']['seed_ids']) == (1, 30, [1])
    assert 'DLPG (30 ep)' in (tmp_path / 'summary.md').read_text()


def test_bench_gym_refuses_settings_that_could_pass_for_another_run(tmp_path):
    bench = bench_gym
    common = ['--tasks', 'halfcheetah', '--episodes', '20', '--methods', 'dlpg', '--seeds', '5',
              '--rollouts-per-update', '10', '--out', str(tmp_path), '--no-report']
    for bad in (['--set', 'noise_min=0.02'],                          # no tag: would look like the default
                ['--set', 'no_such_setting=1', '--tag', 'x'],
                ['--set', 'task.env_id=Ant-v5', '--tag', 'x'],
                ['--set', 'noise_min', '--tag', 'x'],
                ['--set', 'noise_min=0.02', '--tag', 'Bad_Tag'],
                ['--methods', 'sac', '--set', 'noise_min=0.02', '--tag', 'x']):
        with pytest.raises(SystemExit):
            bench.main(common + bad)
    assert not (tmp_path / 'runs').exists()                           # refused before anything ran
    bench.main(common + ['--set', 'noise_min=0.02', '--tag', 'low'])
    with pytest.raises(ValueError, match='exists with settings'):     # same tag, other settings
        bench.main(common + ['--set', 'noise_min=0.03', '--tag', 'low'])
    bench.main(common + ['--set', 'noise_min=0.02', '--tag', 'low'])  # same settings: reused
    assert sorted(p.name for p in (tmp_path / 'runs').iterdir()) == ['halfcheetah_dlpg-low_seed5_ep20.csv.gz',
                                                                       'halfcheetah_dlpg-low_seed5_ep20.json']


def test_a_rollout_reports_the_start_state_it_could_not_choose():
    for env_id, dims in (('HalfCheetah-v5', 8 + 9), ('Ant-v5', 13 + 14)):
        task = GymTask(TaskConfig(env_id, episode_seconds=0.5))
        path = sine_path(task, 0.5)
        runs = []
        for seed in (3, 3, 4):
            task.env.reset(seed=seed)            # the rollout's own reset then draws from this stream
            runs.append(task(path))
        a, b, c = (r.covariates for r in runs)
        assert a.shape == (dims,) and np.abs(a).max() > 0
        np.testing.assert_array_equal(a, b)
        assert runs[0].reward == runs[1].reward
        assert not np.allclose(a, c)


def test_earliest_possible_episode_to_the_level_counts_the_first_batch_as_played():
    bench = bench_gym
    # window 100: at episode n the window holds 150 - n first-batch episodes at -50, the rest at 100
    assert bench.earliest_possible(np.full(50, -50.0), 100.0, 85.9) == 141
    assert bench.earliest_possible(np.full(50, 100.0), 100.0, 85.9) == 100   # a perfect first batch
    assert bench.earliest_possible(np.full(50, -50.0), 80.0, 85.9) is None   # the cap is below the level
    # a first batch longer than the window: the level only once it has left the window
    assert bench.earliest_possible(np.full(120, 0.0), 100.0, 99.0, window=100) == 219


def test_the_gym_configs_are_the_papers_mujoco_networks():
    for name in ('gym_halfcheetah.yaml', 'gym_ant.yaml'):
        g = load_config(CONFIG / name)
        assert g.hidden == (128, 128) and g.activation == 'softplus' and g.n_anchors == 20


@pytest.mark.parametrize('name', ['gym_halfcheetah.yaml', 'gym_ant.yaml'])
def test_the_gym_configs_state_every_setting(name):
    """Nothing falls back on DLPGConfig's code defaults or dlpg.yaml silently."""
    import dataclasses

    import yaml

    from dlpg.trainer import DLPGConfig
    stated = yaml.safe_load((CONFIG / name).read_text())['dlpg']
    assert set(stated) == {f.name for f in dataclasses.fields(DLPGConfig)}
