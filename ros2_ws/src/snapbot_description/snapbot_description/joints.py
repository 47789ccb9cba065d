"""The joint table: names, order and limits of Snapbot's eight joints."""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import yaml


def share_dir(package: str) -> Path:
    """The package's share directory: installed (ament index) or source tree.

    The core must work without a sourced workspace (plain pytest on a source
    checkout), so fall back to the source tree next to this file's package.
    """
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(package))
    except Exception:  # no ament index, or the package is not installed
        src = Path(__file__).resolve().parents[2] / package
        if (src / 'package.xml').exists():
            return src
        raise FileNotFoundError(f'cannot find the share directory of {package!r}')


@dataclass(frozen=True)
class JointTable:
    """Joint facts in the one order used by trajectories and /joint_states."""

    names: tuple[str, ...]
    lower: np.ndarray     # rad
    upper: np.ndarray     # rad
    velocity: np.ndarray  # rad/s, largest speed
    effort: np.ndarray    # N m, stall torque
    home: np.ndarray      # rad, the start pose of every episode
    mirror_index: np.ndarray | None = None  # joint i's mirror image is joint mirror_index[i] ...
    mirror_sign: np.ndarray | None = None   # ... with its angle times mirror_sign[i]
    servo_tick: float | None = None         # rad, one tick of the paper's servo (servo_resolution)
    max_trajectory_duration: float = math.inf  # s, one goal at most, repeats included (make_plan)

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        return self.names.index(name)

    def within_limits(self, positions: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """Boolean mask, same shape as positions (..., n_joints)."""
        q = np.asarray(positions, dtype=float)
        return (q >= self.lower - tol) & (q <= self.upper + tol)

    def clip(self, positions: np.ndarray) -> np.ndarray:
        return np.clip(np.asarray(positions, dtype=float), self.lower, self.upper)

    def mirrored(self, positions: np.ndarray) -> np.ndarray:
        """Positions (..., n_joints) of the robot's left-right mirror image."""
        if self.mirror_index is None:
            raise ValueError('the joint table has no mirror map')
        return np.asarray(positions, dtype=float)[..., self.mirror_index] * self.mirror_sign


def _table_from_dict(data: dict) -> JointTable:
    joints = data['joints']
    names = tuple(str(j['name']) for j in joints)
    if len(set(names)) != len(names):
        raise ValueError(f'duplicate joint names in the joint table: {names}')
    arr = {k: np.array([float(j[k]) for j in joints]) for k in ('lower', 'upper', 'velocity', 'effort')}
    home = np.array([float(v) for v in data.get('home', [0.0] * len(names))])
    for k, v in {**arr, 'home': home}.items():
        if v.shape != (len(names),) or not np.all(np.isfinite(v)):
            raise ValueError(f'joint table field {k!r} must be {len(names)} finite numbers')
    if np.any(arr['lower'] >= arr['upper']):
        raise ValueError('joint table: every lower limit must be below its upper limit')
    if np.any(arr['velocity'] <= 0) or np.any(arr['effort'] <= 0):
        raise ValueError('joint table: velocity and effort limits must be positive')
    if np.any(home < arr['lower']) or np.any(home > arr['upper']):
        raise ValueError('joint table: the home pose is outside the joint limits')
    tick = None
    if data.get('servo_resolution'):
        r = data['servo_resolution']
        tick = math.radians(float(r['range_deg'])) / float(r['ticks'])
        if not (math.isfinite(tick) and tick > 0):
            raise ValueError(f'joint table: servo_resolution must be positive ticks over degrees, got {r}')
    longest = float(data.get('max_trajectory_duration', math.inf))
    if not longest > 0:
        raise ValueError(f'joint table: max_trajectory_duration must be positive, got {longest}')
    index = sign = None
    if data.get('mirror'):
        index, sign = _mirror_map(data['mirror'], names, arr['lower'], arr['upper'], home)
    for v in (*arr.values(), home, *((index, sign) if index is not None else ())):
        v.setflags(write=False)
    return JointTable(names, arr['lower'], arr['upper'], arr['velocity'], arr['effort'], home, index, sign, tick,
                      longest)


def _mirror_map(mirror: dict, names, lower, upper, home) -> tuple[np.ndarray, np.ndarray]:
    """Checked: every joint mapped, an involution, signs of 1 or -1, limits and home that map onto themselves."""
    if sorted(mirror) != sorted(names):
        raise ValueError(f'joint table mirror must map each of {list(names)}')
    index = np.array([names.index(mirror[n][0]) for n in names])
    sign = np.array([float(mirror[n][1]) for n in names])
    if not np.all(np.isin(sign, (-1.0, 1.0))) or not np.array_equal(index[index], np.arange(len(names))) \
            or not np.array_equal(sign[index], sign):
        raise ValueError('joint table mirror must pair joints with signs of 1 or -1, both ways alike')
    lo, hi = np.where(sign > 0, lower[index], -upper[index]), np.where(sign > 0, upper[index], -lower[index])
    if not (np.allclose(lo, lower) and np.allclose(hi, upper) and np.allclose(home[index] * sign, home)):
        raise ValueError('joint table mirror must map the limits and the home pose onto themselves')
    return index, sign


@lru_cache(maxsize=None)
def _load(path: str) -> JointTable:
    with open(path) as f:
        return _table_from_dict(yaml.safe_load(f))


def load_joint_table(path: str | Path | None = None) -> JointTable:
    """Load config/joints.yaml of snapbot_description (or another file)."""
    if path is None:
        path = share_dir('snapbot_description') / 'config' / 'joints.yaml'
    return _load(str(path))
