"""One episode as the reward node runs it, ROS-free: the lead-in to the
trajectory's first point, the pose track, and the score with its validity.

An episode is valid for learning only when the measurement can be trusted:
the trajectory ran to the end, and the robot was seen often enough (poses
present from start to end, no gap longer than ``max_pose_gap``). An invalid
episode is still reported and kept on disk, never learned from.
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np

from dlpg_learner.rewards import EpisodeMeasurement, Reward, RewardProfile, measure


def lead_in(current: np.ndarray, target: np.ndarray, max_speed: np.ndarray,
            min_duration: float = 0.5, rate: float = 20.0) -> tuple[np.ndarray, np.ndarray]:
    """A smooth move from the current joints to the trajectory's first point.

    Without it the first command of an episode could ask a servo for a jump
    across its whole range. Cosine easing starts and ends at rest; the
    duration is long enough that no joint exceeds half its speed limit.
    Returns (times from 1/rate s, positions), ending exactly at ``target``.
    """
    current, target = np.asarray(current, float), np.asarray(target, float)
    peak = np.max(np.abs(target - current) * (math.pi / 2) / (0.5 * np.asarray(max_speed, float)))
    duration = max(min_duration, float(peak))
    n = max(2, int(math.ceil(duration * rate)))
    t = np.arange(1, n + 1) / rate
    s = 0.5 - 0.5 * np.cos(np.pi * t / t[-1])
    return t, current + s[:, None] * (target - current)


class PoseTrack:
    """Poses (stamp s, x m, y m, yaw rad) as they arrive, thread-safe."""

    def __init__(self):
        self._lock = threading.Lock()
        self._poses: list[tuple[float, float, float, float]] = []

    def add(self, stamp: float, x: float, y: float, yaw: float) -> None:
        with self._lock:
            self._poses.append((float(stamp), float(x), float(y), float(yaw)))

    def clear(self) -> None:
        with self._lock:
            self._poses.clear()

    def latest(self) -> tuple[float, float, float, float] | None:
        with self._lock:
            return self._poses[-1] if self._poses else None

    def __len__(self) -> int:
        with self._lock:
            return len(self._poses)

    def array(self) -> np.ndarray:
        """(N, 4) of stamp, x, y, yaw."""
        with self._lock:
            return np.array(self._poses, dtype=float).reshape(-1, 4)


@dataclass(frozen=True)
class Score:
    reward: Reward
    measurement: EpisodeMeasurement
    valid: bool
    message: str
    start: np.ndarray   # (x, y, yaw)
    end: np.ndarray


def score_episode(profile: RewardProfile, context: str, track: np.ndarray,
                  tracking_error: float, executed: bool, exec_message: str = '',
                  min_poses: int = 5, max_pose_gap: float = 1.0) -> Score:
    """Reward of one episode from its pose track (N, 4: stamp, x, y, yaw).

    Whatever goes wrong, a Score comes back (zero reward when nothing could
    be measured) with ``valid`` False and the reason.
    """
    track = np.asarray(track, float).reshape(-1, 4)
    problems = []
    if not executed:
        problems.append(f'trajectory failed: {exec_message}')
    if len(track) < min_poses:
        problems.append(f'robot seen in {len(track)} poses, fewer than {min_poses} (markers lost?)')
    elif len(track) > 1:
        gap = float(np.max(np.diff(track[:, 0])))
        if gap > max_pose_gap:
            problems.append(f'no pose for {gap:.2f} s (more than {max_pose_gap} s): markers lost')
    if not math.isfinite(tracking_error):
        problems.append('tracking error not measured')
        tracking_error = 0.0
    if len(track) >= 2:
        m = measure(track[:, 1:], tracking_error)
        start, end = track[0, 1:], track[-1, 1:]
    else:
        m = EpisodeMeasurement(0.0, 0.0, 0.0, tracking_error)
        start = end = track[0, 1:] if len(track) else np.zeros(3)
    r = profile(context, m)
    return Score(r, m, not problems, '; '.join(problems), start, end)
