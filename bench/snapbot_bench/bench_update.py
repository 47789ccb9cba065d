#!/usr/bin/env python3
"""Time and peak memory of one DLPG update on one core (target: <= 1 s for 100 episodes).

One update is ``Trainer.update()`` as the learner runs it: reward weights, then
``n_iters`` minibatch steps of the weighted ELBO on D_train = D_{step-1} U
D_step, with the config's sizes (default the Ant setup: 8 joints x 19 free
anchors, 128-128 softplus, z of 32, 200 steps of 128). Synthetic episodes
(random anchors and rewards) stand in for rollouts: the update's cost does not
depend on their values.

CPU time is the measure (the process is pinned to one CPU, so it is the time
the update had that core; wall time on a shared machine adds waiting).
Measured in the same run, so the ratios carry over between machines:
  - the same update with 50 episodes a step (HalfCheetah's setting);
  - one minibatch step (forward, backward, Adam) of the same size: the update
    should cost about n_iters of them, anything beyond is overhead.

  scripts/bench.sh bench_update                 # pinned to one CPU, torch threads = 1
  scripts/bench.sh bench_update --episodes 100 --repeats 7 --config gym_halfcheetah.yaml

--threads 1,2 instead times the update's wall time at each torch thread count,
unpinned, first on an idle machine, then beside a busy process on every CPU
but one (as the sim and the reward node are beside the learner node), each as
a ratio to one thread on the idle machine: why learner_node.yaml's
torch_threads is 1.
  scripts/bench.sh bench_update --threads 1,2 --episodes 50
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time

import numpy as np


def _rss_mb() -> float:
    with open('/proc/self/statm') as f:
        return int(f.read().split()[1]) * os.sysconf('SC_PAGE_SIZE') / 2 ** 20


def _peak_rss_mb() -> float:
    # ru_maxrss (Linux: kB) is updated lazily and can trail the current RSS by a few pages
    return max(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, _rss_mb())


def make_trainer(config: str, episodes: int, seed: int = 0, **over):
    """A trainer whose D_{step-1} and D_step each hold ``episodes`` synthetic episodes."""
    from dlpg.trainer import Trainer, load_config
    from snapbot_bench import CONFIG
    cfg = load_config(CONFIG / config, rollouts_per_update=episodes, seed=seed, **over)
    tr = Trainer(cfg, None)
    rng = np.random.default_rng(seed)

    def fake(n):
        return [{'tau': rng.uniform(-1, 1, cfg.n_joints * tr.space.n_free), 'context': 0,
                 'reward': float(r), 'source': 'policy'} for r in rng.normal(50, 20, n)]
    return tr, fake(episodes), fake(episodes)


def time_update(config: str, episodes: int, repeats: int, **over) -> dict:
    """Median wall and CPU time of ``Trainer.update`` on the same data, after one warm-up update."""
    tr, d_prev, d_step = make_trainer(config, episodes, **over)
    walls, cpus = [], []
    rss0, peak0 = _rss_mb(), _peak_rss_mb()   # before the first update (Adam's state, activations)
    for i in range(repeats + 1):
        tr.d_prev, tr.d_step = list(d_prev), list(d_step)
        t0, c0 = time.perf_counter(), time.process_time()
        tr.update()
        if i:                        # the first one allocates Adam's state: not timed
            walls.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
    return {'episodes_per_step': episodes, 'd_train': 2 * episodes, 'n_iters': tr.cfg.n_iters,
            'batch_size': tr.cfg.batch_size, 'wall_s': statistics.median(walls), 'cpu_s': statistics.median(cpus),
            'wall_s_all': walls, 'rss_before_mb': rss0, 'peak_rss_before_mb': peak0,
            'peak_rss_mb': _peak_rss_mb()}


def time_threads(config: str, episodes: int, repeats: int, counts: list[int], **over) -> list[dict]:
    """Median wall time of the update at each torch thread count, idle and beside busy CPUs."""
    import torch
    rows = []
    for busy in (False, True):
        spinners = [subprocess.Popen([sys.executable, '-c', 'while True: pass'])
                    for _ in range(len(os.sched_getaffinity(0)) - 1)] if busy else []
        try:
            for n in counts:
                torch.set_num_threads(n)
                r = time_update(config, episodes, repeats, **over)
                rows.append({'threads': n, 'busy_cpus': len(spinners), 'wall_s': r['wall_s'], 'cpu_s': r['cpu_s']})
        finally:
            for p in spinners:
                p.kill()
                p.wait()
    return rows


def main_threads(a) -> list[dict]:
    rows = time_threads(a.config, a.episodes, a.repeats, a.threads)
    base = rows[0]['wall_s']
    print(f'[bench_update] {a.config}, {a.episodes} episodes a step, unpinned, median of {a.repeats}')
    for r in rows:
        print(f"  {r['threads']} torch thread(s), {r['busy_cpus']} CPU(s) busy beside: {r['wall_s']:.3f} s wall "
              f"({r['wall_s'] / base:.2f} x {rows[0]['threads']} thread(s) idle), {r['cpu_s']:.3f} s CPU")
    if a.json:
        print(json.dumps(rows))
    return rows


def time_minibatch_step(config: str, repeats: int) -> float:
    """Median CPU time of one forward/backward/Adam step on one minibatch of the config's size."""
    import torch

    from dlpg.policy import one_hot
    from dlpg.update import weighted_elbo_loss
    tr, d, _ = make_trainer(config, 128)
    b = tr.cfg.batch_size
    tau = torch.as_tensor(np.stack([e['tau'] for e in d])[:b], dtype=torch.float32)
    c = one_hot(np.zeros(len(tau), int), tr.cfg.n_contexts).float()
    w = torch.ones(len(tau))
    times = []
    for i in range(repeats * 20 + 5):
        t0 = time.process_time()
        loss, _ = weighted_elbo_loss(tr.policy, tau, c, w, tr.cfg.kl_weight, tr.cfg.laplace_b, tr.gen)
        tr.optimizer.zero_grad()
        loss.backward()
        tr.optimizer.step()
        if i >= 5:
            times.append(time.process_time() - t0)
    return statistics.median(times)


