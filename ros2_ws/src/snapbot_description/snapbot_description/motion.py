"""One planner for every smooth move to a pose, ROS-free.

The reward node's lead-in to a trajectory's first point, the driver's
approach to a plan's first point and its go-home all move the joints from
where they are to a pose; each is a cosine-eased move from this module.
"""
from __future__ import annotations

import math

import numpy as np


def smooth_move(current, target, peak_speed, rate: float,
                min_duration: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """A move from ``current`` to ``target`` (rad, joint order) that starts and
    ends at rest, no joint faster than ``peak_speed`` (rad/s, one for all or
    one a joint).

    Cosine easing, s(t) = (1 - cos(pi t / T)) / 2: its peak speed is pi/2 times
    the mean, so T is at least pi/2 x distance / peak_speed of every joint,
    and at least ``min_duration``; T is rounded up to whole periods of
    ``rate`` (Hz), at least two. Returns (times 1/rate, 2/rate, ... T s;
    positions (N, J)), the last point exactly ``target``.
    """
    current, target = np.asarray(current, float), np.asarray(target, float)
    speed = np.broadcast_to(np.asarray(peak_speed, float), current.shape)
    if current.shape != target.shape or current.ndim != 1:
        raise ValueError(f'current {current.shape} and target {target.shape} must be one pose each')
    if not (np.all(speed > 0) and math.isfinite(rate) and rate > 0):
        raise ValueError(f'peak_speed ({peak_speed}) and rate ({rate}) must be positive')
    if not (np.isfinite(current).all() and np.isfinite(target).all()):
        raise ValueError('current and target must be finite')
    needed = float(np.max(np.abs(target - current) * (math.pi / 2) / speed)) if current.size else 0.0
    duration = max(float(min_duration), needed)
    n = max(2, int(math.ceil(duration * rate)))
    t = np.arange(1, n + 1) / rate
    s = 0.5 - 0.5 * np.cos(np.pi * t / t[-1])
    q = current + s[:, None] * (target - current)
    q[-1] = target
    return t, q
