"""The model shield, ROS-free: an exploration path played on the model before the robot.

Falls while learning are the band's noise around gaits that already work,
and the model sees most of them coming (docs/gaits.md, the model shield).
So the learner plays each policy proposal here first, in-process, in a
fraction of its robot time, and one that tips past ``tilt`` on the model
(or falls there) is not played on the robot, nor learned from: another is
drawn (dlpg_learner.run.TrainingRun.next_episode). The model is the user's
MJCF: it knows nothing of the robot's own mass or servos.
"""
from __future__ import annotations

from dataclasses import dataclass

from snapbot_description import JointTable, load_joint_table
from snapbot_episode.episode import EpisodeFailed, EpisodeRunner, EpisodeSettings
from snapbot_episode.rewards import RewardProfile
from snapbot_evaluation.sim_io import SimIO


@dataclass(frozen=True)
class Verdict:
    safe: bool
    outcome: str        # the model's: valid, fall, truncated; invalid if it could not be played
    max_tilt: float     # rad, the model's torso tilt at most


class ModelShield:
    """Plays an episode's trajectory on the model (the nominal sim, reset
    exactly, no randomisation) through the reward node's EpisodeRunner, and
    judges it: safe unless it fell or tilted past ``tilt`` (rad) there."""

    def __init__(self, tilt: float, settings: EpisodeSettings, profiles: dict[str, RewardProfile],
                 repeats: int, table: JointTable | None = None):
        from snapbot_sim.simulator import SnapbotSim
        self.tilt, self.profiles, self.repeats = float(tilt), profiles, int(repeats)
        self.sim = SnapbotSim()
        self.runner = EpisodeRunner(SimIO(self.sim), table or load_joint_table(), settings)

    def __call__(self, context: str, profile: str, times, positions) -> Verdict:
        try:
            s = self.runner.run(self.profiles[profile], context, times, positions, self.repeats).score
        except EpisodeFailed:
            return Verdict(True, 'invalid', float('nan'))   # the model could not tell: the robot decides
        return Verdict(s.outcome != 'fall' and s.max_tilt <= self.tilt, s.outcome, float(s.max_tilt))

    def close(self) -> None:
        self.sim.close()
