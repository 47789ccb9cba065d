"""The trajectory contract of /snapbot/execute_trajectory, ROS-free.

The driver and the sim both turn a goal into a Plan here, so they refuse the
same goals for the same reasons. Checks follow ros2_controllers'
joint_trajectory_controller and go further: NaN and infinities, joint limits,
and speeds the servos cannot reach are refused too. Every reason names the
offending joint, point and numbers, and goes back to the client.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from snapbot_description.joints import JointTable

MAX_REPEATS = 100
_EPS = 1e-9


class TrajectoryError(ValueError):
    """A goal that must not reach the servos; the message says why."""


@dataclass(frozen=True)
class Plan:
    """A validated run: when to command what, in joint-table order.

    Cycle k plays point i at k * t_last + t_i. A first point at t = 0 is
    played in the first cycle only, since in later cycles it falls on the
    previous cycle's last point.
    """

    times: np.ndarray         # (N,) s from the start of the run, strictly increasing
    positions: np.ndarray     # (N, J) rad, joint-table order
    repeat_index: np.ndarray  # (N,) the cycle each command belongs to
    repeats: int
    joint_names: tuple[str, ...]

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def __len__(self) -> int:
        return len(self.times)


def make_plan(joint_names: Sequence[str], times: Sequence[float],
              positions: Sequence[Sequence[float]], repeats: int,
              table: JointTable) -> Plan:
    """Check a trajectory against the joint table; raise TrajectoryError."""
    names = [str(n) for n in joint_names]
    if not names:
        raise TrajectoryError('the trajectory has no joint names')
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise TrajectoryError(f'duplicate joint names: {dup}')
    unknown = [n for n in names if n not in table.names]
    if unknown:
        raise TrajectoryError(f'unknown joints {unknown}; known joints are {list(table.names)}')
    missing = [n for n in table.names if n not in names]
    if missing:
        raise TrajectoryError(f'missing joints {missing}: a goal must command all {len(table)} joints')
    if len(positions) == 0:
        raise TrajectoryError('the trajectory has no points')
    if len(times) != len(positions):
        raise TrajectoryError(f'{len(times)} times for {len(positions)} points')
    for i, p in enumerate(positions):
        if len(p) != len(names):
            raise TrajectoryError(
                f'point {i} has {len(p)} positions for {len(names)} joint names')
    if isinstance(repeats, bool) or int(repeats) != repeats or not 1 <= repeats <= MAX_REPEATS:
        raise TrajectoryError(f'repeats must be a whole number from 1 to {MAX_REPEATS}, got {repeats}')
    t = np.asarray(times, dtype=float)
    q_goal = np.asarray(positions, dtype=float)
    if not np.all(np.isfinite(t)):
        i = int(np.flatnonzero(~np.isfinite(t))[0])
        raise TrajectoryError(f'point {i} has a non-finite time_from_start ({t[i]})')
    bad = ~np.isfinite(q_goal)
    if bad.any():
        i, j = map(int, np.argwhere(bad)[0])
        raise TrajectoryError(f'point {i}, joint {names[j]}: position is {q_goal[i, j]}')
    if t[0] < 0:
        raise TrajectoryError(f'point 0 has a negative time_from_start ({t[0]} s)')
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise TrajectoryError(
            f'time_from_start must increase strictly: point {i} at {t[i]} s follows {t[i - 1]} s')
    if t[-1] <= 0:
        raise TrajectoryError('the trajectory lasts 0 s')

    order = [names.index(n) for n in table.names]
    q = q_goal[:, order]
    outside = ~table.within_limits(q)
    if outside.any():
        i, j = map(int, np.argwhere(outside)[0])
        raise TrajectoryError(
            f'point {i}, joint {table.names[j]}: {q[i, j]:.4f} rad is outside the limits '
            f'[{table.lower[j]:.4f}, {table.upper[j]:.4f}]')

    first = 1 if t[0] <= _EPS else 0
    cycle_times = [t] + [k * t[-1] + t[first:] for k in range(1, int(repeats))]
    cycle_pos = [q] + [q[first:]] * (int(repeats) - 1)
    idx = [np.zeros(len(t), dtype=int)] + [np.full(len(t) - first, k) for k in range(1, int(repeats))]
    all_t = np.concatenate(cycle_times)
    all_q = np.concatenate(cycle_pos)
    if all_t[-1] > table.max_trajectory_duration:
        raise TrajectoryError(f'the goal lasts {all_t[-1]:g} s ({int(repeats)} x {t[-1]:g} s), longer than '
                              f'the {table.max_trajectory_duration:g} s a goal may last')
    # Speed between consecutive commands; the move to the first point is the
    # player's business (it starts from wherever the joints are).
    if len(all_t) > 1:
        speed = np.abs(np.diff(all_q, axis=0)) / np.diff(all_t)[:, None]
        fast = speed > table.velocity * (1 + 1e-6)
        if fast.any():
            i, j = map(int, np.argwhere(fast)[0])
            raise TrajectoryError(
                f'command {i + 1} (t = {all_t[i + 1]:.3f} s), joint {table.names[j]}: '
                f'{speed[i, j]:.2f} rad/s exceeds the limit of {table.velocity[j]:.2f} rad/s')
    for a in (all_t, all_q):
        a.setflags(write=False)
    return Plan(all_t, all_q, np.concatenate(idx), int(repeats), table.names)


@dataclass(frozen=True)
class Progress:
    """Feedback during a run (mirrors ExecuteTrajectory's feedback)."""

    progress: float            # fraction of the plan's commands sent, 0..1
    repeat_index: int          # the cycle playing, from 0
    elapsed: float             # s since the first command
    max_tracking_error: float  # rad, largest so far


@dataclass(frozen=True)
class ExecutionResult:
    """What a player (driver or sim) reports after a run."""

    success: bool
    message: str                        # why it failed; '' on success
    max_tracking_error: float           # rad
    joint_tracking_errors: np.ndarray   # (J,) rad, joint-table order
    duration: float                     # s
    points_executed: int
    canceled: bool = False
    started: float = math.nan           # s, when the first command went out, in the player's
                                        # clock (the one its poses are stamped in); nan: not known


class TrajectoryPlayer(Protocol):
    """What the shared action server needs from the driver or the sim.

    execute() blocks until the plan is done, failed or canceled; it calls
    feedback() now and then and polls should_cancel() at every command.
    On cancel or fault it leaves the joints holding a safe position.
    """

    def execute(self, plan: Plan, feedback: Callable[[Progress], None],
                should_cancel: Callable[[], bool]) -> ExecutionResult: ...

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Measured (positions rad, velocities rad/s) in joint-table order."""
        ...
