#!/usr/bin/env python3
"""Where a run's falls come from: its policy's own gait, the latent's spread,
the exploration band, or the training sim's draws.

Training plays a path drawn from the policy (z ~ p(z), decoded, then the
band's smooth noise around it); deploy and the evaluator play z = 0 without
the band. A gait can pass every evaluator trial and still throw the robot
over in training. For each context this plays --episodes episodes of each
way of drawing the path, on the nominal sim and on the training sim
(snapbot_sim config/training.yaml: its friction draw each reset, its heavier
robot), and prints the falls and what the upright episodes did
(docs/gaits.md, fewer episodes):

- ``deploy``: z = 0, no band (what deploy plays; one path, so on the nominal
  sim, which has no reset noise, every episode is the same);
- ``latent``: z ~ p(z), no band;
- ``band``: z = 0 and the band at --band;
- ``training``: z ~ p(z) and the band, as Trainer.propose draws from the policy.

    source scripts/env.sh
    scripts/bench.sh fall_sources RUN_DIR --episodes 60 --band 0.05
"""
from __future__ import annotations

import argparse
import math

import numpy as np
import torch

from dlpg.trainer import Trainer
from dlpg_learner.run import cycle, load_policy
from dlpg_learner.settings import LearnerSettings
from snapbot_description import load_joint_table
from snapbot_episode.episode import EpisodeRunner
from snapbot_episode.rewards import load_contexts, reward_profile
from snapbot_episode.settings import RewardSettings
from snapbot_evaluation.sim_io import SimIO
from snapbot_ros.settings import node_defaults
from snapbot_sim.simulator import SnapbotSim

WAYS = ('deploy', 'latent', 'band', 'training')


def draw_anchors(trainer: Trainer, context: int, way: str, band: float,
                 rng: np.random.Generator, gen: torch.Generator) -> np.ndarray:
    """Normalised anchors (J, n_free) of one path drawn from the policy the given way."""
    if way not in WAYS:
        raise ValueError(f'unknown way {way!r}; choose from {WAYS}')
    return trainer.policy_anchors(context, sample_z=way in ('latent', 'training'),
                                  band=band if way in ('band', 'training') else 0.0, rng=rng, gen=gen)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('run_dir')
    ap.add_argument('--contexts', nargs='+', default=load_contexts(), choices=load_contexts())
    ap.add_argument('--ways', nargs='+', default=list(WAYS), choices=WAYS)
    ap.add_argument('--episodes', type=int, default=40, help='a way, a context and a sim')
    ap.add_argument('--band', type=float, default=0.05,
                    help="the band's std at the anchors (normalised; dlpg.yaml's floor by default)")
    ap.add_argument('--seed', type=int, default=0)
    args = ap.parse_args()
    trainer, table, learner = load_policy(args.run_dir), load_joint_table(), LearnerSettings.from_values()
    contexts = load_contexts()
    profile = reward_profile(learner.stage_profiles[-1])
    settings = RewardSettings.from_values().episode_settings()
    sims = {'nominal': {}, 'training': node_defaults('snapbot_sim', 'training.yaml')}
    print('sim       way       context      falls   upright: median turn deg, median d_fwd mm')
    for sim_name, overrides in sims.items():
        for way in args.ways:
            for name in args.contexts:
                ci = contexts.index(name)
                rng, gen = np.random.default_rng(args.seed), torch.Generator().manual_seed(args.seed)
                sim = SnapbotSim(**{'seed': args.seed, **overrides})
                runner = EpisodeRunner(SimIO(sim), table, settings)
                falls, turns, fwd = 0, [], []
                try:
                    for _ in range(args.episodes):
                        u = draw_anchors(trainer, ci, way, args.band, rng, gen)
                        t, q = cycle(trainer.to_path(u), table, learner.rate)
                        s = runner.run(profile, name, t, q, learner.repeats).score
                        if s.outcome == 'fall':
                            falls += 1
                        else:
                            turns.append(math.degrees(s.measurement.heading_change))
                            fwd.append(1000.0 * s.measurement.d_fwd)
                finally:
                    sim.close()
                med = (f'{np.median(turns):8.0f} {np.median(fwd):8.0f}' if turns else '       -        -')
                print(f'{sim_name:<9} {way:<9} {name:<12} {falls:3d}/{args.episodes:<3d} {med}', flush=True)


if __name__ == '__main__':
    main()
