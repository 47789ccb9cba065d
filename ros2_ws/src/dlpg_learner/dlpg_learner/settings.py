"""The reward node's and the learner node's settings (ROS-free): typed, checked,
their defaults in config/reward_node.yaml and config/learner_node.yaml.

The node declares one parameter per field (snapbot_ros.parameters); a value
refused here stops the node at start-up and is refused when set at run time.
Fields in READ_ONLY shape what the node built at start-up and cannot change
while it runs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from dlpg_learner.episode import EpisodeSettings, episode_settings
from dlpg_learner.rewards import load_reward_profiles
from snapbot_description.trajectory import MAX_REPEATS
from snapbot_ros.params import NodeSettings, require


def _box(name: str, box: tuple) -> None:
    require(len(box) == 4 and box[0] < box[1] and box[2] < box[3],
            f'{name} must be [xmin, xmax, ymin, ymax] with min < max, got {list(box)}')


def _one_of(name: str, value: str, choices) -> None:
    names = [repr(c) for c in choices]
    require(value in choices, f'{name} must be {", ".join(names[:-1])} or {names[-1]}, got {value!r}')


@dataclass(frozen=True)
class RewardSettings(NodeSettings):
    """reward_node: how an episode is run, measured and scored (SI units).
    Meaning of each field: the comments of config/reward_node.yaml."""

    CONFIG = ('dlpg_learner', 'reward_node.yaml')
    # Subscriptions and clients are made at start-up.
    READ_ONLY = frozenset({'pose_topic', 'tilt_topic', 'action', 'reset_service'})

    pose_topic: str                # geometry_msgs/PoseStamped: the localizer's or the sim's ground truth
    tilt_topic: str                # sensor_msgs/Imu of the torso, its tilt from the vertical; '' = none (the robot)
    action: str                    # ExecuteTrajectory of the driver or the sim
    reset: str                     # between episodes: 'sim' (reset_service), 'workspace' (wait), 'none'
    reset_service: str
    workspace: tuple[float, ...]   # m, xmin xmax ymin ymax where a reset waits for the robot at rest
    reset_timeout: float           # s
    default_profile: str           # reward profile of a request that names none
    lead_in_time: float            # s at least, to move to the first point
    settle_time: float             # s after the motion before the end pose
    lead_in_hold: float            # s holding the first point between the lead-in and the episode
    pose_timeout: float            # s to wait for a fresh pose
    min_poses: int                 # fewer in an episode: invalid
    max_pose_gap: float            # s without a pose: markers lost
    fall_tilt: float               # rad: tilted further is a fall
    view: tuple[float, ...]        # m, xmin xmax ymin ymax of the floor the camera sees at marker height
    view_margin: float             # m: markers lost this near the view's edge = walked out
    action_timeout_margin: float   # s on top of a trajectory's duration

    def __post_init__(self):
        """[] for workspace or view: the sim's, so that the graph on the sim needs
        them stated nowhere else (the robot's come from its own parameters)."""
        from snapbot_sim.simulator import SimConfig
        if not self.workspace or not self.view:
            sim = SimConfig.from_values()
        if not self.workspace:
            object.__setattr__(self, 'workspace', sim.operator_area)
        if not self.view:
            from snapbot_localizer.localizer import LocalizerSettings
            object.__setattr__(self, 'view', sim.floor_view(LocalizerSettings.from_values().marker_height))

    def check(self) -> None:
        require(bool(self.pose_topic) and bool(self.action), 'pose_topic and action must be names')
        _one_of('reset', self.reset, ('sim', 'workspace', 'none'))
        require(self.reset != 'sim' or bool(self.reset_service), "reset 'sim' needs a reset_service")
        _box('workspace', self.workspace)
        profiles = load_reward_profiles()
        _one_of('default_profile', self.default_profile, sorted(profiles))
        for name in ('reset_timeout', 'pose_timeout', 'action_timeout_margin'):
            require(getattr(self, name) > 0, f'{name} must be positive, got {getattr(self, name)}')
        for name in ('lead_in_time', 'settle_time', 'lead_in_hold', 'view_margin'):
            require(getattr(self, name) >= 0, f'{name} must be >= 0, got {getattr(self, name)}')
        _box('view', self.view)
        require(self.min_poses >= 2, f'min_poses must be >= 2, got {self.min_poses}')
        require(self.max_pose_gap > 0, f'max_pose_gap must be positive, got {self.max_pose_gap}')
        require(0 < self.fall_tilt <= math.pi, f'fall_tilt must be in (0, pi] rad, got {self.fall_tilt}')

    def episode_settings(self) -> EpisodeSettings:
        """What an EpisodeRunner needs of these (the node's, the in-process trainer's)."""
        return episode_settings(self.as_dict())


@dataclass(frozen=True)
class LearnerSettings(NodeSettings):
    """learner_node: the run, its curriculum and its workers (s, Hz).
    Meaning of each field: the comments of config/learner_node.yaml."""

    CONFIG = ('dlpg_learner', 'learner_node.yaml')
    # The run (its directory, config, curriculum, workers) is fixed when the node starts.
    READ_ONLY = frozenset({'mode', 'run_dir', 'resume', 'dlpg_config', 'seed', 'stage_profiles',
                           'stage_episodes', 'stage_noise_std', 'stage_prior_prob', 'repeats', 'rate',
                           'workers', 'torch_threads'})

    mode: str                      # 'train' (Algorithm 1) or 'deploy' (play the policy on command)
    on_busy: str                   # deploy, a command while one waits: 'queue' drops it, 'replace' takes its place
    run_dir: str                   # '' = a new runs/sim-YYYYmmdd-HHMMSS-seedN
    resume: bool                   # continue the run in run_dir; never implied
    dlpg_config: str               # '' = config/dlpg.yaml
    seed: int                      # -1 = the DLPG config's
    stage_profiles: tuple[str, ...]   # the curriculum: a reward profile a stage ...
    stage_episodes: tuple[int, ...]   # ... and its valid episodes
    stage_noise_std: tuple[float, ...]   # exploration at each stage's start (a shorter list repeats its last)
    stage_prior_prob: tuple[float, ...]
    repeats: int                   # cycles of the trajectory per episode
    rate: float                    # Hz of trajectory points
    workers: tuple[str, ...]       # namespaces of reward nodes ('' = /dlpg/run_episode)
    episode_timeout: float         # s for one episode, reset included
    max_failures_in_a_row: int     # then stop: something is broken
    evaluate_every_update: bool    # play the policy in perturbed in-process sims after each update
    torch_threads: int             # torch's intra-op threads, set at start

    def check(self) -> None:
        _one_of('mode', self.mode, ('train', 'deploy'))
        _one_of('on_busy', self.on_busy, ('queue', 'replace'))
        require(self.mode != 'deploy' or bool(self.run_dir),
                'deploy: run_dir is required (the run whose policy to play)')
        require(self.seed >= -1, f"seed must be -1 (the DLPG config's) or a non-negative integer, got {self.seed}")
        require(1 <= self.repeats <= MAX_REPEATS, f'repeats must be 1 to {MAX_REPEATS}, got {self.repeats}')
        require(self.rate > 0, f'rate must be positive, got {self.rate}')
        require(len(self.workers) >= 1, "workers must name at least one worker ('' = dlpg/run_episode)")
        require(self.episode_timeout > 0, f'episode_timeout must be positive, got {self.episode_timeout}')
        require(self.max_failures_in_a_row >= 1,
                f'max_failures_in_a_row must be at least 1, got {self.max_failures_in_a_row}')
        require(self.torch_threads >= 1, f'torch_threads must be at least 1, got {self.torch_threads}')
        from dlpg_learner.run import stages_from_params  # torch: not for the reward node
        stages = stages_from_params(self.as_dict(), load_reward_profiles())
        require(all(s.episodes > 0 for s in stages), f'stage_episodes must be positive, got {list(self.stage_episodes)}')
