#!/usr/bin/env python3
"""The paper's simulated comparison (section IV-A, Fig. 3): DLPG against REINFORCE-GRP and step-based baselines.

gymnasium HalfCheetah-v5 and Ant-v5, 5 s episodes at 20 Hz, the paper's
rewards (snapbot_bench.gym_tasks), for every method. DLPG and REINFORCE-GRP
track GRP paths with a PD at every physics sub-step; PPO (SB3 defaults, the
paper's sizes), PPO and SAC with rl-baselines3-zoo's tuned settings, TD3, and
the paper's DDPG with parameter-space noise act at 20 Hz
(snapbot_bench.gym_baselines). Every episode a method runs counts, exploration
and warm-up included.

Each run's raw data is committed: OUT/runs/TASK_METHOD_seedS_epN.csv.gz
(episode, reward, steps: every episode) and a .json beside it (settings, CPU
time). ``--report`` recomputes every table and plot from those files alone.

DLPG or REINFORCE with other settings than the task's config file (tuning,
a variant): ``--set KEY=VALUE`` (a DLPGConfig field, or ``task.FIELD`` of
gym_tasks.TaskConfig, e.g. ``task.kp``) needs ``--tag NAME``; the runs are
TASK_METHOD-NAME_seedS_epN, a row of their own beside the default's.

  scripts/bench.sh bench_gym --quick                          # a few minutes, into runs/bench_quick
  nice -n 10 scripts/bench.sh bench_gym --tasks ant --methods sac --seeds 0 --episodes 1000
  scripts/bench.sh bench_gym --report                         # tables and plots from saved runs
  scripts/bench.sh bench_gym --methods dlpg --set kl_weight=0.05 --tag kl05 --seeds 100 --out /tmp/tune

The metric (``level_metric``): a run's curve is the running mean of its last
WINDOW episodes; a method's curve the mean of its seeds' curves; the level is
95 % of the largest final reward over all methods (final = mean over the
last 10 % of a run's episodes, averaged over seeds); a method's episodes to
the level are the first episode at which its curve reaches it.
"""
from __future__ import annotations

import argparse
import csv
import gzip
import io
import json
import os
import re
import shutil
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

os.environ.setdefault('MPLBACKEND', 'Agg')
from snapbot_bench import ROOT  # noqa: E402

TASKS = {'halfcheetah': 'HalfCheetah-v5', 'ant': 'Ant-v5'}
METHODS = ('dlpg', 'reinforce', 'ppo', 'ppo_zoo', 'sac', 'td3', 'ddpg_pn')
TRAJECTORY_METHODS = ('dlpg', 'reinforce')
LABELS = {'dlpg': 'DLPG', 'reinforce': 'REINFORCE-GRP', 'ppo': 'PPO (SB3 defaults)', 'ppo_zoo': 'PPO (zoo)',
          'sac': 'SAC (zoo)', 'td3': 'TD3 (zoo)', 'ddpg_pn': 'DDPG + param. noise'}
COLORS = {'dlpg': 'tab:red', 'reinforce': 'tab:green', 'ppo': 'tab:blue', 'ppo_zoo': 'tab:cyan',
          'sac': 'tab:purple', 'td3': 'tab:orange', 'ddpg_pn': 'tab:brown'}
FULL_EPISODES = {'halfcheetah': 3000, 'ant': 3000}
QUICK_EPISODES = {'halfcheetah': 300, 'ant': 300}
WINDOW = 100          # running-mean window in episodes (DLPG's Ant update; two HalfCheetah updates)
LEVEL = 0.95          # fraction of the best final reward
FINAL_FRACTION = 0.1  # final reward: mean over this last fraction of a run's episodes
RUN_RE = re.compile(r'^(?P<task>[a-z]+)_(?P<method>[a-z0-9_]+?(?:-[a-z0-9]+)?)_seed(?P<seed>\d+)_ep(?P<episodes>\d+)'
                    r'\.csv\.gz$')
