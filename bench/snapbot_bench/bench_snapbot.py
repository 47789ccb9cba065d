#!/usr/bin/env python3
"""Robot time until the Snapbot goes straight: DLPG against SAC at 20 Hz.

SAC (stable-baselines3, the zoo's MuJoCo settings) learns go_straight on
``snapbot_bench.snapbot_env.SnapbotEnv``: 6 s episodes of 20 Hz joint goals,
observing the joints and the camera's floor pose, paid the go_straight
reward of a DLPG profile, on the sim the DLPG runs compared with trained on
(snapbot_sim's sim.yaml, the nominal robot; --sim KEY=VALUE overrides). Every EVAL_EVERY
episodes its deterministic policy plays the evaluator's perturbed trials
(``evaluate_policy``: the same sims and criterion as ``scripts/run_node.sh snapbot_evaluation evaluate``).
DLPG's runs are ``scripts/run_node.sh snapbot_evaluation train_inproc RUN --seed S --evaluate``,
imported into compact files with ``--import-dlpg``.

Raw data, committed (OUT = docs/bench_snapbot):
  OUT/sac/sac_PROFILE_seedS_epN.csv.gz   every SAC episode: reward, steps, simulated s, outcome, d_fwd, heading
  OUT/sac/sac_PROFILE_seedS_epN.json     settings, CPU and wall s, every evaluation (trials passed, per trial)
  OUT/dlpg/NAME.csv.gz            every DLPG episode: context, profile, reward, outcome, d_fwd, heading
  OUT/dlpg/NAME.evaluations.jsonl.gz   the run's evaluations.jsonl

  nice -n 10 env OMP_NUM_THREADS=1 scripts/bench.sh bench_snapbot --seeds 0 --episodes 2000 --robot-minutes 50
  scripts/bench.sh bench_snapbot --import-dlpg /work/exp/dr-s0 dr-seed0
  scripts/bench.sh bench_snapbot --report           # OUT/summary.md and the curves from those files

Robot time: each episode's simulated seconds (SAC: its steps plus the
settle; DLPG: lead-in 0.5 s, three 2 s cycles, settle 0.3 s, which the
reward node plays whatever happens) plus RESET_S a reset (--reset-seconds).
"""
from __future__ import annotations

import argparse
import csv
import gzip
import io
import json
import os
import re
import time
from pathlib import Path

import numpy as np

os.environ.setdefault('MPLBACKEND', 'Agg')
from snapbot_bench import ROOT  # noqa: E402

OUT = ROOT / 'docs' / 'bench_snapbot'
CONTEXT = 'go_straight'
#: go_straight's reward: the profile DLPG's go_straight episodes are paid with until the criterion
#: first holds (the curriculum's first 600 episodes; learner_node.yaml).
PROFILE = 'curriculum_1'
EVAL_EVERY = 25
#: SB3 SAC as the zoo runs it on MuJoCo (sac.yml HalfCheetah-v4 / Ant-v4: SB3's defaults and
#: learning_starts 10000). learning_starts is the zoo's 10 MuJoCo episodes, here 10 of 120 steps:
#: 10000 steps of uniform random goals would be ~750 Snapbot episodes (they fall in ~13 steps).
SAC_SETTINGS = {'learning_starts': 1200}
ZOO_SOURCE = 'DLR-RM/rl-baselines3-zoo hyperparams/sac.yml @ 22e3ff2450fd92033f7f032915e1f64894a09584'
#: DLPG's episode on the sim, s: the reward node's lead-in (at least 0.5 s; a move from home to
#: any first point within the limits takes less at half the speed limit), 3 cycles of 2 s, the settle.
DLPG_EPISODE_S = 0.5 + 6.0 + 0.3
RESET_S = 0.0
EPISODE_FIELDS = ('episode', 'reward', 'steps', 'sim_s', 'outcome', 'd_fwd', 'heading_deg',
                  'r_fwd', 'r_rot', 'r_mov', 'r_track', 'tracking_error', 'max_tilt')
DLPG_FIELDS = ('episode', 'context', 'profile', 'reward', 'outcome', 'd_fwd', 'heading_deg')
RUN_RE = re.compile(r'^sac_(?P<profile>[a-z0-9_]+)_seed(?P<seed>\d+)_(ep(?P<episodes>\d+)|partial)\.json$')


# --- SAC ------------------------------------------------------------------

def make_env(seed: int, profile: str = PROFILE, sim: dict | None = None):
    """SnapbotEnv on the sim (config/sim.yaml: the nominal robot and floor, as the DLPG runs
    compared with were trained), seeded, with ``sim`` overrides."""
    from snapbot_bench.snapbot_env import SnapbotEnv
    return SnapbotEnv(context=CONTEXT, profile=profile, sim_overrides={'seed': seed, **(sim or {})})


