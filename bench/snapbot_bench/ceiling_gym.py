#!/usr/bin/env python3
"""How high a fixed open-loop path can score on the paper's gym tasks: CMA-ES over DLPG's own anchors.

DLPG's policy puts out open-loop paths: anchors (joints x free anchor
times, normalised as the Trainer does), a GRP mean through them, tracked by
the PD of ``gym_tasks.GymTask``. PPO, SAC and TD3 act on the state at 20 Hz.
If the best fixed path that an optimiser given many more episodes than DLPG
finds scores below the comparison's level, no setting of DLPG's learner
reaches the level: the gap is the policy class, not the learner.

The optimiser is pycma's CMA-ES, started at home (u = 0, where DLPG's prior
p0 starts) with step ``--sigma``, inside the Trainer's anchor bounds; each
candidate is scored on one episode of the task's own reset stream, as
DLPG's samples are, or (``--common-resets K``) on K start states that every
candidate of its generation shares, which ranks paths, not start states
(the last generation may then run up to K - 1 episodes past the budget). Every ``--eval-every`` episodes CMA-ES's mean path is
scored on ``--eval-resets`` held-out resets (another seed's stream); at the
end the best of those means, and the last, on ``--final-resets``.

``--from-dlpg N`` first trains DLPG (the task's config with ``--set``) for N
episodes on the same reset stream, as ``bench_gym.py`` does with the same
seed and settings, and starts CMA-ES at DLPG's deployed path (z = 0): CMA-ES
then refines the gait DLPG found, and those N episodes count in the budget.

  nice -n 10 scripts/bench.sh ceiling_gym --task halfcheetah --seed 0 --episodes 20000
  nice -n 10 scripts/bench.sh ceiling_gym --from-dlpg 3000 --sigma 0.05 --set prior_std=0.15 --set noise_std=0.06 --tag quiet
  scripts/bench.sh ceiling_gym --report    # the table from saved runs

Output: OUT/TASK_cmaes[-TAG]_seedS_epN.json.gz (settings, the held-out curve,
every sample's reward, the best path's anchors and its reward terms) and
OUT/summary.md (``--report``).
"""
from __future__ import annotations

import argparse
import gzip
import json
import os
import time
from pathlib import Path

import numpy as np

from snapbot_bench import ROOT  # noqa: E402
from snapbot_bench.bench_gym import TAG_RE, TASKS, parse_sets, task_configs  # noqa: E402  (the benchmark's tasks and --set)

OUT = ROOT / 'docs' / 'bench_gym' / 'ceiling'
HELD_OUT = 10_000   # the held-out resets are seed + HELD_OUT's stream


class OpenLoop:
    """Paths through flat anchor vectors, as the Trainer maps and bounds them, on one task."""

    def __init__(self, task: str, seed: int, sets: dict):
        from dlpg.trainer import Trainer
        from snapbot_bench.gym_tasks import GymTask
        self.cfg, tcfg = task_configs(task, sets, seed=seed)
        self.search, self.held_out = GymTask(tcfg, seed=seed), GymTask(tcfg, seed=seed + HELD_OUT)
        self.trainer = Trainer(self.cfg, None, lower=self.search.lower, upper=self.search.upper)
        self.shape = (self.cfg.n_joints, self.trainer.space.n_free)
        n_free = self.shape[1]
        self.lower = np.repeat(self.trainer.u_low[:, 0], n_free)
        self.upper = np.repeat(self.trainer.u_high[:, 0], n_free)

    def train_dlpg(self, episodes: int) -> tuple[list[float], np.ndarray]:
        """DLPG's own episodes on the search's stream, and its deployed path as a flat anchor vector."""
        tr = self.trainer
        tr.rollout = self.search
        tr.run(episodes)
        path = tr.deploy_path(0)
        u = (path.anchors - tr.home[:, None]) / tr.scale[:, None]
        return [e['reward'] for e in tr.episodes], u.ravel()

    def path(self, x):
        u = np.clip(np.reshape(x, self.shape), self.trainer.u_low, self.trainer.u_high)
        return self.trainer.to_path(u)

    def sample(self, x, resets: list[int] | None = None) -> list[float]:
        """One episode on the search's reset stream, or one from each of these seeded start states."""
        path = self.path(x)
        if not resets:
            return [self.search(path).reward]
        return [self.search.rollout(path, reset_seed=s).reward for s in resets]

    def score(self, x, resets: int) -> dict:
        """Mean and std over the next ``resets`` held-out episodes, and the mean reward terms."""
        path = self.path(x)
        runs = [self.held_out(path) for _ in range(resets)]
        rewards = np.array([r.reward for r in runs])
        terms = {k: float(np.mean([r.info[k] for r in runs])) for k in runs[0].info if k != 'x'}
        return {'mean': float(rewards.mean()), 'std': float(rewards.std()), 'terms': terms}