TAG_RE = re.compile(r'^[a-z0-9]+$')
#: The most one episode can score under the paper's rewards (gym_tasks.PaperReward), 100 steps:
#: the forward term is at most 1 a step, Ant's survival bonus 1, every other term at most 0.
REWARD_CAP = {'halfcheetah': 100.0, 'ant': 200.0}
VARIANT_COLORS = ('tab:pink', 'tab:olive', 'tab:gray', 'gold', 'black')


def base_method(key: str) -> str:
    """'dlpg-kl05' -> 'dlpg': a tagged run's method."""
    return key.split('-', 1)[0]


def label(key: str) -> str:
    base, _, tag = key.partition('-')
    return f'{LABELS[base]} ({tag})' if tag else LABELS[base]


def parse_sets(items: list[str] | None) -> dict:
    """['kl_weight=0.05', 'task.kp=1.5'] -> {'kl_weight': 0.05, 'task.kp': 1.5} (values read as YAML).

    Keys are checked here, before any run: a DLPGConfig field or task.FIELD of TaskConfig."""
    import dataclasses

    from dlpg.trainer import DLPGConfig
    from snapbot_bench.gym_tasks import TaskConfig
    from snapbot_ros.settings import parse_overrides
    known = {f.name for f in dataclasses.fields(DLPGConfig)} - {'seed', 'algorithm'}
    task_known = {f.name for f in dataclasses.fields(TaskConfig)} - {'env_id'}
    out = parse_overrides(items, '--set')
    for key in out:
        if not (key in known or (key.startswith('task.') and key[5:] in task_known)):
            raise ValueError(f'--set {key}: not a DLPG setting (one of {sorted(known)}) '
                             f'nor task.FIELD (one of {sorted(task_known)})')
    return out


# --- running methods ---

def task_configs(task: str, sets: dict, **over):
    """(DLPGConfig, gym_tasks.TaskConfig) of a run on ``task``: its config file with ``sets``'s
    DLPG fields and then ``over`` on top, and ``sets``'s task.FIELD settings."""
    from dlpg.trainer import load_config
    from snapbot_bench import CONFIG
    from snapbot_bench.gym_tasks import TaskConfig
    dlpg = {k: v for k, v in sets.items() if not k.startswith('task.')}
    cfg = load_config(CONFIG / f'gym_{task}.yaml', **{**dlpg, **over})
    return cfg, TaskConfig(TASKS[task], **{k[5:]: v for k, v in sets.items() if k.startswith('task.')})


def run_trajectory_method(task: str, method: str, seed: int, episodes: int,
                          rollouts_per_update: int | None = None, sets: dict | None = None) -> dict:
    """DLPG or REINFORCE-GRP through the Trainer, with the gym rollout plugged in.

    ``sets``: settings over the task's config file (``parse_sets``)."""
    import torch

    from dlpg.trainer import Trainer
    from snapbot_bench.gym_tasks import GymTask
    torch.set_num_threads(1)
    sets = dict(sets or {})
    over = {'algorithm': method, 'seed': seed}
    if rollouts_per_update:
        over['rollouts_per_update'] = rollouts_per_update
    cfg, task_cfg = task_configs(task, sets, **over)
    gym_task = GymTask(task_cfg, seed=seed)
    steps: list[int] = []

    def rollout(path, context):
        res = gym_task(path, context)
        steps.append(res.info['steps'])
        return res
    trainer = Trainer(cfg, rollout, lower=gym_task.lower, upper=gym_task.upper)
    t0, c0 = time.time(), time.process_time()
    trainer.run(episodes)
    return {'rewards': [e['reward'] for e in trainer.episodes], 'steps': steps,
            'wall_s': time.time() - t0, 'cpu_s': time.process_time() - c0,
            'config': asdict(cfg), 'history': trainer.history, 'gains': [gym_task.kp, gym_task.kd],
            'sets': sets}


def run_path(out: Path, task: str, method: str, seed: int, episodes: int) -> Path:
    return out / 'runs' / f'{task}_{method}_seed{seed}_ep{episodes}.csv.gz'


