#!/usr/bin/env python3
"""The paper's simulated comparison (section IV-A, Fig. 3): DLPG vs REINFORCE-GRP vs PPO.

gymnasium HalfCheetah-v5 and Ant-v5, 5 s episodes at 20 Hz, the paper's
rewards (dlpg_learner.gym_tasks), 20 anchors a joint over a 1/3 s and 1/2 s
period tracked by a PD at every physics sub-step, 50 and 100 episodes per
update; PPO (stable-baselines3, the paper's network sizes) on the same
reward and episode. Every run is saved as JSON under OUT/runs, so runs can be
added later (other seeds, longer budgets) and ``--report`` redraws.

  python scripts/bench_gym.py --quick                  # a few minutes
  nice -n 10 python scripts/bench_gym.py               # the full run, 4 seeds (see docs/dlpg.md)
  python scripts/bench_gym.py --report [--quick]       # tables and plots from saved runs

Prints, per task, the episodes each method needs for its seed-averaged
learning curve to reach 95 % of the best final reward, and the ratios to DLPG.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

os.environ.setdefault('MPLBACKEND', 'Agg')
ROOT = Path(__file__).resolve().parents[1]
TASKS = {'halfcheetah': 'HalfCheetah-v5', 'ant': 'Ant-v5'}
METHODS = ('dlpg', 'reinforce', 'ppo')
FULL_EPISODES = {'halfcheetah': 3000, 'ant': 3000}
QUICK_EPISODES = {'halfcheetah': 300, 'ant': 300}


def run_trajectory_method(task: str, method: str, seed: int, episodes: int,
                          rollouts_per_update: int | None = None) -> dict:
    """DLPG or REINFORCE-GRP through the Trainer, with the gym rollout plugged in."""
    import torch

    from dlpg_learner.gym_tasks import GymTask, TaskConfig
    from dlpg_learner.trainer import Trainer, config_dir, load_config
    torch.set_num_threads(1)
    over = {'algorithm': method, 'seed': seed}
    if rollouts_per_update:
        over['rollouts_per_update'] = rollouts_per_update
    cfg = load_config(config_dir() / f'gym_{task}.yaml', **over)
    gym_task = GymTask(TaskConfig(TASKS[task]), seed=seed)
    trainer = Trainer(cfg, gym_task, lower=gym_task.lower, upper=gym_task.upper)
    t0 = time.time()
    trainer.run(episodes)
    return {'rewards': [e['reward'] for e in trainer.episodes], 'block': cfg.rollouts_per_update,
            'wall_s': time.time() - t0, 'config': asdict(cfg), 'history': trainer.history,
            'gains': [gym_task.kp, gym_task.kd]}


def run_ppo(task: str, seed: int, episodes: int, block: int) -> dict:
    """SB3 PPO, the paper's layer sizes (obs*5, geometric mean with the output), defaults otherwise."""
    import torch
    from stable_baselines3 import PPO

    from dlpg_learner.gym_tasks import make_ppo_env
    torch.set_num_threads(1)
    import gymnasium as gym
    returns: list[float] = []

    class EpisodeLog(gym.Wrapper):
        """Collects each finished episode's return (the paper's reward)."""

        def reset(self, **kw):
            self.ret = 0.0
            return self.env.reset(**kw)

        def step(self, action):
            obs, r, term, trunc, info = self.env.step(action)
            self.ret += r
            if term or trunc:
                returns.append(self.ret)
            return obs, r, term, trunc, info
    base = make_ppo_env(TASKS[task])
    env = EpisodeLog(base)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    h1 = 5 * obs_dim
    arch = {'pi': [h1, int(round(math.sqrt(h1 * act_dim)))], 'vf': [h1, int(round(math.sqrt(h1)))]}
    total_steps = episodes * base.max_steps
    n_steps = min(2048, max(64, total_steps // 4 // 64 * 64))
    model = PPO('MlpPolicy', env, seed=seed, n_steps=n_steps, batch_size=min(64, n_steps),
                policy_kwargs={'net_arch': arch}, verbose=0, device='cpu')
    t0 = time.time()
    model.learn(total_timesteps=total_steps + base.max_steps)  # slack: episodes can end early (Ant)
    while len(returns) < episodes:  # make sure the budget in episodes is met exactly
        model.learn(total_timesteps=n_steps, reset_num_timesteps=False)
    return {'rewards': returns[:episodes], 'block': block, 'wall_s': time.time() - t0,
            'config': {'net_arch': arch, 'n_steps': n_steps}}


def run_one(task, method, seed, episodes, out: Path, rollouts_per_update=None) -> Path:
    path = out / 'runs' / f'{task}_{method}_seed{seed}_ep{episodes}.json'
    if path.exists():
        print(f'[bench] {path.name} exists, reusing', flush=True)
        return path
    print(f'[bench] {task} {method} seed {seed}: {episodes} episodes ...', flush=True)
    if method == 'ppo':
        from dlpg_learner.trainer import config_dir, load_config
        block = rollouts_per_update or load_config(config_dir() / f'gym_{task}.yaml').rollouts_per_update
        res = run_ppo(task, seed, episodes, block)
    else:
        res = run_trajectory_method(task, method, seed, episodes, rollouts_per_update)
    res.update(task=task, method=method, seed=seed, episodes=episodes)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix('.tmp')
    tmp.write_text(json.dumps(res))
    os.replace(tmp, path)
    last = np.mean(res['rewards'][-res['block']:])
    print(f'[bench]   done in {res["wall_s"]:.0f} s, last block mean reward {last:.1f}', flush=True)
    return path


def curves(runs: list[dict]) -> dict:
    """Per method: x (episodes at each block's end) and the per-seed block-mean rewards."""
    by = {}
    for r in runs:
        b = r['block']
        rew = np.asarray(r['rewards'], float)
        n = len(rew) // b
        by.setdefault(r['method'], []).append(rew[:n * b].reshape(n, b).mean(1))
    out = {}
    for m, cs in by.items():
        n = min(len(c) for c in cs)
        b = next(r['block'] for r in runs if r['method'] == m)
        out[m] = {'x': b * np.arange(1, n + 1), 'y': np.stack([c[:n] for c in cs])}
    return out


def episodes_to(x, y_mean, threshold):
    hit = np.flatnonzero(y_mean >= threshold)
    return int(x[hit[0]]) if hit.size else None


def report(out: Path, docs: Path | None = None) -> dict:
    runs = [json.loads(p.read_text()) for p in sorted((out / 'runs').glob('*.json'))]
    summary = {}
    lines = []
    for task in TASKS:
        tr = [r for r in runs if r['task'] == task]
        if not tr:
            continue
        # use the largest budget run for each (method, seed)
        best = {}
        for r in tr:
            k = (r['method'], r['seed'])
            if k not in best or r['episodes'] > best[k]['episodes']:
                best[k] = r
        gains = {tuple(r['gains']) for r in best.values() if 'gains' in r}
        if len(gains) > 1:
            lines.append(f'WARNING {task}: runs with different PD gains {sorted(gains)}')
        cv = curves(list(best.values()))
        # final reward: mean of the last 10 % of blocks (at least 1), averaged over seeds
        finals = {m: float(c['y'].mean(0)[-max(1, len(c['x']) // 10):].mean()) for m, c in cv.items()}
        best_final = max(finals.values())
        # The paper's "95 % of the maximum reward"; for a negative best, 5 % of its size below it.
        threshold = best_final - 0.05 * abs(best_final)
        # A second reading, less sensitive to constant offsets (Ant's survive bonus):
        # 95 % of the way from the first block's mean (over methods) to the best final.
        start = float(np.mean([c['y'][:, 0].mean() for c in cv.values()]))
        threshold_range = start + 0.95 * (best_final - start)
        res = {}
        for m, c in cv.items():
            mean = c['y'].mean(0)
            tail = max(1, len(c['x']) // 10)
            res[m] = {'episodes_to_95': episodes_to(c['x'], mean, threshold),
                      'episodes_to_95_range': episodes_to(c['x'], mean, threshold_range),
                      'final': finals[m], 'budget': int(c['x'][-1]),
                      'seeds': sorted(s for (mm, s) in best if mm == m),
                      'per_seed_episodes_to_95': [episodes_to(c['x'], y, threshold) for y in c['y']],
                      'final_std_over_seeds': float(c['y'][:, -tail:].mean(1).std())}
        for key in ('episodes_to_95', 'episodes_to_95_range'):
            d = res.get('dlpg', {}).get(key)
            for m, v in res.items():
                e = v[key]
                if m == 'dlpg' or d is None:
                    v['ratio_' + key] = None
                elif e is None:
                    v['ratio_' + key] = f'>{v["budget"] / d:.2f}'   # not reached: a lower bound
                else:
                    v['ratio_' + key] = round(e / d, 2)
        # Matched level: 95 % of each baseline's own final reward (reached by the baseline
        # within its budget by construction); how many episodes DLPG needs for the same level.
        if 'dlpg' in cv:
            dm = cv['dlpg']['y'].mean(0)
            for m, v in res.items():
                if m == 'dlpg':
                    continue
                fm = v['final']
                level = fm - 0.05 * abs(fm)
                e_m = episodes_to(cv[m]['x'], cv[m]['y'].mean(0), level)
                e_d = episodes_to(cv['dlpg']['x'], dm, level)
                v['matched_level'] = {'level': level, 'episodes': e_m, 'dlpg_episodes': e_d,
                                      'ratio': round(e_m / e_d, 2) if e_m and e_d else None}
        summary[task] = {'best_final': best_final, 'threshold': threshold, 'start': start,
                         'pd_gains': sorted(gains),
                         'threshold_range': threshold_range, 'methods': res}
        lines.append(f'{TASKS[task]}: best final reward {best_final:.1f}; 95 % threshold {threshold:.1f} '
                     f'(range reading, from the start {start:.1f}: {threshold_range:.1f})')
        for m, v in res.items():
            def fmt(e):
                return str(e) if e is not None else f'not reached in {v["budget"]}'
            lines.append(f'  {m:10s} final {v["final"]:7.1f} +- {v["final_std_over_seeds"]:.1f} (seeds {v["seeds"]}); '
                         f'episodes to 95 %: {fmt(v["episodes_to_95"])} (per seed {v["per_seed_episodes_to_95"]}), '
                         f'x DLPG: {v["ratio_episodes_to_95"]}; range reading: {fmt(v["episodes_to_95_range"])}, '
                         f'x DLPG: {v["ratio_episodes_to_95_range"]}')
            if 'matched_level' in v:
                ml = v['matched_level']
                lines.append(f'  {"":10s} 95 % of its own final ({ml["level"]:.1f}): {m} {ml["episodes"]}, '
                             f'DLPG {ml["dlpg_episodes"]} episodes, ratio {ml["ratio"]}')
        _plot(task, cv, threshold, (docs or out) / f'dlpg_bench_{task}.png')
    text = '\n'.join(lines)
    print(text, flush=True)
    (out / 'summary.json').write_text(json.dumps(summary, indent=1))
    (out / 'summary.txt').write_text(text + '\n')
    return summary


def _plot(task, cv, threshold, path: Path):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    colors = {'dlpg': 'tab:red', 'reinforce': 'tab:green', 'ppo': 'tab:blue'}
    for m, c in cv.items():
        mu, sd = c['y'].mean(0), c['y'].std(0)
        ax.plot(c['x'], mu, color=colors.get(m), label=f'{m.upper()} ({c["y"].shape[0]} seeds)')
        ax.fill_between(c['x'], mu - sd, mu + sd, color=colors.get(m), alpha=0.2)
    ax.axhline(threshold, color='gray', ls='--', lw=0.8, label='95 % of best final')
    ax.set_xlabel('episodes')
    ax.set_ylabel('sum of rewards per 5 s episode')
    ax.set_title(f'{TASKS[task]} (paper reward), mean +- std over seeds')
    ax.legend(loc='lower right', fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--quick', action='store_true', help='1 seed, 300 episodes a task')
    ap.add_argument('--tasks', nargs='+', default=list(TASKS), choices=list(TASKS))
    ap.add_argument('--methods', nargs='+', default=list(METHODS), choices=METHODS)
    ap.add_argument('--seeds', nargs='+', type=int, default=None)
    ap.add_argument('--episodes', type=int, default=None, help='episodes per run (all tasks)')
    ap.add_argument('--rollouts-per-update', type=int, default=None, help='override (smoke tests)')
    ap.add_argument('--out', type=Path, default=None,
                    help='run directory (default docs/bench_gym/full, or docs/bench_gym/quick with --quick)')
    ap.add_argument('--plots', type=Path, default=None, help='where the PNGs go (default: --out)')
    ap.add_argument('--report', action='store_true', help='only tabulate and plot saved runs')
    a = ap.parse_args(argv)
    seeds = a.seeds if a.seeds is not None else ([0] if a.quick else [0, 1, 2, 3])
    if a.out is None:
        a.out = ROOT / 'docs' / 'bench_gym' / ('quick' if a.quick else 'full')
    if not a.report:
        # Seeds outermost: a run stopped early still holds whole seeds of every method.
        for seed in seeds:
            for task in a.tasks:
                n = a.episodes or (QUICK_EPISODES if a.quick else FULL_EPISODES)[task]
                for method in a.methods:
                    run_one(task, method, seed, n, a.out, a.rollouts_per_update)
    return report(a.out, a.plots)


if __name__ == '__main__':
    main(sys.argv[1:])