def run_sac(seed: int, episodes: int, eval_every: int = EVAL_EVERY, profile: str = PROFILE,
            settings: dict | None = None, trials: int | None = None, sim: dict | None = None,
            progress=print, checkpoint=None, robot_minutes: float | None = None) -> dict:
    """Train SAC until ``episodes`` episodes have finished, or (``robot_minutes``) the first
    episode that brings the simulated robot time to that; ``checkpoint(result so far)`` after
    every evaluation (so an interrupted run keeps what it did). The last episode is evaluated too."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import BaseCallback

    from snapbot_bench.snapbot_env import evaluate_policy
    torch.set_num_threads(1)
    rows, evals = [], []

    class Record(gym.Wrapper):
        """Every finished episode as the env scored it (below SB3's wrappers)."""

        def step(self, action):
            obs, r, term, trunc, info = self.env.step(action)
            if term or trunc:
                rows.append({'episode': len(rows) + 1, 'reward': info['reward'], 'steps': info['steps'],
                             'sim_s': round(info['sim_seconds'], 4), 'outcome': info['outcome'],
                             'd_fwd': info['d_fwd'], 'heading_deg': float(np.degrees(info['heading_change'])),
                             **{k: info[k] for k in EPISODE_FIELDS[7:]}})
            return obs, r, term, trunc, info

    env = Record(make_env(seed, profile, sim))
    kw = {**SAC_SETTINGS, **(settings or {})}
    model = SAC('MlpPolicy', env, seed=seed, verbose=0, device='cpu', **kw)
    t0, c0 = time.time(), time.process_time()

    def evaluate_now():
        trials_ = evaluate_policy(lambda obs: model.predict(obs, deterministic=True)[0], CONTEXT,
                                  trials=trials, profile=profile)
        ev = {'episode': len(rows), 'passed': sum(t['passed'] for t in trials_), 'trials': trials_}
        evals.append(ev)
        progress(json.dumps({'seed': seed, 'episode': len(rows), 'passed': f"{ev['passed']}/{len(trials_)}",
                             'reward_last': round(float(np.mean([r['reward'] for r in rows[-eval_every:]])), 1),
                             'falls_last': sum(r['outcome'] == 'fall' for r in rows[-eval_every:]),
                             'cpu_s': round(time.process_time() - c0, 1), 'wall_s': round(time.time() - t0, 1)}))

    def result():
        return {'method': 'sac', 'seed': seed, 'episodes': rows[:episodes], 'evaluations': evals,
                'cpu_s': time.process_time() - c0, 'wall_s': time.time() - t0,
                'config': {'class': 'SAC', 'kwargs': kw, 'context': CONTEXT, 'profile': profile,
                           'sim': {'config': 'snapbot_sim sim.yaml', **(sim or {})}, 'eval_every': eval_every,
                           'episodes_cap': episodes, 'robot_minutes_cap': robot_minutes},
                'source': ZOO_SOURCE}

    def finished() -> bool:
        return len(rows) >= episodes or (robot_minutes is not None
                                         and sum(r['sim_s'] for r in rows) >= 60.0 * robot_minutes)

    class Callback(BaseCallback):
        def _on_step(self) -> bool:
            if not self.locals['dones'][0]:
                return True
            stop = finished()
            if len(rows) % eval_every == 0 or stop:
                evaluate_now()
                if checkpoint is not None:
                    checkpoint(result())
            return not stop

    model.learn(total_timesteps=episodes * env.unwrapped.max_steps * 10, callback=Callback())
    return result()


def write_csv_gz(path: Path, rows: list[dict], fields) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, extrasaction='ignore', lineterminator='\n')
    w.writeheader()
    for r in rows:
        w.writerow({k: (f'{v:.6g}' if isinstance(v, float) else v) for k, v in r.items()})
    path.write_bytes(gzip.compress(buf.getvalue().encode(), mtime=0))


def read_csv_gz(path: Path) -> list[dict]:
    rows = list(csv.DictReader(io.StringIO(gzip.decompress(path.read_bytes()).decode())))
    for r in rows:
        for k, v in r.items():
            if k not in ('outcome', 'context', 'profile'):
                r[k] = float(v)
    return rows


