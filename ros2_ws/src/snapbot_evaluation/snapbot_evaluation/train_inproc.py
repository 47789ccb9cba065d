#!/usr/bin/env python3
"""Train DLPG on the simulated Snapbot in one process, without ROS.

The same run directory, trainer, curriculum and episode runner as the node
graph (scripts/train_sim.sh), with the simulator called directly instead of
through the reward and sim nodes: for sweeps of settings and seeds, several
times faster than the graph. The graph stays the main job.

    source scripts/env.sh
    scripts/run_node.sh snapbot_evaluation train_inproc runs/fast-s0 --seed 0
    scripts/run_node.sh snapbot_evaluation train_inproc runs/x --set noise_std=0.3 --stages curriculum_1:300,curriculum_2:300
    scripts/run_node.sh snapbot_evaluation train_inproc runs/nominal --seed 0 --nominal
    scripts/run_node.sh snapbot_evaluation train_inproc runs/ft --variant servos_weak --fine-tune ros2_ws/src/dlpg_learner/policies/snapbot_gaits --evaluate
    scripts/run_node.sh snapbot_evaluation train_inproc runs/carry --carry stance

--carry: each episode starts where the last one left the robot, as with the
robot's reset (no walk-back: a robot that fell, leans past start_tilt or
stands outside the workspace is put back by the sim's reset, as a person
would); `stance` keeps the legs as the last gait left them (the reward
node's `reset: workspace`), `home` moves them home first, slowly.
"""
from __future__ import annotations

import argparse
import json
import math
import time

import torch

from dlpg.trainer import load_config
from dlpg_learner.run import TrainingRun, stages_from_params
from dlpg_learner.settings import LearnerSettings
from snapbot_description import load_joint_table
from snapbot_episode.episode import EpisodeFailed, EpisodeRunner, legs_home
from snapbot_episode.rewards import load_contexts, load_reward_profiles
from snapbot_episode.settings import RewardSettings
from snapbot_evaluation.evaluate import evaluate_run
from snapbot_evaluation.shield import ModelShield
from snapbot_evaluation.sim_io import SimIO
from snapbot_ros.settings import node_defaults, parse_overrides
from snapbot_sim.simulator import SnapbotSim
from snapbot_sim.variants import variant


def stage_overrides(spec: str | None) -> dict:
    """profile:episodes,... -> learner_node parameters of those stages."""
    if not spec:
        return {}
    pairs = [s.split(':') for s in spec.split(',')]
    return {'stage_profiles': [p for p, _ in pairs], 'stage_episodes': [int(n) for _, n in pairs],
            'stage_noise_std': [], 'stage_prior_prob': []}


def in_place(io: SimIO, reward: RewardSettings) -> bool:
    """Whether an episode may start where the robot stands (the reward node's
    reset: workspace): upright within start_tilt, inside the workspace."""
    x, y, _ = io.sim.body_pose()
    x0, x1, y0, y1 = reward.workspace
    return io.sim.tilt() <= reward.start_tilt and x0 <= x <= x1 and y0 <= y <= y1


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('run_dir')
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                    help='a DLPG setting (config/dlpg.yaml), YAML value')
    ap.add_argument('--sim', action='append', default=[], metavar='KEY=VALUE',
                    help='a sim setting (snapbot_sim config/sim.yaml), YAML value')
    ap.add_argument('--nominal', action='store_true',
                    help="train on the nominal sim, without snapbot_sim's config/training.yaml")
    ap.add_argument('--stages', help='profile:episodes,... (default: learner_node.yaml)')
    ap.add_argument('--evaluate', action='store_true',
                    help='run the evaluator after every update (RUN_DIR/evaluations.jsonl)')
    ap.add_argument('--variant', help='train on this robot (snapbot_sim config/variants.yaml) as it is, as '
                                      'train_sim.sh --variant; --evaluate plays on it too')
    ap.add_argument('--carry', choices=('stance', 'home'),
                    help="start each episode where the last left the robot (the module's docstring)")
    ap.add_argument('--shield', action='store_true',
                    help="play each policy path on the model first and drop those it tips past "
                         "shield_tilt (learner_node.yaml), as the learner's shield:=true")
    ap.add_argument('--fine-tune', metavar='FROM', help="start from this run's or policy.pt's weights with "
                                                         "fine_tune.yaml's schedule, as train_sim.sh --fine-tune")
    args = ap.parse_args()

    learner = LearnerSettings.from_values().as_dict()
    if args.fine_tune:
        learner.update(node_defaults('dlpg_learner', 'fine_tune.yaml'), start_from=args.fine_tune)
    torch.set_num_threads(learner['torch_threads'])  # as the learner node does
    overrides = parse_overrides(args.set, '--set')
    config = load_config(None, learner['dlpg_section'], seed=args.seed, **overrides)
    table = load_joint_table()
    profiles = load_reward_profiles()
    stages = stages_from_params({**learner, **stage_overrides(args.stages)}, profiles)
    run = TrainingRun(args.run_dir, config, stages, load_contexts(), table, learner['rate'], learner['repeats'],
                      start_from=learner['start_from'])
    reward = RewardSettings.from_values()
    settings = reward.episode_settings()
    # The sim as train_sim.sh starts it: training.yaml's randomisation, the learner's seed;
    # a variant as it is (the model and the variant's parameters, nothing drawn).
    if args.variant:
        sim_overrides = dict(variant(args.variant))
    else:
        sim_overrides = {} if args.nominal else node_defaults('snapbot_sim', 'training.yaml')
    sim_overrides.update(parse_overrides(args.sim, '--sim'))
    io = SimIO(SnapbotSim(**{'seed': args.seed, **sim_overrides}))
    runner = EpisodeRunner(io, table, settings)
    shield = ModelShield(learner['shield_tilt'], settings, profiles, learner['repeats'], table) if args.shield else None
    t0, outcomes, carries = time.time(), [], 0
    while not run.done():
        ep = run.next_episode(shield=shield, tries=learner['shield_tries'])
        try:
            carried = bool(args.carry) and bool(outcomes) and in_place(io, reward)
            carries += carried
            if carried and args.carry == 'home':
                legs_home(io, table, settings.lead_in_time, settings.settle_time, settings.pose_timeout)
            r = runner.run(profiles[ep.profile], ep.context, ep.times, ep.positions, learner['repeats'],
                           skip_reset=carried)
            stats = run.record(ep, r.score.reward.total, r.score.valid, r.score.log())
            outcomes.append(r.score.outcome)
        except EpisodeFailed as e:
            stats = run.record(ep, 0.0, False, {'outcome': 'invalid', 'message': str(e)})
            outcomes.append('invalid')
        if stats is not None and args.evaluate:
            ev = evaluate_run(run, profiles, settings, variant_name=args.variant or '')
            print(json.dumps({'evaluation': {c: f"{v['passed']}/{v['trials']}" for c, v in ev['summary'].items()}}))
        if stats is not None:
            falls = outcomes[-config.rollouts_per_update:].count('fall')
            print(json.dumps({'step': stats['step'], 'episodes': stats['episodes'],
                              'reward_mean': round(stats['reward_mean'], 1), 'falls': falls,
                              'noise': round(stats['noise_std'], 3), 'kl': round(stats.get('kl', math.nan), 3),
                              'wall_s': round(time.time() - t0, 1), **({'shielded': run.shielded} if shield else {}),
                              **({'carried': carries} if args.carry else {})}), flush=True)


if __name__ == '__main__':
    main()
