"""Snapbot's episode reward (the paper's section IV-B, Table I), ROS-free.

Measurements come in SI units (m, rad) from the pose track and the trajectory player;
the formulas use the paper's units (mm, degrees, ticks of a 0..1024 servo over
300 degrees), converted here and nowhere else.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from snapbot_description import load_joint_table, share_dir


@dataclass(frozen=True)
class EpisodeMeasurement:
    """What one episode did, in SI units (REP 103: yaw CCW positive)."""

    d_fwd: float            # m, displacement along the start heading
    d_total: float          # m, path length of the floor track
    heading_change: float   # rad, unwrapped, end minus start
    tracking_error: float   # rad, largest servo tracking error


@dataclass(frozen=True)
class Reward:
    total: float
    r_fwd: float
    r_rot: float
    r_mov: float
    r_track: float


def measure(poses: np.ndarray, tracking_error: float) -> EpisodeMeasurement:
    """From a pose track (N, 3) of (x m, y m, yaw rad), N >= 2.

    The heading change sums wrapped step differences, so a turn past 180
    degrees is not folded back; poses must be dense enough that the robot
    turns less than half a turn between two of them.
    """
    p = np.asarray(poses, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 2:
        raise ValueError(f'a pose track needs at least 2 poses of (x, y, yaw), got shape {p.shape}')
    if not np.all(np.isfinite(p)):
        raise ValueError('the pose track has non-finite values')
    if not math.isfinite(tracking_error) or tracking_error < 0:
        raise ValueError(f'tracking error must be a finite non-negative number, got {tracking_error}')
    x0, y0, yaw0 = p[0]
    d_fwd = (p[-1, 0] - x0) * math.cos(yaw0) + (p[-1, 1] - y0) * math.sin(yaw0)
    d_total = float(np.sum(np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1]))))
    dyaw = np.angle(np.exp(1j * np.diff(p[:, 2])))
    return EpisodeMeasurement(float(d_fwd), d_total, float(np.sum(dyaw)), float(tracking_error))


@dataclass(frozen=True)
class RewardProfile:
    name: str
    alpha: dict[str, float]
    beta: dict[str, float]
    d_offset: float   # mm
    mov_gain: float
    track_gain: float
    track_threshold: float  # ticks
    ticks_per_rad: float
    fall_reward: float = 0.0  # the reward of an episode in which the robot fell

    def __call__(self, context: str, m: EpisodeMeasurement) -> Reward:
        if context not in self.alpha:
            raise ValueError(f'unknown context {context!r}; expected one of {sorted(self.alpha)}')
        d_fwd_mm = 1000.0 * m.d_fwd
        dtheta_deg = math.degrees(m.heading_change)
        r_fwd = self.alpha[context] * (d_fwd_mm - self.d_offset)
        r_rot = self.beta[context] * (abs(dtheta_deg) if context == 'go_straight' else dtheta_deg)
        r_mov = self.mov_gain * 1000.0 * m.d_total
        r_track = self.track_gain * max(0.0, m.tracking_error * self.ticks_per_rad - self.track_threshold)
        return Reward(r_fwd + r_rot + r_mov + r_track, r_fwd, r_rot, r_mov, r_track)


def _profiles_path(path):
    return Path(path) if path is not None else share_dir('snapbot_episode') / 'config' / 'reward_profiles.yaml'


def load_contexts(path: str | Path | None = None) -> list[str]:
    """Context names in one-hot order (the paper: [1,0,0] is turn left)."""
    with open(_profiles_path(path)) as f:
        return list(yaml.safe_load(f)['contexts'])


def load_mirror_contexts(path: str | Path | None = None) -> list[int]:
    """Index of each context's mirror image, in one-hot order."""
    with open(_profiles_path(path)) as f:
        cfg = yaml.safe_load(f)
    contexts, mirror = list(cfg['contexts']), cfg['mirror_contexts']
    if sorted(mirror) != sorted(contexts) or any(mirror[mirror[c]] != c for c in contexts):
        raise ValueError(f'mirror_contexts must pair each of {contexts} with one of them, both ways')
    return [contexts.index(mirror[c]) for c in contexts]


def load_criteria(path: str | Path | None = None) -> dict[str, dict[str, float]]:
    """{context: {min_d_fwd, max_abs_heading, min_heading, max_heading}} (any of them; m, rad)."""
    with open(_profiles_path(path)) as f:
        cfg = yaml.safe_load(f)
    if sorted(cfg['criteria']) != sorted(cfg['contexts']):
        raise ValueError(f"criteria must give one entry for each of {cfg['contexts']}")
    return {c: {k: float(v) for k, v in entry.items()} for c, entry in cfg['criteria'].items()}


def meets(context: str, criteria: dict, d_fwd: float, heading: float) -> bool:
    """Whether one play of a gait (its d_fwd m, heading change rad) meets its
    context's criteria; a fall is checked apart."""
    c = criteria[context]
    return (d_fwd >= c.get('min_d_fwd', -math.inf)
            and abs(heading) <= c.get('max_abs_heading', math.inf)
            and heading >= c.get('min_heading', -math.inf)
            and heading <= c.get('max_heading', math.inf))


def load_reward_profiles(path: str | Path | None = None) -> dict[str, RewardProfile]:
    """All profiles of config/reward_profiles.yaml, by name."""
    with open(_profiles_path(path)) as f:
        cfg = yaml.safe_load(f)
    contexts = list(cfg['contexts'])
    ticks_per_rad = 1.0 / load_joint_table().servo_tick
    profiles = {}
    for name, p in cfg['profiles'].items():
        for key in ('alpha', 'beta'):
            if sorted(p[key]) != sorted(contexts):
                raise ValueError(f'profile {name!r}: {key} must give a value for each of {contexts}')
        for c, m in (cfg.get('mirror_contexts') or {}).items():
            # The mirror image of an episode must earn what it earned.
            if c != m and (p['alpha'][c] != p['alpha'][m] or p['beta'][c] != -p['beta'][m]):
                raise ValueError(f'profile {name!r}: {c} and its mirror {m} need alpha equal and beta opposite')
        profiles[name] = RewardProfile(
            name, {c: float(p['alpha'][c]) for c in contexts}, {c: float(p['beta'][c]) for c in contexts},
            float(p['d_offset']), float(cfg['mov_gain']), float(cfg['track_gain']),
            float(cfg['track_threshold']), ticks_per_rad, float(p['fall_reward']))
    return profiles


def reward_profile(name: str, path: str | Path | None = None) -> RewardProfile:
    profiles = load_reward_profiles(path)
    if name not in profiles:
        raise ValueError(f'unknown reward profile {name!r}; known: {sorted(profiles)}')
    return profiles[name]