def write_run(out: Path, res: dict, partial: bool = False) -> Path:
    """OUT/sac/sac_PROFILE_seedS_epN.{csv.gz,json}; ``partial``: ..._partial.* (a run under way)."""
    runs = out / 'sac'
    runs.mkdir(parents=True, exist_ok=True)
    n = 'partial' if partial else 'ep%d' % len(res['episodes'])
    stem = runs / f"sac_{res['config']['profile']}_seed{res['seed']}_{n}"
    write_csv_gz(stem.with_suffix('.csv.gz'), res['episodes'], EPISODE_FIELDS)
    meta = {k: v for k, v in res.items() if k != 'episodes'}
    stem.with_suffix('.json').write_text(json.dumps(meta, indent=1) + '\n')
    return stem


# --- DLPG runs --------------------------------------------------------------

def import_dlpg(run_dir: Path, name: str, out: Path = OUT) -> Path:
    """A train_inproc run directory's episodes and evaluations, compact, into OUT/dlpg."""
    from dlpg_learner.run import read_episodes
    eps = read_episodes(run_dir)
    evs = read_episodes(run_dir, 'evaluations.jsonl')
    if not eps or not evs:
        raise SystemExit(f'{run_dir}: no episodes.jsonl or evaluations.jsonl')
    rows = [{'episode': i + 1, 'context': e['context'], 'profile': e['profile'], 'reward': float(e['reward']),
             'outcome': e.get('outcome', 'valid' if e['valid'] else 'invalid'),
             'd_fwd': float(e.get('d_fwd', float('nan'))),
             'heading_deg': float(np.degrees(e.get('heading_change', float('nan'))))} for i, e in enumerate(eps)]
    # Which valid-episode count each log line reached (evaluations count valid episodes).
    for r, e in zip(rows, eps):
        r['episodes_done'] = e['episodes_done']
    d = out / 'dlpg'
    d.mkdir(parents=True, exist_ok=True)
    write_csv_gz(d / f'{name}.csv.gz', rows, DLPG_FIELDS + ('episodes_done',))
    text = ''.join(json.dumps(e) + '\n' for e in evs)
    (d / f'{name}.evaluations.jsonl.gz').write_bytes(gzip.compress(text.encode(), mtime=0))
    return d / name


# --- report -------------------------------------------------------------------

def first_pass(evals: list[dict], key='passed', full=None) -> dict | None:
    """The first evaluation at which every trial passed, or None."""
    for ev in evals:
        if ev[key] >= (full if full is not None else ev['n']):
            return ev
    return None


def load_sac(out: Path) -> dict[tuple[str, int], dict]:
    """Per (reward profile, seed), the longest SAC run; a run cut before its cap (only its
    _partial files, written at every evaluation) is marked ``partial``."""
    runs = {}
    for p in sorted((out / 'sac').glob('sac_*.json')):
        m = RUN_RE.match(p.name)
        if m is None:
            continue
        meta = json.loads(p.read_text())
        rows = read_csv_gz(p.with_name(p.name[:-5] + '.csv.gz'))
        key = (m['profile'], int(m['seed']))
        if key not in runs or len(rows) > len(runs[key]['episodes']):
            runs[key] = {**meta, 'episodes': rows, 'partial': m['episodes'] is None}
    return runs


def load_dlpg(out: Path) -> dict[str, dict]:
    runs = {}
    for p in sorted((out / 'dlpg').glob('*.csv.gz')):
        name = p.name[:-len('.csv.gz')]
        evs = [json.loads(line) for line in
               gzip.decompress((out / 'dlpg' / f'{name}.evaluations.jsonl.gz').read_bytes()).decode().splitlines()]
        runs[name] = {'episodes': read_csv_gz(p), 'evaluations': evs}
    return runs


def sac_curve(run: dict, reset_s: float) -> dict:
    rows = run['episodes']
    t = np.cumsum([r['sim_s'] + reset_s for r in rows])
    evs = [{'episode': e['episode'], 'passed': e['passed'], 'n': len(e['trials']),
            'robot_s': float(t[e['episode'] - 1]), 'go_straight_episodes': e['episode'],
            'go_straight_s': float(t[e['episode'] - 1])}
           for e in run['evaluations'] if e['episode'] <= len(rows)]
    return {'robot_s': t, 'episodes': rows, 'evals': evs}


def dlpg_curve(run: dict, reset_s: float) -> dict:
    rows = run['episodes']
    t = np.cumsum([DLPG_EPISODE_S + reset_s] * len(rows))
    gs = np.cumsum([r['context'] == CONTEXT for r in rows])
    gs_t = np.cumsum([(DLPG_EPISODE_S + reset_s) * (r['context'] == CONTEXT) for r in rows])
    done = np.array([r['episodes_done'] for r in rows])
    evs = []
    for e in run['evaluations']:
        i = int(np.argmax(done >= e['episodes']))   # the log line of the update's last valid episode
        s = e['summary'][CONTEXT]
        evs.append({'episode': i + 1, 'passed': s['passed'], 'n': s['trials'], 'robot_s': float(t[i]),
                    'go_straight_episodes': int(gs[i]), 'go_straight_s': float(gs_t[i])})
    return {'robot_s': t, 'episodes': rows, 'evals': evs, 'gs_mask': np.array([r['context'] == CONTEXT for r in rows])}


