#!/usr/bin/env python3
"""Learning curves of one or more training runs, like the paper's Fig. 6.

    source scripts/env.sh
    scripts/run_node.sh snapbot_evaluation plot_runs runs/a runs/b runs/c --out docs/gaits/curves.png [--label curriculum]
    ... plot_runs runs/ft-* --label fine-tune --vs runs/scratch-* --vs-label scratch --xmax 300

For every run directory: the running mean (window 50) of the total reward
and of each term, per context, over the valid episodes (falls included,
invalid ones not), plus the fraction of falls; several runs give the mean
and the min-max band; ``--vs`` draws a second set of runs beside the first
(fine-tuning against scratch, as the paper's Fig. 6 sets its curves side by
side). A dashed line marks each of the first run's curriculum stage changes.
Also prints, per run, the episode at which each evaluator criterion first
held (RUN_DIR/evaluations.jsonl, written with --evaluate / evaluate_every_update).
"""
from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

from dlpg_learner.run import read_episodes  # noqa: E402
from snapbot_episode.rewards import load_contexts  # noqa: E402

TERMS = ('reward', 'r_fwd', 'r_rot', 'r_mov', 'r_track')
CONTEXTS = tuple(load_contexts())


def running_mean(x: np.ndarray, w: int = 50) -> np.ndarray:
    c = np.cumsum(np.insert(np.asarray(x, float), 0, 0.0))
    n = np.minimum(np.arange(1, len(x) + 1), w)
    return (c[1:] - c[np.arange(1, len(x) + 1) - n]) / n


def curves(run_dir: Path, window: int) -> dict:
    """Per (context, term): (episode numbers, running mean); 'fall': fall rate."""
    eps = [e for e in read_episodes(run_dir) if e.get('valid')]
    out = {'stage_changes': [e['episodes_done'] for a, e in zip(eps, eps[1:]) if a['profile'] != e['profile']]}
    for c in CONTEXTS:
        ce = [e for e in eps if e['context'] == c]
        x = np.array([e['episodes_done'] for e in ce])
        for term in TERMS:
            out[c, term] = x, running_mean([e.get(term, np.nan) for e in ce], window)
        out[c, 'fall'] = x, running_mean([e.get('outcome') == 'fall' for e in ce], window)
    return out


def on_one_axis(series: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Runs of any length on one axis of valid episodes: each run's curve
    interpolated at every episode it reached, NaN past its end (the mean and
    the band then cover the runs that got there, not the shortest one's end)."""
    ends = [int(x[-1]) for x, _ in series if len(x)]
    if not ends:
        return np.zeros(0), np.zeros((len(series), 0))
    grid = np.arange(min(int(x[0]) for x, _ in series if len(x)), max(ends) + 1)
    y = np.full((len(series), len(grid)), np.nan)
    for k, (x, v) in enumerate(series):
        if len(x):
            inside = (grid >= x[0]) & (grid <= x[-1])
            y[k, inside] = np.interp(grid[inside], x, v)
    return grid, y


def first_pass(run_dir: Path) -> dict:
    """The episode of the first evaluation each criterion held at, and
    'all': of the first at which every one held at once."""
    first = {}
    for ev in read_episodes(run_dir, 'evaluations.jsonl'):
        for c, s in ev['summary'].items():
            if s['pass'] and c not in first:
                first[c] = ev['episodes']
        if all(s['pass'] for s in ev['summary'].values()) and 'all' not in first:
            first['all'] = ev['episodes']
    return first


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('runs', nargs='+')
    ap.add_argument('--out', default='runs/curves.png')
    ap.add_argument('--label', default='')
    ap.add_argument('--vs', nargs='+', default=[], metavar='RUN', help='a second set of runs, drawn beside')
    ap.add_argument('--vs-label', default='')
    ap.add_argument('--xmax', type=float, help='the last valid episode shown')
    ap.add_argument('--window', type=int, default=50)
    args = ap.parse_args()
    groups = [(args.label, [Path(r) for r in args.runs])]
    if args.vs:
        groups.append((args.vs_label, [Path(r) for r in args.vs]))
    data = [[curves(r, args.window) for r in runs] for _, runs in groups]
    rows = TERMS + ('fall',)
    fig, axes = plt.subplots(len(rows), len(CONTEXTS), figsize=(13, 2.2 * len(rows)), sharex=True)
    for j, c in enumerate(CONTEXTS):
        for i, term in enumerate(rows):
            ax = axes[i, j]
            for (label, runs), group in zip(groups, data):
                x, y = on_one_axis([d[c, term] for d in group])
                if not len(x):
                    continue
                with np.errstate(all='ignore'), warnings.catch_warnings():
                    warnings.simplefilter('ignore', RuntimeWarning)  # a column no run reaches
                    line, = ax.plot(x, np.nanmean(y, 0), lw=1.2, label=label or None)
                    if len(group) > 1:
                        ax.fill_between(x, np.nanmin(y, 0), np.nanmax(y, 0), alpha=0.25, color=line.get_color())
            for s in data[0][0]['stage_changes']:
                ax.axvline(s, ls='--', c='k', lw=0.8)
            if args.xmax:
                ax.set_xlim(right=args.xmax)
            if i == 0:
                ax.set_title(c)
                if len(groups) > 1 and j == 0:
                    ax.legend(fontsize=8)
            if j == 0:
                ax.set_ylabel('fall rate' if term == 'fall' else term)
            if i == len(rows) - 1:
                ax.set_xlabel('valid episode')
    sets = ' against '.join(f'{label or "runs"}: {len(runs)}' for label, runs in groups)
    fig.suptitle(f'{sets} (running mean of {args.window} episodes of a context; band: min-max over runs)')
    fig.tight_layout()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=80)
    print(f'wrote {out}')
    for r in [r for _, runs in groups for r in runs]:
        print(f'{r}: criteria first held at episode {first_pass(r) or "never (or not evaluated)"}')


if __name__ == '__main__':
    main()