def write_run(path: Path, res: dict) -> None:
    """Rewards (4 decimals) and lengths of every episode as gzip CSV; everything else in a JSON beside it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator='\n')
    w.writerow(['episode', 'reward', 'steps'])
    for i, (r, s) in enumerate(zip(res['rewards'], res['steps'], strict=True)):
        w.writerow([i + 1, f'{r:.4f}', s])
    meta = {k: v for k, v in res.items() if k not in ('rewards', 'steps')}
    meta_path = path.with_name(path.name.replace('.csv.gz', '.json'))
    for p, data in ((meta_path, json.dumps(meta, indent=1, default=str).encode()),
                    (path, gzip.compress(buf.getvalue().encode(), mtime=0))):
        tmp = p.with_name(p.name + '.tmp')
        tmp.write_bytes(data)
        os.replace(tmp, p)


def read_run(path: Path) -> dict:
    m = RUN_RE.match(path.name)
    if m is None:
        raise ValueError(f'{path.name}: not a run file name (TASK_METHOD_seedS_epN.csv.gz)')
    rows = list(csv.DictReader(io.StringIO(gzip.decompress(path.read_bytes()).decode())))
    meta_path = path.with_name(path.name.replace('.csv.gz', '.json'))
    meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
    return {**meta, 'task': m['task'], 'method': m['method'], 'seed': int(m['seed']),
            'episodes': int(m['episodes']), 'rewards': np.array([float(r['reward']) for r in rows]),
            'steps': np.array([int(r['steps']) for r in rows])}


def run_one(task, method, seed, episodes, out: Path, rollouts_per_update=None, sets: dict | None = None,
            tag: str = '', segment: int | None = None, state_root: Path | None = None) -> Path | None:
    """One run into its files; an existing run is reused only if it ran with the same ``sets``.

    With ``segment`` (SAC and TD3, gym_baselines.RESUMABLE), at most that many
    more episodes now: the run pauses into state_root/NAME and the same call
    goes on from there; None until the run is complete."""
    sets = dict(sets or {})
    if sets and not tag:
        raise ValueError('settings other than the config file (--set) need a --tag: the run must not pass '
                         'for the default setting')
    if tag and not TAG_RE.match(tag):
        raise ValueError(f'tag {tag!r}: lower-case letters and digits only')
    if sets and method not in TRAJECTORY_METHODS:
        raise ValueError(f'--set applies to {TRAJECTORY_METHODS}, not {method}')
    key = f'{method}-{tag}' if tag else method
    path = run_path(out, task, key, seed, episodes)
    if path.exists():
        meta_path = path.with_name(path.name.replace('.csv.gz', '.json'))
        old = json.loads(meta_path.read_text()).get('sets', {}) if meta_path.exists() else {}
        if old != sets:
            raise ValueError(f'{path.name} exists with settings {old}, not {sets}: use another --tag')
        print(f'[bench] {path.name} exists, reusing', flush=True)
        return path
    print(f'[bench] {task} {key} seed {seed}: {episodes} episodes ...', flush=True)
    if method in TRAJECTORY_METHODS:
        res = run_trajectory_method(task, method, seed, episodes, rollouts_per_update, sets)
    else:
        from snapbot_bench.gym_baselines import RESUMABLE, run_baseline
        state = None
        if segment is not None and method in RESUMABLE:
            state = (state_root or ROOT / 'runs' / 'bench_state') / path.name.replace('.csv.gz', '')
        res = run_baseline(method, task, TASKS[task], seed, episodes, state, segment if state else None)
        if not res.pop('done'):
            print(f'[bench]   paused at {len(res["rewards"])} of {episodes} episodes ({res["cpu_s"]:.0f} CPU s so '
                  f'far; state in {state}): the same command goes on', flush=True)
            return None
        if state is not None:
            shutil.rmtree(state, ignore_errors=True)
    res.update(task=task, method=key, seed=seed, episodes=episodes)
    if len(res['rewards']) != episodes:
        raise RuntimeError(f'{path.name}: {len(res["rewards"])} episodes recorded, {episodes} asked for')
    write_run(path, res)
    steps = int(np.sum(res['steps']))
    print(f'[bench]   done: {res["cpu_s"]:.0f} CPU s ({res["wall_s"]:.0f} s wall), {steps} env steps, '
          f'{episodes / res["cpu_s"]:.2f} episodes/CPU s, last {WINDOW} mean {np.mean(res["rewards"][-WINDOW:]):.1f}',
          flush=True)
    return path


# --- the metric ---

def running_mean(x: np.ndarray, window: int = WINDOW) -> np.ndarray:
    """Mean of the trailing ``window`` episodes, defined from episode ``window`` on: len(x) - window + 1 values."""
    x = np.asarray(x, float)
    if len(x) < window:
        return np.zeros(0)
    c = np.concatenate([[0.0], np.cumsum(x)])
    return (c[window:] - c[:-window]) / window


def final_reward(x: np.ndarray, fraction: float = FINAL_FRACTION, window: int = WINDOW) -> float:
    """Mean over the last ``fraction`` of a run's episodes (at least ``window``, at most all)."""
    x = np.asarray(x, float)
    n = min(len(x), max(window, int(round(fraction * len(x)))))
    return float(x[-n:].mean())