def main(argv=None) -> dict | list[dict]:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--config', default='gym_ant.yaml', help='a config in bench/config (sizes of the update)')
    ap.add_argument('--episodes', type=int, default=100, help='episodes per step (D_train holds twice as many)')
    ap.add_argument('--baseline-episodes', type=int, default=50)
    ap.add_argument('--repeats', type=int, default=5)
    ap.add_argument('--cpu', type=int, default=None, help='CPU to pin to (default: the first allowed)')
    ap.add_argument('--json', action='store_true', help='print the result as JSON too')
    ap.add_argument('--threads', type=lambda v: [int(n) for n in v.split(',')], default=None,
                    help='torch thread counts to compare, e.g. 1,2 (unpinned, idle and beside busy CPUs)')
    a = ap.parse_args(argv)
    if a.episodes < 1 or a.baseline_episodes < 1 or a.repeats < 1:
        ap.error('--episodes, --baseline-episodes and --repeats must be >= 1')
    if a.threads is not None:
        if not a.threads or min(a.threads) < 1:
            ap.error('--threads must list thread counts >= 1')
        return main_threads(a)
    cpu = a.cpu if a.cpu is not None else min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})
    os.environ['OMP_NUM_THREADS'] = os.environ['MKL_NUM_THREADS'] = '1'
    import torch
    torch.set_num_threads(1)

    step = time_minibatch_step(a.config, a.repeats)
    base = time_update(a.config, a.baseline_episodes, a.repeats)
    main_ = time_update(a.config, a.episodes, a.repeats)
    res = {'config': a.config, 'cpu': cpu, 'torch_threads': torch.get_num_threads(),
           'update': main_, 'baseline_update': base, 'minibatch_step_s': step,
           'ratio_to_baseline_update': main_['cpu_s'] / base['cpu_s'],
           'ratio_to_minibatch_steps': main_['cpu_s'] / (step * main_['n_iters'])}
    u = main_
    print(f'[bench_update] {a.config}, CPU {cpu}, 1 torch thread, median of {a.repeats}')
    print(f'  one update, {u["episodes_per_step"]} episodes a step (D_train {u["d_train"]}, {u["n_iters"]} steps of '
          f'{u["batch_size"]}): {u["cpu_s"]:.3f} s CPU (target <= 1 s), {u["wall_s"]:.3f} s wall')
    print(f'  baseline: {base["episodes_per_step"]} episodes a step: {base["cpu_s"]:.3f} s CPU; ratio '
          f'{res["ratio_to_baseline_update"]:.2f}')
    print(f'  one minibatch step: {1e3 * step:.2f} ms CPU; update / ({u["n_iters"]} x step) = '
          f'{res["ratio_to_minibatch_steps"]:.2f}')
    print(f'  memory: RSS before the first update {u["rss_before_mb"]:.1f} MB, process peak after the updates '
          f'{u["peak_rss_mb"]:.1f} MB (+{u["peak_rss_mb"] - max(u["rss_before_mb"], u["peak_rss_before_mb"]):.1f} MB); '
          f'the 50-episode baseline ran first')
    if a.json:
        print(json.dumps(res))
    return res


if __name__ == '__main__':
    main(sys.argv[1:])