def search(task: str, seed: int, episodes: int, sigma: float, popsize: int | None, eval_every: int,
           eval_resets: int, final_resets: int, sets: dict, from_dlpg: int = 0, common_resets: int = 0) -> dict:
    import cma
    ol = OpenLoop(task, seed, sets)
    crn = np.random.default_rng(seed + 2 * HELD_OUT)
    t0, c0 = time.time(), time.process_time()
    samples, curve, best = [], [], (-np.inf, None)
    start = np.zeros(ol.lower.size)
    if from_dlpg:
        samples, start = ol.train_dlpg(from_dlpg)
        s = ol.score(start, eval_resets)
        curve.append({'episodes': len(samples), 'mean': s['mean'], 'std': s['std'], 'sigma': sigma, 'dlpg': True})
        best = (s['mean'], start)
        print(f"[ceiling] {task} seed {seed}: DLPG's {from_dlpg} episodes, its path {s['mean']:.1f}", flush=True)
    opts = {'seed': seed + 1, 'bounds': [ol.lower.tolist(), ol.upper.tolist()], 'verbose': -9}
    if popsize:
        opts['popsize'] = popsize
    es = cma.CMAEvolutionStrategy(np.clip(start, ol.lower, ol.upper), sigma, opts)
    next_eval = len(samples)
    while len(samples) < episodes:
        # Common start states: a generation's candidates are ranked on the same resets, so that the
        # start state's share of the spread (most of it on HalfCheetah) does not decide the ranking.
        resets = [int(v) for v in crn.integers(2**31, size=common_resets)] if common_resets else None
        xs = es.ask()[:max(1, (episodes - len(samples)) // max(1, common_resets))]
        runs = [ol.sample(x, resets) for x in xs]
        rewards = [float(np.mean(r)) for r in runs]
        samples.extend(v for r in runs for v in r)
        if len(xs) == es.popsize:
            es.tell(xs, [-r for r in rewards])   # CMA-ES minimises
        if len(samples) >= min(next_eval, episodes):
            mean = np.array(es.mean)
            s = ol.score(mean, eval_resets)
            curve.append({'episodes': len(samples), 'mean': s['mean'], 'std': s['std'], 'sigma': float(es.sigma)})
            if s['mean'] > best[0]:
                best = (s['mean'], mean)
            print(f"[ceiling] {task} seed {seed}: {len(samples)} episodes, mean path {s['mean']:.1f} "
                  f"+- {s['std']:.1f} (sigma {es.sigma:.3f}, last generation {np.mean(rewards):.1f})", flush=True)
            next_eval = len(samples) + eval_every
    final = {name: {**ol.score(x, final_resets), 'anchors': np.round(x, 5).tolist()}
             for name, x in (('best', best[1]), ('last', np.array(es.mean)))}
    return {'task': task, 'seed': seed, 'episodes': episodes, 'from_dlpg': from_dlpg, 'sigma0': sigma,
            'common_resets': common_resets,
            'popsize': es.popsize,
            'eval_every': eval_every, 'eval_resets': eval_resets, 'final_resets': final_resets, 'sets': sets,
            'config': {'n_joints': ol.cfg.n_joints, 'n_anchors': ol.cfg.n_anchors, 'period': ol.cfg.period,
                       'gains': [ol.search.kp, ol.search.kd]},
            'cma': cma.__version__, 'wall_s': time.time() - t0, 'cpu_s': time.process_time() - c0,
            'curve': curve, 'final': final, 'samples': np.round(samples, 3).tolist()}


def run_file(out: Path, task: str, seed: int, episodes: int, tag: str) -> Path:
    return out / f'{task}_cmaes{"-" + tag if tag else ""}_seed{seed}_ep{episodes}.json.gz'


def report(out: Path) -> str:
    """One row a saved run: the held-out curve of CMA-ES's mean path, the best mean's score and terms."""
    rows = ['| task | run | sample episodes | held-out score of the mean path at 1000 / 3000 / 10000 / the end '
            '| over the final resets: the best mean path (its mean reward terms); the last | CPU s |',
            '| --- | --- | --- | --- | --- | --- |']
    for path in sorted(out.glob('*_cmaes*.json.gz')):
        r = json.loads(gzip.decompress(path.read_bytes()))
        at = []
        for n in (1000, 3000, 10000):
            seen = [c['mean'] for c in r['curve'] if c['episodes'] <= n]
            at.append(f'{seen[-1]:.1f}' if seen and n <= r['episodes'] else '-')
        b, last = r['final']['best'], r['final']['last']
        terms = ', '.join(f'{k} {v:.1f}' for k, v in b['terms'].items() if k not in ('steps', 'tracking_error'))
        rows.append(f"| {r['task']} | {path.name.removesuffix('.json.gz')} | {r['episodes']} | "
                    f"{' / '.join(at)} / {r['curve'][-1]['mean']:.1f} | **{b['mean']:.1f}** +- {b['std']:.1f} "
                    f"({terms}); {last['mean']:.1f} +- {last['std']:.1f}; over {r['final_resets']} | "
                    f"{r['cpu_s']:.0f} |")
    text = '\n'.join(rows) + '\n'
    out.mkdir(parents=True, exist_ok=True)
    (out / 'summary.md').write_text(text)
    for task in TASKS:
        plot(out, task)
    return text


def plot(out: Path, task: str) -> Path | None:
    """The held-out score of each run's mean path against the sample episodes spent, beside the
    benchmark's level (its summary.json beside OUT, if there)."""
    runs = sorted(out.glob(f'{task}_cmaes*.json.gz'))
    if not runs:
        return None
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for path in runs:
        r = json.loads(gzip.decompress(path.read_bytes()))
        x = [c['episodes'] for c in r['curve']]
        ax.plot(x, [c['mean'] for c in r['curve']], lw=1.2, label=path.name.removesuffix('.json.gz'))
    bench = out.parent / 'full' / 'summary.json'
    if bench.exists() and task in (summary := json.loads(bench.read_text())):
        ax.axhline(summary[task]['best_final'], color='black', ls=':', lw=0.8,
                   label=f"the benchmark's best final ({summary[task]['best_final']:.1f}, closed loop)")
        ax.axhline(summary[task]['level'], color='gray', ls='--', lw=0.8,
                   label=f"the benchmark's level ({summary[task]['level']:.1f})")
        ax.set_ylim(top=summary[task]['best_final'] + 5)
    ax.set_xlabel('sample episodes (DLPG\'s own included, for a run from DLPG)')
    ax.set_ylabel("the mean path's reward, mean over held-out resets")
    ax.set_title(f'{TASKS[task]}: one open-loop path, CMA-ES over DLPG\'s anchors')
    ax.legend(loc='lower right', fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    png = out / f'ceiling_{task}.png'
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--task', choices=list(TASKS), default='halfcheetah')
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--episodes', type=int, default=20000, help='sample episodes (the search budget)')
    ap.add_argument('--sigma', type=float, default=0.15, help="CMA-ES's first step, normalised anchor units")
    ap.add_argument('--popsize', type=int, default=None, help="default: pycma's 4 + 3 ln(n)")
    ap.add_argument('--eval-every', type=int, default=500, help='episodes between held-out scores of the mean')
    ap.add_argument('--eval-resets', type=int, default=20)
    ap.add_argument('--final-resets', type=int, default=100)
    ap.add_argument('--common-resets', type=int, default=0, metavar='K',
                    help="score each candidate on a generation's K common start states (K episodes each)")
    ap.add_argument('--from-dlpg', type=int, default=0, metavar='N',
                    help="start at DLPG's path after N episodes of its own (counted in --episodes)")
    ap.add_argument('--set', dest='sets', action='append', metavar='KEY=VALUE', default=None,
                    help='a DLPGConfig field (period, n_anchors, ...) or task.FIELD; needs --tag')
    ap.add_argument('--tag', default='', help='names a variant (lower-case letters and digits)')
    ap.add_argument('--out', type=Path, default=OUT)
    ap.add_argument('--report', action='store_true', help='only tabulate saved runs')
    a = ap.parse_args(argv)
    if a.report:
        print(report(a.out), end='')
        return None
    sets = parse_sets(a.sets)
    if sets and not a.tag:
        ap.error('--set needs --tag: a variant is a run of its own')
    if a.tag and not TAG_RE.match(a.tag):
        ap.error(f'--tag {a.tag!r}: lower-case letters and digits only')
    import torch
    torch.set_num_threads(1)
    if not 0 <= a.from_dlpg < a.episodes:
        ap.error('--from-dlpg N: 0 <= N < --episodes')
    res = search(a.task, a.seed, a.episodes, a.sigma, a.popsize, a.eval_every, a.eval_resets, a.final_resets,
                 sets, a.from_dlpg, a.common_resets)
    path = run_file(a.out, a.task, a.seed, a.episodes, a.tag)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + '.tmp')
    tmp.write_bytes(gzip.compress(json.dumps(res).encode(), mtime=0))
    os.replace(tmp, path)
    b = res['final']['best']
    print(f"[ceiling] {path.name}: best mean path {b['mean']:.1f} +- {b['std']:.1f} over {a.final_resets} "
          f"held-out resets; {res['cpu_s']:.0f} CPU s")
    return res


if __name__ == '__main__':
    main()
