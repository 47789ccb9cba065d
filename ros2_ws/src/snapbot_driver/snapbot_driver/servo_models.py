"""Servo models and per-joint calibration: the only place radians become ticks.

Control tables are data (config/servo_models.yaml) so a new servo is a YAML
entry, not code. The calibration is validated as a whole (ids present, unique,
in range; finite numbers; limits that map inside the servo's ticks) before
the bus is opened: a typo must not become a motion. ROS-free.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from snapbot_description.joints import JointTable, share_dir

MAX_ID = 252  # ids 0..252; 253..255 are reserved (254 is broadcast)
_REQUIRED = ('torque_enable', 'goal_position', 'present_position', 'hardware_error_status')


class ConfigError(ValueError):
    """A servo model or calibration that must not reach the bus."""


@dataclass(frozen=True)
class Register:
    address: int
    size: int  # bytes: 1, 2 or 4


@dataclass(frozen=True)
class ServoModel:
    name: str
    model_number: int
    protocol: float
    max_tick: int
    range_ticks: int
    range_deg: float
    center: int
    sync_read: bool
    registers: Mapping[str, Register]
    error_bits: Mapping[int, str] = None  # Hardware Error Status bit -> name
    load_encoding: str = 'signed'         # present_load's sign: 'signed' or 'direction_bit'
    rated_voltage: float = 0.0            # V of the datasheet's torque and speed (0: not given)

    #: The health registers (present_load, _voltage, _temperature) and their units.
    HEALTH = ('present_load', 'present_voltage', 'present_temperature')
    VOLT_PER_TICK, LOAD_PER_TICK = 0.1, 0.001

    def decode_load(self, raw: int) -> float:
        """present_load as a signed fraction of the stall torque."""
        if self.load_encoding == 'direction_bit':
            return (-1.0 if raw & 0x400 else 1.0) * (raw & 0x3FF) * self.LOAD_PER_TICK
        bits = 8 * self.reg('present_load').size
        return (raw - (1 << bits) if raw >> (bits - 1) else raw) * self.LOAD_PER_TICK

    def encode_load(self, fraction: float) -> int:
        """The raw present_load of a signed fraction (the emulator's side)."""
        ticks = min(int(round(abs(fraction) / self.LOAD_PER_TICK)), 1023)
        if self.load_encoding == 'direction_bit':
            return ticks | (0x400 if fraction < 0 else 0)
        return -ticks if fraction < 0 else ticks

    def describe_hardware_error(self, bits: int) -> str:
        names = [(self.error_bits or {}).get(b, f'bit {b}') for b in range(8) if bits >> b & 1]
        return f'hardware error 0x{bits:02x} ({", ".join(names)})' if names else 'hardware error (status 0)'

    @property
    def rad_per_tick(self) -> float:
        return math.radians(self.range_deg) / self.range_ticks

    def reg(self, name: str) -> Register:
        try:
            return self.registers[name]
        except KeyError:
            raise ConfigError(f'servo model {self.name} has no register {name!r}') from None

    def has(self, name: str) -> bool:
        return name in self.registers


def _model_from_dict(name: str, d: dict) -> ServoModel:
    try:
        regs = {k: Register(int(v[0]), int(v[1])) for k, v in d['registers'].items()}
        m = ServoModel(name=name, model_number=int(d['model_number']),
                       protocol=float(d['protocol']), max_tick=int(d['max_tick']),
                       range_ticks=int(d['range_ticks']), range_deg=float(d['range_deg']),
                       center=int(d['center']), sync_read=bool(d.get('sync_read', False)),
                       registers=regs,
                       error_bits={int(k): str(v) for k, v in (d.get('hardware_error_bits') or {}).items()},
                       load_encoding=str(d.get('load_encoding', 'signed')),
                       rated_voltage=float(d.get('rated_voltage', 0.0)))
    except (KeyError, TypeError, ValueError, IndexError) as e:
        raise ConfigError(f'servo model {name}: malformed entry ({e})') from None
    if m.load_encoding not in ('signed', 'direction_bit'):
        raise ConfigError(f"servo model {name}: load_encoding must be signed or direction_bit, got {m.load_encoding!r}")
    missing = [r for r in _REQUIRED if r not in regs]
    if missing:
        raise ConfigError(f'servo model {name}: missing registers {missing}')
    if m.protocol != 2.0:
        raise ConfigError(f'servo model {name}: only Protocol 2.0 is supported, got {m.protocol}')
    for k, r in regs.items():
        if r.size not in (1, 2, 4) or not 0 <= r.address < 1024:
            raise ConfigError(f'servo model {name}: register {k} {r} has a bad address or size')
    if not (0 < m.center < m.max_tick and m.range_ticks > 0 and m.range_deg > 0):
        raise ConfigError(f'servo model {name}: bad position scale')
    return m


def models_path() -> Path:
    return share_dir('snapbot_driver') / 'config' / 'servo_models.yaml'


def load_models(path: str | Path | None = None) -> dict[str, ServoModel]:
    with open(path or models_path()) as f:
        data = yaml.safe_load(f)
    return {name: _model_from_dict(name, d) for name, d in data['models'].items()}


def get_model(name: str, path: str | Path | None = None) -> ServoModel:
    models = load_models(path)
    if name not in models:
        raise ConfigError(f'unknown servo model {name!r}; known: {sorted(models)}')
    return models[name]


@dataclass(frozen=True)
class Calibration:
    """Per joint, in joint-table order: how joint radians map to servo ticks."""

    model: ServoModel
    joint_names: tuple[str, ...]
    ids: tuple[int, ...]
    offset: np.ndarray     # rad, servo angle at joint zero
    direction: np.ndarray  # +1 / -1
    lower: np.ndarray      # rad, joint frame, calibrated safe range
    upper: np.ndarray

    def to_ticks(self, q: np.ndarray) -> np.ndarray:
        """Joint rad (..., J) -> integer ticks; no clipping (callers check first)."""
        angle = self.direction * np.asarray(q, dtype=float) + self.offset
        return np.rint(self.model.center + angle / self.model.rad_per_tick).astype(np.int64)

    def to_rad(self, ticks: np.ndarray) -> np.ndarray:
        angle = (np.asarray(ticks, dtype=float) - self.model.center) * self.model.rad_per_tick
        return (angle - self.offset) * self.direction

    def check_positions(self, q: np.ndarray, lower=None, upper=None) -> str:
        """'' when every row of q (N, J) may be commanded, else the reason.
        lower/upper widen the calibrated range (a move back into it)."""
        lower = self.lower if lower is None else lower
        upper = self.upper if upper is None else upper
        q = np.atleast_2d(np.asarray(q, dtype=float))
        if q.shape[-1] != len(self.ids):
            return f'{q.shape[-1]} positions for {len(self.ids)} joints'
        bad = ~np.isfinite(q)
        if bad.any():
            i, j = map(int, np.argwhere(bad)[0])
            return f'point {i}, joint {self.joint_names[j]}: position is {q[i, j]}'
        out = (q < lower - 1e-9) | (q > upper + 1e-9)
        if out.any():
            i, j = map(int, np.argwhere(out)[0])
            return (f'point {i}, joint {self.joint_names[j]} (servo {self.ids[j]}): {q[i, j]:.4f} rad '
                    f'is outside its calibrated range [{lower[j]:.4f}, {upper[j]:.4f}]')
        t = self.to_ticks(q)
        out = (t < 0) | (t > self.model.max_tick)
        if out.any():
            i, j = map(int, np.argwhere(out)[0])
            return (f'point {i}, joint {self.joint_names[j]} (servo {self.ids[j]}): {q[i, j]:.4f} rad '
                    f'is tick {t[i, j]}, outside 0..{self.model.max_tick} of {self.model.name}')
        return ''


def calibration_path() -> Path:
    return share_dir('snapbot_driver') / 'config' / 'calibration.yaml'


def calibration_from_dict(data: dict, table: JointTable, model: ServoModel,
                          ids: Sequence[int] | None = None) -> Calibration:
    """Validate everything before any bus I/O; `ids` (joint-table order) overrides the file."""
    joints = (data or {}).get('joints')
    if not isinstance(joints, dict):
        raise ConfigError('calibration: expected a mapping `joints: {name: {...}}`')
    unknown = sorted(set(joints) - set(table.names))
    missing = [n for n in table.names if n not in joints]
    if unknown or missing:
        raise ConfigError(f'calibration: unknown joints {unknown}, missing joints {missing}')
    rows = [joints[n] for n in table.names]
    try:
        file_ids = [r['id'] for r in rows]
        num = {k: np.array([float(r[k]) for r in rows]) for k in ('offset', 'direction', 'lower', 'upper')}
    except (KeyError, TypeError, ValueError) as e:
        raise ConfigError(f'calibration: every joint needs id, offset, direction, lower, upper ({e})') from None
    use = list(ids) if ids else file_ids
    if len(use) != len(table):
        raise ConfigError(f'{len(use)} servo ids for {len(table)} joints')
    for j, i in enumerate(use):
        whole = isinstance(i, (int, np.integer)) or (isinstance(i, float) and i.is_integer())
        if isinstance(i, bool) or not whole:
            raise ConfigError(f'joint {table.names[j]}: servo id {i!r} is not a whole number')
        if not 0 <= int(i) <= MAX_ID:
            raise ConfigError(f'joint {table.names[j]}: servo id {i} is outside 0..{MAX_ID}')
    use = [int(i) for i in use]
    if len(set(use)) != len(use):
        dup = sorted({i for i in use if use.count(i) > 1})
        raise ConfigError(f'servo ids must be unique; repeated: {dup}')
    for k, v in num.items():
        if not np.all(np.isfinite(v)):
            j = int(np.flatnonzero(~np.isfinite(v))[0])
            raise ConfigError(f'calibration: joint {table.names[j]} has a non-finite {k} ({v[j]})')
    if not np.all(np.isin(num['direction'], (-1.0, 1.0))):
        raise ConfigError(f'calibration: direction must be +1 or -1, got {num["direction"].tolist()}')
    if np.any(num['lower'] >= num['upper']):
        j = int(np.flatnonzero(num['lower'] >= num['upper'])[0])
        raise ConfigError(f'calibration: joint {table.names[j]} has lower >= upper')
    cal = Calibration(model, table.names, tuple(use), num['offset'], num['direction'],
                      num['lower'], num['upper'])
    # The calibrated range itself (and the home pose) must be reachable in ticks.
    why = cal.check_positions(np.stack([cal.lower, cal.upper]))
    if why:
        raise ConfigError(f'calibration does not fit the servo: {why}')
    home_ok = (table.home >= cal.lower) & (table.home <= cal.upper)
    if not home_ok.all():
        j = int(np.flatnonzero(~home_ok)[0])
        raise ConfigError(f'calibration: the home pose of {table.names[j]} is outside its calibrated range')
    for a in (cal.offset, cal.direction, cal.lower, cal.upper):
        a.setflags(write=False)
    return cal


def load_calibration(table: JointTable, model: ServoModel, path: str | Path | None = None,
                     ids: Sequence[int] | None = None) -> Calibration:
    with open(path or calibration_path()) as f:
        return calibration_from_dict(yaml.safe_load(f), table, model, ids)
