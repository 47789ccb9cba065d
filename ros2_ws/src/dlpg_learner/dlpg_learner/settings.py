"""The learner node's settings (ROS-free): typed, checked, their defaults and
meanings in config/learner_node.yaml (checked as snapbot_episode.settings
explains for the reward node's).
"""
from __future__ import annotations

import importlib.util
from dataclasses import dataclass

from snapbot_description.trajectory import MAX_REPEATS
from snapbot_episode.rewards import load_reward_profiles
from snapbot_ros.settings import NodeSettings, one_of, require


@dataclass(frozen=True)
class LearnerSettings(NodeSettings):
    """learner_node: the run, its curriculum and its workers (s, Hz).
    Meaning of each field: the comments of config/learner_node.yaml."""

    CONFIG = ('dlpg_learner', 'learner_node.yaml')
    # The run (its directory, config, curriculum, workers) is fixed when the node starts.
    READ_ONLY = frozenset({'mode', 'run_dir', 'resume', 'start_from', 'dlpg_config', 'dlpg_section', 'seed',
                           'stage_profiles',
                           'stage_episodes', 'stage_noise_std', 'stage_prior_prob', 'repeats', 'rate',
                           'workers', 'torch_threads'})
    RANGES = {'seed': (-1, 2**31 - 1), 'repeats': (1, MAX_REPEATS), 'rate': (1.0, 1000.0),
              'episode_timeout': (1.0, 86_400.0), 'max_failures_in_a_row': (1, 100_000), 'torch_threads': (1, 256),
              'progress_period': (0.1, 3600.0), 'walk_back_reach': (0.0, 10.0), 'walk_back_turn_reach': (0.0, 10.0),
              'walk_back_heading': (0.01, 3.1), 'walk_back_max_steps': (1, 1000), 'walk_back_own_after': (0, 1000),
              'shield_tilt': (0.01, 3.1416), 'shield_tries': (1, 100)}

    mode: str                      # 'train' (Algorithm 1) or 'deploy' (play the policy on command)
    on_busy: str                   # deploy, a command while one waits: 'queue' drops it, 'replace' takes its place
    run_dir: str                   # '' = a new runs/sim-YYYYmmdd-HHMMSS-seedN
    resume: bool                   # continue the run in run_dir; never implied
    start_from: str                # '' = from scratch; a run or a policy.pt whose weights a new run starts with
    dlpg_config: str               # '' = config/dlpg.yaml
    dlpg_section: str              # its section: 'dlpg', or 'fine_tune'
    seed: int                      # -1 = the DLPG config's
    stage_profiles: tuple[str, ...]   # the curriculum: a reward profile a stage ...
    stage_episodes: tuple[int, ...]   # ... and its valid episodes
    stage_noise_std: tuple[float, ...]   # exploration at each stage's start (a shorter list repeats its last)
    stage_prior_prob: tuple[float, ...]
    repeats: int                   # cycles of the trajectory per episode
    rate: float                    # Hz of trajectory points
    workers: tuple[str, ...]       # namespaces of reward nodes ('' = /dlpg/run_episode)
    walk_back: bool                # between episodes, walk the robot to where the next one stays in view
    walk_back_reach: float         # m ahead that must lie in view
    walk_back_turn_reach: float    # m around that must lie in view before a turn
    context_from_place: bool       # walk_back: each context's share of a batch, a ready one first
    walk_back_heading: float       # rad: facing the middle within this, walk; else turn
    walk_back_max_steps: int       # gait cycles at most a walk-back
    walk_back_own_after: int       # a context's last N policy episodes meet its criteria: walk back with it; 0 = never
    episode_timeout: float         # s for one episode, reset included
    max_failures_in_a_row: int     # then stop: something is broken
    progress_period: float         # s between progress lines
    evaluate_every_update: bool    # play the policy in perturbed in-process sims after each update
    evaluate_variant: str          # ... of this robot variant (snapbot_sim config/variants.yaml); '' = the model
    shield: bool                   # play each policy path on the model first; drop one that tips there
    shield_tilt: float             # rad: tipping past this on the model is unsafe
    shield_tries: int              # paths drawn at most for one episode; the last plays whatever the model says
    torch_threads: int             # torch's intra-op threads, set at start

    def check(self) -> None:
        one_of('mode', self.mode, ('train', 'deploy'))
        one_of('on_busy', self.on_busy, ('queue', 'replace'))
        require(self.mode != 'deploy' or bool(self.run_dir),
                'deploy: run_dir is required (the run whose policy to play)')
        require(not (self.mode == 'deploy' and self.start_from),
                'deploy plays run_dir\'s policy; start_from is for a new training run')
        require(len(self.workers) >= 1, "workers must name at least one worker ('' = dlpg/run_episode)")
        for name in ('evaluate_every_update', 'shield'):
            require(not getattr(self, name) or importlib.util.find_spec('snapbot_evaluation') is not None,
                    f'{name} needs the package snapbot_evaluation (the sim computer\'s), which is not installed here')
        if self.evaluate_every_update and self.evaluate_variant:
            # The sim computer's, as snapbot_evaluation (which depends on it): not a learner dependency.
            variants = importlib.import_module('snapbot_sim.variants')
            try:
                variants.variant(self.evaluate_variant)
            except ValueError as e:
                require(False, f'evaluate_variant: {e}')
        from dlpg_learner.run import stages_from_params  # torch: not for the reward node
        stages = stages_from_params(self.as_dict(), load_reward_profiles())
        require(all(s.episodes > 0 for s in stages), f'stage_episodes must be positive, got {list(self.stage_episodes)}')