def _stats(vals):
    v = [x for x in vals if x is not None]
    if not v:
        return '-'
    return f'{np.mean(v):.0f} ({", ".join("-" if x is None else f"{x:.0f}" for x in vals)})'


def report(out: Path = OUT, reset_s: float = RESET_S) -> str:
    sac = {f'sac-{p}-seed{s}': {**sac_curve(r, reset_s), 'partial': r['partial']}
           for (p, s), r in sorted(load_sac(out).items())}
    dlpg = {n: dlpg_curve(r, reset_s) for n, r in load_dlpg(out).items()}
    groups = {}
    for name in dlpg:
        groups.setdefault('DLPG (' + name.rsplit('-seed', 1)[0] + ')', []).append(name)
    for name in sac:
        groups.setdefault('SAC (' + name[4:].rsplit('-seed', 1)[0] + ')', []).append(name)
    curves = {**sac, **dlpg}
    lines = ['| method | seed | episodes run | go_straight 5/5 first at: episode | go_straight episodes | '
             'robot time, min | evaluations passing after it | final evaluation | falls (all / last 100) |',
             '| --- | --- | --- | --- | --- | --- | --- | --- | --- |']
    summary = {}
    for label, names in groups.items():
        firsts = []
        for name in names:
            c = curves[name]
            fp = first_pass(c['evals'])
            after = [e for e in c['evals'] if fp and e['episode'] >= fp['episode']]
            falls = [r['outcome'] == 'fall' for r in c['episodes']]
            row = {'episodes': len(c['episodes']), 'first': fp, 'final': c['evals'][-1] if c['evals'] else None,
                   'robot_min_total': float(c['robot_s'][-1] / 60)}
            summary[name] = row
            firsts.append(fp)
            seed = name.rsplit('seed', 1)[-1] + (' (cut)' if c.get('partial') else '')
            fin = row['final']
            lines.append(
                f"| {label} | {seed} | {len(c['episodes'])} ({row['robot_min_total']:.0f} min) | "
                + (f"{fp['episode']} | {fp['go_straight_episodes']} | {fp['robot_s'] / 60:.1f} | "
                   f"{sum(e['passed'] == e['n'] for e in after)}/{len(after)} |" if fp else
                   f"not reached (best {max((e['passed'] for e in c['evals']), default=0)}/5) | - | "
                   f"> {row['robot_min_total']:.1f} | - |")
                + (f" {fin['passed']}/{fin['n']} at {fin['episode']} |" if fin else ' - |')
                + f" {sum(falls)} / {sum(falls[-100:])} |")
        summary[label] = {
            'episode': [f['episode'] if f else None for f in firsts],
            'go_straight_episodes': [f['go_straight_episodes'] if f else None for f in firsts],
            'robot_min': [f['robot_s'] / 60 if f else None for f in firsts],
            'go_straight_min': [f['go_straight_s'] / 60 if f else None for f in firsts],
            'cut_at_min': [summary[n]['robot_min_total'] for n, f in zip(names, firsts) if f is None]}
    lines.append('')
    lines.append('| method | seeds | first 5/5: episodes (mean; per seed) | go_straight episodes | robot min | '
                 'robot min of go_straight episodes | seeds not there (robot min run) |')
    lines.append('| --- | --- | --- | --- | --- | --- | --- |')
    for label in groups:
        s = summary[label]
        cut = ', '.join(f'{m:.0f}' for m in s['cut_at_min'])
        lines.append(f"| {label} | {len(s['episode'])} | {_stats(s['episode'])} | "
                     f"{_stats(s['go_straight_episodes'])} | {_stats(s['robot_min'])} | "
                     f"{_stats(s['go_straight_min'])} | {len(s['cut_at_min'])}" + (f' ({cut})' if cut else '') + ' |')
    text = '\n'.join(lines) + '\n'
    (out / 'summary.md').write_text(
        f'Robot time until go_straight passes the evaluator (written by scripts/bench.sh bench_snapbot --report; '
        f'reset {reset_s:g} s an episode)\n\n' + text)
    _plot(groups, curves, out / 'curves.png')
    return text