def first_reach(curve: np.ndarray, level: float, window: int = WINDOW) -> int | None:
    """Episode (1-based) at which a running-mean curve first reaches ``level``; None if never."""
    hit = np.flatnonzero(np.asarray(curve) >= level)
    return int(hit[0]) + window if hit.size else None


def level_metric(rewards: dict[str, list[np.ndarray]], reference: str = 'dlpg', window: int = WINDOW,
                 level: float = LEVEL) -> dict:
    """The paper's metric on per-method lists of per-seed episode rewards.

    Each method's seeds are cut to their shortest run. Returns the best final,
    the level, and per method: final (mean, std over seeds), episodes to the
    level (seed-mean curve, and per seed), the best the seed-mean curve got
    (and as a fraction of the level), the budget, and the ratio to
    ``reference``: episodes_m / episodes_ref, or a lower bound '>x' =
    budget_m / episodes_ref when m never reaches the level.
    """
    per = {}
    for m, runs in rewards.items():
        n = min(len(r) for r in runs)
        if n < window:
            raise ValueError(f'{m}: runs of {n} episodes are shorter than the window {window}')
        ys = np.stack([np.asarray(r[:n], float) for r in runs])
        finals = np.array([final_reward(y, window=window) for y in ys])
        per[m] = {'ys': ys, 'curves': np.stack([running_mean(y, window) for y in ys]), 'finals': finals,
                  'budget': n}
    best_final = max(float(p['finals'].mean()) for p in per.values())
    lvl = best_final - (1.0 - level) * abs(best_final)   # for a negative best: below it by 5 % of its size
    common = min(p['budget'] for p in per.values())      # every method's curve exists up to here
    res = {}
    for m, p in per.items():
        mean_curve = p['curves'].mean(0)
        e = first_reach(mean_curve, lvl, window)
        best = float(mean_curve.max())
        res[m] = {'final': float(p['finals'].mean()), 'final_std': float(p['finals'].std()),
                  'seeds': len(p['ys']), 'budget': p['budget'], 'episodes_to_level': e,
                  'per_seed_episodes_to_level': [first_reach(c, lvl, window) for c in p['curves']],
                  'best_running_mean': best, 'best_fraction_of_level': best / lvl if lvl > 0 else None,
                  'at_common_budget': float(mean_curve[common - window])}
    _ratios(res, reference, 'episodes_to_level', 'ratio')
    best_base = _best_baseline(res, reference, 'episodes_to_level')
    # A second reading: the level DLPG itself ends at (95 % of its own final), for every method.
    ref_level = None
    if reference in res:
        f = res[reference]['final']
        ref_level = f - (1.0 - level) * abs(f)
        for m, p in per.items():
            res[m]['episodes_to_ref_level'] = first_reach(p['curves'].mean(0), ref_level, window)
        _ratios(res, reference, 'episodes_to_ref_level', 'ratio_ref_level')
    return {'best_final': best_final, 'level': lvl, 'window': window, 'common_budget': common,
            'ref_level': ref_level, 'methods': res, 'best_baseline': best_base,
            'best_baseline_ref_level': _best_baseline(res, reference, 'episodes_to_ref_level') if ref_level else None,
            '_curves': {m: p['curves'] for m, p in per.items()}}


