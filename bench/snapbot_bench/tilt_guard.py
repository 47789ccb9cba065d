#!/usr/bin/env python3
"""What the reward node's tilt guard does to the falls of a run's first episodes.

The first --episodes episodes of a default training (learner_node.yaml's
stages, dlpg.yaml, the sim with training.yaml's randomisation, --seed) are
played once without a guard, learning from them as a run would, and their
trajectories kept. The same trajectories are then replayed, in the same
sims, with each guard response: the episode's outcome and, 2 s after it,
whether the robot lies on its side or back (tilt past fall_tilt). Paired,
so that the difference is the guard's alone. docs/graph.md (the tilt guard)
shows what it found.

    scripts/bench.sh tilt_guard --seed 0 --episodes 200 [--arms hold:35 home:35 hold:25]
"""
from __future__ import annotations

import argparse
import math
import tempfile
from dataclasses import replace

import torch

from dlpg.trainer import load_config
from dlpg_learner.run import TrainingRun, stages_from_params
from dlpg_learner.settings import LearnerSettings
from snapbot_description import load_joint_table
from snapbot_episode.episode import EpisodeFailed, EpisodeRunner
from snapbot_episode.rewards import load_contexts, load_reward_profiles
from snapbot_episode.settings import RewardSettings
from snapbot_evaluation.sim_io import SimIO
from snapbot_ros.settings import node_defaults
from snapbot_sim.simulator import SnapbotSim


class HomeIO(SimIO):
    """SimIO whose guard, once it caught a tip, sends the servos to the home pose
    instead of holding where they are."""

    def execute(self, times, positions, repeats, what, guard_tilt=math.inf):
        done = super().execute(times, positions, repeats, what, guard_tilt)
        if math.isfinite(done.caught_tilt):
            with self.sim.lock:
                self.sim.set_command(self.sim.table.home)
        return done


def play(arm, episodes, args, table, profiles, settings, learner):
    """(counts, per episode: whether it ended down, whether the guard stopped it;
    None where it failed); arm None trains and fills ``episodes``."""
    response, deg = (arm or 'hold:180').split(':')
    limits = replace(settings.limits, guard_tilt=math.radians(float(deg)))
    sim = SnapbotSim(**{'seed': args.seed, **node_defaults('snapbot_sim', 'training.yaml')})
    io = (HomeIO if response == 'home' else SimIO)(sim)
    runner = EpisodeRunner(io, table, replace(settings, limits=limits))
    run = None
    if arm is None:
        run = TrainingRun(tempfile.mkdtemp(prefix='tilt_guard-'), load_config(None, seed=args.seed),
                          stages_from_params(learner, profiles), load_contexts(), table, learner['rate'],
                          learner['repeats'])
    counts, fell, stopped = dict(fallen=0, falls=0, caught=0, caught_upright=0, failed=0), [], []
    try:
        for k in range(args.episodes):
            if run is not None:
                ep = run.next_episode()
                episodes.append((ep.profile, ep.context, ep.times, ep.positions))
            profile, context, times, positions = episodes[k]
            try:
                r = runner.run(profiles[profile], context, times, positions, learner['repeats'])
            except EpisodeFailed as e:
                counts['failed'] += 1
                fell.append(None)
                stopped.append(None)
                if run is not None:
                    run.record(ep, 0.0, False, {'outcome': 'invalid', 'message': str(e)})
                continue
            io.sleep(2.0)
            down = sim.tilt() > settings.limits.fall_tilt
            caught = math.isfinite(r.executed.caught_tilt)
            counts['fallen'] += down
            counts['falls'] += r.score.outcome == 'fall'
            counts['caught'] += caught
            counts['caught_upright'] += caught and not down
            fell.append(down)
            stopped.append(caught)
            if run is not None:
                run.record(ep, r.score.reward.total, r.score.valid, r.score.log())
    finally:
        sim.close()
    return counts, fell, stopped


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--episodes', type=int, default=200)
    ap.add_argument('--arms', nargs='+', default=['hold:35', 'home:35', 'hold:25'],
                    help='RESPONSE:DEG, RESPONSE hold (where it is) or home (the home pose)')
    args = ap.parse_args()
    torch.set_num_threads(1)
    table, profiles = load_joint_table(), load_reward_profiles()
    settings = RewardSettings.from_values().episode_settings()
    learner = LearnerSettings.from_values().as_dict()
    episodes: list = []
    base, base_fell, _ = play(None, episodes, args, table, profiles, settings, learner)
    print(f'first {args.episodes} episodes of a default run, seed {args.seed}; robot on its side or back 2 s after:')
    print(f'  {"arm":24s} {"fallen":>6s} {"falls":>6s} {"caught":>6s} {"upright":>7s} {"stopped, would stand":>21s}')
    print(f'  {"no guard (trained)":24s} {base["fallen"]:6d} {base["falls"]:6d} {"-":>6s} {"-":>7s} {"-":>21s}')
    for arm in args.arms:
        c, _, stopped = play(arm, episodes, args, table, profiles, settings, learner)
        # Stopped although, played to the end, it stood: the guard's false alarms.
        false = sum(1 for down, stop in zip(base_fell, stopped) if down is False and stop)
        print(f'  {arm:24s} {c["fallen"]:6d} {c["falls"]:6d} {c["caught"]:6d} {c["caught_upright"]:7d} {false:21d}')


if __name__ == '__main__':
    main()