def _running(x, w=25):
    x = np.asarray(x, float)
    c = np.cumsum(np.insert(x, 0, 0.0))
    n = np.minimum(np.arange(1, len(x) + 1), w)
    return (c[1:] - c[np.maximum(np.arange(1, len(x) + 1) - w, 0)]) / n


def _plot(groups, curves, path: Path) -> None:
    import matplotlib.pyplot as plt
    colors = {}
    palette = iter(['tab:red', 'tab:orange', 'tab:purple', 'tab:blue', 'tab:green', 'tab:brown'])
    fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    for label, names in groups.items():
        col = colors.setdefault(label, next(palette))
        for k, name in enumerate(names):
            c = curves[name]
            lab = label if k == 0 else None
            ev = c['evals']
            a1.step([e['robot_s'] / 60 for e in ev], [e['passed'] for e in ev], where='post', color=col,
                    alpha=0.7, label=lab)
            mask = c.get('gs_mask', np.ones(len(c['episodes']), bool))
            d = [1000 * r['d_fwd'] for r, m in zip(c['episodes'], mask) if m]
            t = c['robot_s'][mask] / 60
            d = np.nan_to_num(np.array(d, float))
            a2.plot(t, _running(d), color=col, alpha=0.7, label=lab)
            h = np.nan_to_num(np.abs([r['heading_deg'] for r, m in zip(c['episodes'], mask) if m]))
            a3.plot(t, _running(h), color=col, alpha=0.7, label=lab)
    # The comparison's span: the longest SAC run or DLPG's latest first pass (DLPG's runs go on).
    ends = [c['robot_s'][-1] for n, c in curves.items() if n.startswith('sac')]
    ends += [fp['robot_s'] for c in curves.values() if (fp := first_pass(c['evals']))]
    if ends:
        a1.set_xlim(0, 1.3 * max(ends) / 60)
    a1.set_ylabel('go_straight trials passed (of 5)')
    a1.axhline(5, color='k', ls=':', lw=0.8)
    a1.legend(loc='lower right')
    a2.axhline(300, color='k', ls='--', lw=0.8)
    a2.set_ylabel('go_straight episodes: d_fwd, mm\n(running mean of 25)')
    a3.axhline(15, color='k', ls='--', lw=0.8)
    a3.set_ylabel('go_straight episodes: |turn|, deg\n(running mean of 25)')
    a3.set_xlabel('simulated robot time, min (every episode of the run)')
    fig.suptitle('Snapbot go_straight: DLPG (three contexts) vs SAC (go_straight only)')
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--seeds', nargs='+', type=int, default=[])
    ap.add_argument('--episodes', type=int, default=600)
    ap.add_argument('--eval-every', type=int, default=EVAL_EVERY)
    ap.add_argument('--robot-minutes', type=float, default=None,
                    help='stop once the episodes have taken this much simulated robot time')
    ap.add_argument('--profile', default=PROFILE)
    ap.add_argument('--learning-starts', type=int, default=None, help='override (probes, smoke tests)')
    ap.add_argument('--sim', action='append', default=[], metavar='KEY=VALUE',
                    help='a sim setting (snapbot_sim config/sim.yaml), YAML value')
    ap.add_argument('--out', type=Path, default=OUT)
    ap.add_argument('--import-dlpg', nargs=2, metavar=('RUN_DIR', 'NAME'), action='append', default=[])
    ap.add_argument('--report', action='store_true')
    ap.add_argument('--reset-seconds', type=float, default=RESET_S)
    args = ap.parse_args(argv)
    for run_dir, name in args.import_dlpg:
        print('imported', import_dlpg(Path(run_dir), name, args.out))
    for seed in args.seeds:
        settings = {} if args.learning_starts is None else {'learning_starts': args.learning_starts}
        from snapbot_ros.settings import parse_overrides
        sim = parse_overrides(args.sim, '--sim')
        res = run_sac(seed, args.episodes, args.eval_every, args.profile, settings, sim=sim,
                      checkpoint=lambda r: write_run(args.out, r, partial=True), robot_minutes=args.robot_minutes)
        stem = write_run(args.out, res)
        for p in (args.out / 'sac').glob(f'sac_{args.profile}_seed{seed}_partial.*'):
            p.unlink()
        print(json.dumps({'wrote': str(stem), 'cpu_s': round(res['cpu_s'], 1), 'wall_s': round(res['wall_s'], 1),
                          'cpu_s_per_episode': round(res['cpu_s'] / max(1, len(res['episodes'])), 3)}), flush=True)
    if args.report:
        print(report(args.out, args.reset_seconds))


if __name__ == '__main__':
    main()