def earliest_possible(first: np.ndarray, cap: float, level: float, window: int = WINDOW) -> int | None:
    """The first episode at which a running mean could reach ``level`` if the episodes ``first``
    (what a method played before its first update) stay as they were and every later one scored
    ``cap``: no learner that starts so can get there sooner. None if even the cap is below the level."""
    first = np.asarray(first, float)
    for n in range(window, window + len(first) + 1):
        x = np.concatenate([first, np.full(max(0, n - len(first)), cap)])[:n]
        if x[-window:].mean() >= level:
            return n
    return None


def _bound_text(ep: dict) -> str:
    """earliest_possible's reading, as the report and the docs' table print it."""
    head = (f'with its first {ep["first_batch"]} episodes as played (mean {ep["first_batch_mean"]:.1f}) and '
            f'every later one at the most an episode can score ({ep["cap"]:.0f}), ')
    if ep['episode'] is None:
        return head + 'the running mean never reaches the level'
    head += f'the running mean reaches the level at episode {ep["episode"]} at the earliest; '
    if ep['max_ratio'] is not None:
        return head + f'so at most {ep["max_ratio"]}x the fastest baseline ({ep["fastest_baseline_episodes"]} episodes)'
    return head + (f'no baseline reached the level within its budget: a ratio of R needs the fastest to take '
                   f'at least R x {ep["episode"]} episodes')


def _ratio(e_m, b_m, e_ref, b_ref):
    """e_m / e_ref; a bound when one side never reached the level within its budget b; None if neither did."""
    if e_m is not None and e_ref is not None:
        return round(e_m / e_ref, 2)
    if e_ref is not None:
        return f'>{b_m / e_ref:.2f}'          # m needs more than its budget
    if e_m is not None:
        return f'<{e_m / b_ref:.2f}'          # the reference needs more than its budget
    return None


def _ratios(res: dict, reference: str, key: str, out_key: str) -> None:
    r = res.get(reference)
    for m, v in res.items():
        v[out_key] = None if (m == reference or r is None) else _ratio(v[key], v['budget'], r[key], r['budget'])


def _best_baseline(res: dict, reference: str, key: str) -> dict | None:
    """The baseline that reaches the level first, and its ratio to the reference.

    If none does, the bound uses the smallest baseline budget (each needs more
    than its own). ``unsettled_by``: baselines that stopped short of the level
    before the best one reached it, so they could still have beaten it.
    """
    r = res.get(reference)
    base = {m: v for m, v in res.items() if base_method(m) != base_method(reference)}   # not DLPG's variants
    if r is None or not base:
        return None
    reached = {m: v[key] for m, v in base.items() if v[key] is not None}
    if reached:
        b = min(reached, key=reached.get)
        unsettled = [m for m, v in base.items() if v[key] is None and v['budget'] < reached[b]]
        return {'method': b, 'ratio': _ratio(reached[b], base[b]['budget'], r[key], r['budget']),
                'unsettled_by': unsettled}
    b = min(base, key=lambda m: base[m]['budget'])
    return {'method': None, 'ratio': _ratio(None, base[b]['budget'], r[key], r['budget']),
            'unsettled_by': sorted(base)}


# --- report ---

def load_runs(out: Path) -> list[dict]:
    return [read_run(p) for p in sorted((out / 'runs').glob('*.csv.gz'))]


def select_runs(runs: list[dict]) -> dict[tuple[str, str], list[dict]]:
    """(task, method) -> one run per seed: the longest run of each (task, method, seed)."""
    best: dict = {}
    for r in runs:
        k = (r['task'], r['method'], r['seed'])
        if k not in best or r['episodes'] > best[k]['episodes']:
            best[k] = r
    out: dict = {}
    for (task, method, _), r in sorted(best.items()):
        out.setdefault((task, method), []).append(r)
    return out


