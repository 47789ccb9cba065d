"""Hand-written open-loop gaits: known-good trajectories for tests, demos,
benchmarks and the robot's walk-back between episodes (snapbot_episode.walk_back),
for the robot's stack and the sim alike.

Each returns (times (N,) s, positions (N, 8) rad in joint-table order) for one
cycle of `duration` s sampled at `rate` Hz, first point equal to the last, so
it can be repeated like a DLPG trajectory. They rely on the model's sign
conventions (snapbot_description/mjcf/README.md): positive hip presses the
foot down, positive knee swings the foot counter-clockwise around the torso.
"""
from __future__ import annotations

import numpy as np

from snapbot_description import JointTable, load_joint_table

LEGS = ('fl', 'fr', 'rl', 'rr')
# Diagonal pairs in antiphase: fl+rr, then fr+rl.
_PHASE = {'fl': 0.0, 'rr': 0.0, 'fr': np.pi, 'rl': np.pi}
# Knee sign that swings a foot backwards: the left legs' counter-clockwise
# direction points backwards, the right legs' forwards.
_BACKWARD = {'fl': 1.0, 'rl': 1.0, 'fr': -1.0, 'rr': -1.0}


def _pattern(knee_sign: dict, swing: float, lift: float, period: float, duration: float,
             rate: float, table: JointTable | None) -> tuple[np.ndarray, np.ndarray]:
    table = table or load_joint_table()
    t = np.linspace(0.0, duration, int(round(duration * rate)) + 1)
    q = np.tile(table.home, (len(t), 1)).astype(float)
    for leg in LEGS:
        phi = 2 * np.pi * t / period + _PHASE[leg]
        # Lifted while sin(phi) > 0 and swinging forwards; in stance pushing back.
        q[:, table.index(f'{leg}_hip')] += -lift * np.maximum(0.0, np.sin(phi))
        q[:, table.index(f'{leg}_knee')] += knee_sign[leg] * swing * np.cos(phi)
    q[-1] = q[0]
    return t, table.clip(q)


def trot(swing: float = 0.2, lift: float = 0.35, period: float = 2.0, duration: float = 2.0,
         rate: float = 20.0, table: JointTable | None = None):
    """Diagonal pairs lift and swing forward in turn: walks forward (+x)."""
    return _pattern(_BACKWARD, swing, lift, period, duration, rate, table)


def turn(direction: str = 'left', swing: float = 0.2, lift: float = 0.35, period: float = 2.0,
         duration: float = 2.0, rate: float = 20.0, table: JointTable | None = None):
    """All stance feet sweep the same way round the torso: turns in place.

    'left' is counter-clockwise (positive yaw): the stance feet push
    clockwise, so the knees fall during stance.
    """
    if direction not in ('left', 'right'):
        raise ValueError(f"direction must be 'left' or 'right', got {direction!r}")
    sign = -1.0 if direction == 'left' else 1.0
    return _pattern({leg: sign for leg in LEGS}, swing, lift, period, duration, rate, table)


def walk_back(rate: float = 20.0, table: JointTable | None = None) -> dict:
    """The cycle the walk-back plays for each context (snapbot_episode.walk_back):
    two 1 s strides of trot() and turn() a 2 s cycle, twice the ground and the turn of
    their default 2 s stride for the same robot time. On every robot variant a
    cycle turns 39-62 deg moving 4 cm at most, or trots 11-18 cm turning 12 deg
    at most (tests/snapbot_evaluation/test_walk_back_sim.py)."""
    return {'go_straight': trot(period=1.0, rate=rate, table=table),
            'turn_left': turn('left', period=1.0, rate=rate, table=table),
            'turn_right': turn('right', period=1.0, rate=rate, table=table)}


def flip(seed: int = 1, duration: float = 2.0, rate: float = 20.0, table: JointTable | None = None):
    """A known-bad trajectory: sinusoids of seeded random amplitude (30-100 % of
    the upper limit), whole cycles and phase per joint. Repeated 3 times it
    throws this model onto its back (seed 1; the tests check that it still
    does), for tests of falls."""
    table = table or load_joint_table()
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, duration, int(round(duration * rate)) + 1)
    q = np.zeros((len(t), len(table)))
    for j in range(len(table)):
        amplitude, cycles, phase = rng.uniform(0.3, 1.0) * table.upper[j], rng.integers(1, 4), rng.uniform(0, 2 * np.pi)
        q[:, j] = amplitude * np.sin(2 * np.pi * cycles * t / duration + phase)
    q[-1] = q[0]
    return t, table.clip(q)


def lean(table: JointTable | None = None):
    """From home to a posture that leaves this model standing 16-30 degrees
    tilted on its own legs, and held there (2.5 s): a learned turn's last
    posture did as much, for tests of a robot that leans at rest."""
    table = table or load_joint_table()
    posture = np.array([-0.58, -0.01, 0.57, -0.26, 0.3, -0.07, -0.35, 0.49])   # rad, joint-table order
    return np.array([0.0, 1.0, 2.5]), np.stack([table.home, posture, posture])
