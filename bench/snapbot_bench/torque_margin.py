#!/usr/bin/env python3
"""How close a run's gait runs its servos to their torque limit, and what a
heavier or lighter robot, or another floor, does to it.

For each friction and mass scale the policy's trajectory of --context (z = 0,
as deploy plays it) runs through the evaluator's episode path (EpisodeRunner
on the simulator) once from the nominal reset and --noisy times from reset
noise, and prints what the episode measured, whether it meets the context's
criteria (config/evaluation.yaml), the share of servo samples at their effort
limit and the largest tracking error. docs/gaits.md (torque margin) shows
what it found on gaits learned on the nominal robot.

    source scripts/env.sh
    scripts/bench.sh torque_margin RUN_DIR --mass 0.8 1.0 1.2 --friction 1.0 1.2
"""
from __future__ import annotations

import argparse
import math

import numpy as np

from dlpg_learner.run import load_policy, policy_cycle
from dlpg_learner.settings import LearnerSettings
from snapbot_description import load_joint_table
from snapbot_episode.rewards import load_contexts, reward_profile
from snapbot_episode.settings import RewardSettings
from snapbot_evaluation.evaluate import load_evaluation, play_trial
from snapbot_sim.simulator import SnapbotSim

#: Share of the effort limit above which a servo sample counts as saturated.
SATURATED = 0.98


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('run_dir')
    ap.add_argument('--context', default='go_straight', choices=load_contexts())
    ap.add_argument('--mass', type=float, nargs='+', default=[0.8, 1.0, 1.2])
    ap.add_argument('--friction', type=float, nargs='+', default=[1.0])
    ap.add_argument('--noisy', type=int, default=3, help='runs from reset noise at each scale')
    args = ap.parse_args()
    table, learner = load_joint_table(), LearnerSettings.from_values()
    evaluation = load_evaluation()
    t, q = policy_cycle(load_policy(args.run_dir), load_contexts().index(args.context), table, learner.rate)
    profile = reward_profile(learner.stage_profiles[-1])
    settings = RewardSettings.from_values().episode_settings()
    print('friction  mass  run  outcome  d_fwd mm  turn deg  saturated %  tracking deg  meets')
    for f in args.friction:
        for m in args.mass:
            for k in range(args.noisy + 1):
                sim = SnapbotSim(friction_scale=(f, f), mass_scale=(m, m), seed=k,
                                 reset_noise=float(evaluation['reset_noise']) if k else 0.0)
                load = []
                sim.add_observer(0.01, lambda s: load.append(s.servo_load()))
                try:
                    score, ok = play_trial(sim, args.context, t, q, table, profile, settings, learner.repeats,
                                           evaluation['criteria'])
                finally:
                    sim.close()
                e = score.measurement
                print(f'{f:8.2f} {m:5.2f} {k:4d}  {score.outcome:<7} {1000 * e.d_fwd:9.0f} '
                      f'{math.degrees(e.heading_change):9.1f} {100 * np.mean(np.array(load) > SATURATED):12.1f} '
                      f'{math.degrees(e.tracking_error):13.1f}  {"yes" if ok else "NO"}')


if __name__ == '__main__':
    main()