def report(out: Path, docs: Path | None = None, window: int = WINDOW) -> dict:
    sel = select_runs(load_runs(out))
    summary, lines = {}, []
    for task in TASKS:
        by = {m: rs for (t, m), rs in sel.items() if t == task}
        # the methods in METHODS' order, each followed by its tagged variants
        order = sorted(by, key=lambda k: (METHODS.index(base_method(k)) if base_method(k) in METHODS else len(METHODS),
                                          k))
        by = {m: by[m] for m in order if min(r['episodes'] for r in by[m]) >= window}
        # A method whose seeds ran unequal budgets is cut to the shortest; its
        # longest runs get a row of their own (fewer seeds, further along).
        for m in list(by):
            longest = max(r['episodes'] for r in by[m])
            if longest > min(r['episodes'] for r in by[m]) and '-' not in m:
                by[f'{m}-{longest} ep'] = [r for r in by[m] if r['episodes'] == longest]
        if not by:
            continue
        for m, rs in by.items():
            gains = {tuple(r['gains']) for r in rs if 'gains' in r}
            if len(gains) > 1:
                lines.append(f'WARNING {task} {m}: runs with different PD gains {sorted(gains)}')
        met = level_metric({m: [r['rewards'] for r in rs] for m, rs in by.items()}, window=window)
        curves = met.pop('_curves')
        for m, v in met['methods'].items():
            rs = by[m]
            v['seed_ids'] = [r['seed'] for r in rs]
            cpu = [r.get('cpu_s') for r in rs if r.get('cpu_s')]
            v['episodes_per_cpu_s'] = float(np.mean([r['episodes'] / r['cpu_s'] for r in rs if r.get('cpu_s')])) \
                if cpu else None
            v['env_steps_per_episode'] = float(np.mean([r['steps'].mean() for r in rs]))
        summary[task] = met
        bb = met['best_baseline']
        fastest = met['methods'][bb['method']]['episodes_to_level'] if bb and bb['method'] else None
        for m, v in met['methods'].items():
            batch = by[m][0].get('config', {}).get('rollouts_per_update')
            if base_method(m) != 'dlpg' or not batch:
                continue
            first = np.mean([r['rewards'][:batch] for r in by[m]], axis=0)   # the seed mean, as the curve
            n = earliest_possible(first, REWARD_CAP[task], met['level'], window)
            v['earliest_possible'] = {'first_batch': batch, 'first_batch_mean': float(first.mean()),
                                      'cap': REWARD_CAP[task], 'episode': n,
                                      'max_ratio': round(fastest / n, 2) if fastest and n else None,
                                      'fastest_baseline_episodes': fastest}
        lines.append(f'{TASKS[task]}: best final reward {met["best_final"]:.1f}; level (95 %) {met["level"]:.1f}; '
                     f'running mean over {window} episodes')
        lines.append(f'  {"method":20s} {"seeds":>5s} {"budget":>6s} {"final":>15s} {"to level":>9s} '
                     f'{"per seed":>24s} {"x DLPG":>7s} {"best mean":>9s} {"at " + str(met["common_budget"]):>8s} {"ep/CPU s":>8s}')
        for m, v in met['methods'].items():
            e = v['episodes_to_level']
            lines.append(f'  {label(m):20s} {v["seeds"]:5d} {v["budget"]:6d} {v["final"]:7.1f} +- {v["final_std"]:5.1f} '
                         f'{(str(e) if e else "-"):>9s} {str(v["per_seed_episodes_to_level"]):>24s} '
                         f'{str(v["ratio"] if v["ratio"] is not None else "-"):>7s} {v["best_running_mean"]:9.1f} '
                         f'{v["at_common_budget"]:8.1f} '
                         f'{(v["episodes_per_cpu_s"] or float("nan")):8.2f}')
        if bb is not None and met['methods'].get('dlpg', {}).get('episodes_to_level') is None:
            lines.append('  (DLPG does not reach the level: ratios "<x" = episodes_m / DLPG\'s budget)')
        for name, b_, lv in (('the level', bb, met['level']),
                             ("DLPG's own 95 % level", met['best_baseline_ref_level'], met['ref_level'])):
            if b_ is None:
                continue
            lines.append(f'  best baseline / DLPG at {name} ({lv:.1f}): {b_["ratio"]} '
                         f'({b_["method"] or "no baseline reached it"}'
                         + (f'; not settled by {b_["unsettled_by"]}, whose budgets end before that' if b_['unsettled_by']
                            and b_['method'] else '') + ')')
        for m, v in met['methods'].items():
            if (ep := v.get('earliest_possible')) is not None:
                lines.append(f'  {label(m)}: {_bound_text(ep)}')
        if met['ref_level'] is not None:
            lines.append("  episodes to DLPG's own level: " + ', '.join(
                f'{label(m)} {v["episodes_to_ref_level"] or "-"} (x {v["ratio_ref_level"] or "-"})'
                for m, v in met['methods'].items()))
        for m in met['methods']:
            if m != 'dlpg' and base_method(m) == 'dlpg':
                b_ = _best_baseline(met['methods'], m, 'episodes_to_level')
                met['methods'][m]['best_baseline'] = b_
                lines.append(f'  best baseline / {label(m)} at the level ({met["level"]:.1f}): '
                             f'{b_["ratio"] if b_ else "-"} ({(b_ or {}).get("method") or "no baseline reached it"})')
        _plot(task, curves, met, window, (docs or out) / f'dlpg_bench_{task}.png')
    text = '\n'.join(lines)
    print(text, flush=True)
    out.mkdir(parents=True, exist_ok=True)
    (out / 'summary.json').write_text(json.dumps(summary, indent=1))
    (out / 'summary.txt').write_text(text + '\n')
    (out / 'summary.md').write_text(markdown_table(summary))
    return summary


