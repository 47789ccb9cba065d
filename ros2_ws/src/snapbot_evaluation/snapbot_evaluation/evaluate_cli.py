#!/usr/bin/env python3
"""Play a run's policy for each context in perturbed sims and check the gaits.

    source scripts/env.sh
    scripts/run_node.sh snapbot_evaluation evaluate RUN_DIR [--trials 5] [--variant NAME] [--out FILE]
    scripts/run_node.sh snapbot_evaluation evaluate ros2_ws/src/dlpg_learner/policies/snapbot_gaits --out /tmp/e.json

Prints a table (d_fwd, heading change, path length, tilt, outcome, pass) per
trial and context and writes it as JSON. Perturbations are in
snapbot_evaluation/config/evaluation.yaml, criteria in snapbot_episode's
config/reward_profiles.yaml; trials are scored like training episodes
(reward_node.yaml's fall and view settings, the last stage's profile).
Exit status 0 when every context passes, 1 otherwise.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from dlpg_learner.run import RunRefused, load_policy, recorded
from dlpg_learner.settings import LearnerSettings
from snapbot_description import load_joint_table
from snapbot_episode.rewards import load_contexts, reward_profile
from snapbot_episode.settings import RewardSettings
from snapbot_evaluation.evaluate import evaluate, load_evaluation, summary, table_text
from snapbot_sim.variants import load_variants, variant


def cell(s: dict) -> str:
    """A context's summary in a table cell: trials passed, and what decides it."""
    what = f"{s['heading_change_deg']:+.0f} deg" if 'turn' in s['context'] else f"{1000 * s['d_fwd']:.0f} mm"
    falls = f", {s['falls']} falls" if s['falls'] else ''
    return f"{s['passed']}/{s['trials']} {what}{falls}" + ('' if s['pass'] else ' **fail**')


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('run_dir')
    ap.add_argument('--trials', type=int, help='per context (default: evaluation.yaml)')
    ap.add_argument('--seed', type=int, default=0, help='of the perturbations')
    ap.add_argument('--variant', help='play on a robot that is not the model (snapbot_sim config/variants.yaml); '
                                      "'all': each in turn, one table row a variant")
    ap.add_argument('--out', help='JSON file (default RUN_DIR/evaluation.json, evaluation-VARIANT.json '
                                  'with --variant; for an exported policy, which may be in the source tree, '
                                  'runs/NAME-evaluation.json)')
    args = ap.parse_args()
    run_dir = Path(args.run_dir)
    try:
        trainer = load_policy(run_dir)
        robots = {None: None}
        if args.variant:
            known = load_variants()
            names = list(known) if args.variant == 'all' else [args.variant]
            robots = {name: variant(name, known) for name in names}
    except (RunRefused, ValueError) as e:
        print(f'evaluate: {e}', file=sys.stderr)
        return 2
    # What the run played, where it is on record; else the learner's defaults.
    learner = LearnerSettings.from_values().as_dict()
    played = {'rate': learner['rate'], 'repeats': learner['repeats'], 'profile': learner['stage_profiles'][-1],
              **recorded(run_dir)}
    settings = RewardSettings.from_values().episode_settings()
    print(f'{run_dir}: {trainer.n_episodes} episodes, {trainer.step} updates; played at {played["rate"]:g} Hz, '
          f'{played["repeats"]} repeats, scored with {played["profile"]}')
    results = []
    for name, robot in robots.items():
        trials = evaluate(trainer, load_contexts(), load_joint_table(), reward_profile(played['profile']),
                          settings, played['repeats'], played['rate'], load_evaluation(), args.trials, args.seed,
                          robot)
        result = {'run_dir': str(run_dir), 'variant': name, 'robot': robot,
                  'episodes': trainer.n_episodes, 'updates': trainer.step,
                  'summary': summary(trials), 'trials': [dataclasses.asdict(t) for t in trials]}
        results.append(result)
        if len(robots) == 1:
            if name:
                print(f'on the {name} robot: {robot}')
            print(table_text(trials))
        else:
            cells = [cell({'context': c, **s}) for c, s in result['summary'].items()]
            print(f"| {name} | {' | '.join(cells)} |", flush=True)
    name = f'evaluation-{args.variant}' if args.variant else 'evaluation'
    if args.out:
        out = Path(args.out)
    elif (run_dir / 'checkpoint.pt').exists():
        out = run_dir / f'{name}.json'
    else:  # a shipped policy.pt: nothing is written into the source tree
        out = Path('runs') / f'{run_dir.resolve().name}-{name}.json'
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results[0] if len(results) == 1 else results, indent=1))
    print(f'wrote {out}')
    return 0 if all(s['pass'] for r in results for s in r['summary'].values()) else 1


if __name__ == '__main__':
    raise SystemExit(main())
