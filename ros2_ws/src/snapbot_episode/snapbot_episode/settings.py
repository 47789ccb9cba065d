"""The reward node's settings (ROS-free): typed, checked, their defaults and
meanings in config/reward_node.yaml.

The node declares one parameter per field (snapbot_ros.node_parameters); a value
refused here stops the node at start-up and is refused when set at run time.
Fields in READ_ONLY shape what the node built at start-up and cannot change
while it runs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from snapbot_episode.episode import EpisodeSettings, episode_settings
from snapbot_episode.rewards import load_reward_profiles
from snapbot_ros.settings import NodeSettings, one_of, require


def _box(name: str, box: tuple) -> None:
    require(len(box) == 4 and box[0] < box[1] and box[2] < box[3],
            f'{name} must be [xmin, xmax, ymin, ymax] with min < max, got {list(box)}')


@dataclass(frozen=True)
class RewardSettings(NodeSettings):
    """reward_node: how an episode is run, measured and scored (SI units).
    Meaning of each field: the comments of config/reward_node.yaml."""

    CONFIG = ('snapbot_episode', 'reward_node.yaml')
    # Subscriptions and clients are made at start-up.
    READ_ONLY = frozenset({'pose_topic', 'tilt_topic', 'action', 'reset_service'})
    RANGES = {'reset_timeout': (0.1, 3600.0), 'operator_after': (0.0, 3600.0), 'pose_timeout': (0.1, 600.0),
              'action_timeout_margin': (0.1, 600.0), 'lead_in_time': (0.0, 10.0),
              'settle_time': (0.0, 10.0), 'lead_in_hold': (0.0, 10.0), 'view_margin': (0.0, 1.0),
              'min_poses': (2, 100_000), 'max_pose_gap': (0.01, 60.0), 'fall_tilt': (0.01, math.pi),
              'guard_tilt': (0.01, math.pi), 'start_tilt': (0.01, math.pi)}

    pose_topic: str                # geometry_msgs/PoseStamped: the localizer's or the sim's ground truth
    tilt_topic: str                # sensor_msgs/Imu of the torso (the sim's, the markers'); '' = none
    action: str                    # ExecuteTrajectory of the driver or the sim
    reset: str                     # between episodes: 'sim' (reset_service), 'workspace' (wait), 'none'
    reset_service: str
    workspace: tuple[float, ...]   # m, xmin xmax ymin ymax where a reset waits for the robot at rest
    reset_timeout: float           # s
    operator_after: float          # s out of place before the operator is called
    default_profile: str           # reward profile of a request that names none
    lead_in_time: float            # s at least, to move to the first point
    settle_time: float             # s after the motion before the end pose
    lead_in_hold: float            # s holding the first point between the lead-in and the episode
    pose_timeout: float            # s to wait for a fresh pose
    min_poses: int                 # fewer in an episode: invalid
    max_pose_gap: float            # s without a pose: markers lost
    fall_tilt: float               # rad: tilted further is a fall
    guard_tilt: float              # rad: tipping further mid-trajectory stops it (a caught fall); pi: no guard
    start_tilt: float              # rad: leaning further at rest, no episode starts from it
    view: tuple[float, ...]        # m, xmin xmax ymin ymax of the floor the camera sees at marker height
    view_margin: float             # m: markers lost this near the view's edge = walked out
    action_timeout_margin: float   # s on top of a trajectory's duration

    def __post_init__(self):
        """[] for view: what the sim's ceiling camera sees (its calibration in
        snapbot_localizer config/) at the localizer's marker height, so that the
        graph on the sim states it nowhere else; the robot's camera gives its own."""
        if not self.view:
            from snapbot_localizer.localizer import LocalizerSettings
            settings = LocalizerSettings.from_values()
            object.__setattr__(self, 'view', settings.calibration().floor_view(settings.marker_height))

    def check(self) -> None:
        require(bool(self.pose_topic) and bool(self.action), 'pose_topic and action must be names')
        one_of('reset', self.reset, ('sim', 'workspace', 'none'))
        require(self.reset != 'sim' or bool(self.reset_service), "reset 'sim' needs a reset_service")
        _box('workspace', self.workspace)
        profiles = load_reward_profiles()
        one_of('default_profile', self.default_profile, sorted(profiles))
        _box('view', self.view)

    def episode_settings(self) -> EpisodeSettings:
        """What an EpisodeRunner needs of these (the node's, the in-process trainer's)."""
        return episode_settings(self.as_dict())