def markdown_table(summary: dict) -> str:
    """The docs' results table, per task and method, from the report's summary."""
    rows = ['| task | method | seeds | budget (episodes) | final (mean +- std over seeds) | episodes to the level '
            '(seed mean; per seed) | x DLPG | best running mean (% of the level) | at the shortest budget | '
            "episodes to DLPG's own 95 % (x DLPG) |",
            '| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |']
    for task, met in summary.items():
        first = True
        for m, v in met['methods'].items():
            head = f'{TASKS[task]} (level {met["level"]:.1f})' if first else ''
            first = False
            per = ', '.join(str(e) if e else '-' for e in v['per_seed_episodes_to_level'])
            e = v['episodes_to_level']
            frac = f'{100 * v["best_fraction_of_level"]:.0f} %' if v['best_fraction_of_level'] else '-'
            own = v.get('episodes_to_ref_level')
            rows.append(f'| {head} | {label(m)} | {v["seeds"]} | {v["budget"]} | {v["final"]:.1f} +- {v["final_std"]:.1f} '
                        f'| {e or "not reached"}; {per} | {v["ratio"] or "-"} | {v["best_running_mean"]:.1f} ({frac}) '
                        f'| {v["at_common_budget"]:.1f} at {met["common_budget"]} '
                        f'| {own or "-"} ({v.get("ratio_ref_level") or "-"}) |')
    notes = []
    for task, met in summary.items():
        for m, v in met['methods'].items():
            if (ep := v.get('earliest_possible')) is not None:
                notes.append(f'- {TASKS[task]}, {label(m)}: {_bound_text(ep)}.')
    return '\n'.join(rows) + '\n' + ('\n' + '\n'.join(notes) + '\n' if notes else '')


def _plot(task, curves: dict, met: dict, window: int, path: Path):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.5))
    variants = iter(VARIANT_COLORS * len(curves))
    for m, c in curves.items():
        x = np.arange(window, window + c.shape[1])
        mu, lo, hi = c.mean(0), c.min(0), c.max(0)
        color = COLORS[m] if m in COLORS else next(variants)
        ax.plot(x, mu, color=color, lw=1.3, ls='-' if m in COLORS else '--', label=f'{label(m)} ({c.shape[0]} seeds)')
        ax.fill_between(x, lo, hi, color=color, alpha=0.18, lw=0)
    ax.axhline(met['level'], color='gray', ls='--', lw=0.8, label=f'95 % of best final ({met["level"]:.1f})')
    ax.set_xlabel('episodes (every episode run, exploration included)')
    ax.set_ylabel(f'episode reward, running mean of {window}')
    ax.set_title(f'{TASKS[task]}, paper reward: mean over seeds, band = min..max')
    ax.legend(loc='lower right', fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> dict | None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--quick', action='store_true', help='1 seed, 300 episodes a task')
    ap.add_argument('--tasks', nargs='+', default=list(TASKS), choices=list(TASKS))
    ap.add_argument('--methods', nargs='+', default=['dlpg', 'reinforce', 'ppo'], choices=METHODS)
    ap.add_argument('--seeds', nargs='+', type=int, default=None)
    ap.add_argument('--episodes', type=int, default=None, help='episodes per run (all tasks)')
    ap.add_argument('--rollouts-per-update', type=int, default=None, help='override (smoke tests)')
    ap.add_argument('--set', dest='sets', action='append', metavar='KEY=VALUE', default=None,
                    help='a DLPG/REINFORCE setting over gym_TASK.yaml (DLPGConfig field, or task.kp / task.kd ...); '
                         'repeatable; needs --tag')
    ap.add_argument('--tag', default='', help='names a variant: runs TASK_METHOD-TAG_seedS_epN, a row of their own')
    ap.add_argument('--window', type=int, default=WINDOW, help='running-mean window of the report')
    ap.add_argument('--out', type=Path, default=None,
                    help='run directory (default docs/bench_gym/full, or runs/bench_quick, not committed, with --quick)')
    ap.add_argument('--plots', type=Path, default=None, help='where the PNGs go (default: --out)')
    ap.add_argument('--report', action='store_true', help='only tabulate and plot saved runs')
    ap.add_argument('--no-report', action='store_true', help='only run')
    ap.add_argument('--segment', type=int, default=None, metavar='N',
                    help='SAC and TD3: at most N more episodes a run now, then pause (state in --state); '
                         'the same command goes on, so a long run fits into sessions')
    ap.add_argument('--state', type=Path, default=None,
                    help='where paused runs keep their learner and replay buffer (default runs/bench_state)')
    a = ap.parse_args(argv)
    seeds = a.seeds if a.seeds is not None else ([0] if a.quick else [0, 1, 2, 3])
    try:
        sets = parse_sets(a.sets)
    except ValueError as e:
        ap.error(str(e))
    if sets and not a.tag:
        ap.error('--set needs --tag (the runs must not pass for the default setting)')
    if a.tag and not TAG_RE.match(a.tag):
        ap.error(f'--tag {a.tag!r}: lower-case letters and digits only')
    if (sets or a.tag) and set(a.methods) - set(TRAJECTORY_METHODS):
        ap.error(f'--set and --tag apply to {TRAJECTORY_METHODS} only')
    if a.segment is not None and a.segment < 1:
        ap.error(f'--segment must be at least 1, got {a.segment}')
    if a.out is None:
        a.out = ROOT / 'runs' / 'bench_quick' if a.quick else ROOT / 'docs' / 'bench_gym' / 'full'
    if not a.report:
        # Seeds outermost: a run stopped early still holds whole seeds of every method.
        for seed in seeds:
            for task in a.tasks:
                n = a.episodes or (QUICK_EPISODES if a.quick else FULL_EPISODES)[task]
                for method in a.methods:
                    run_one(task, method, seed, n, a.out, a.rollouts_per_update, sets, a.tag, a.segment, a.state)
    return None if a.no_report else report(a.out, a.plots, a.window)


if __name__ == '__main__':
    main(sys.argv[1:])
