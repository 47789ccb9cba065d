"""Robot pose from one camera image, or a reason why there is none (ROS-free).

The pose is (x, y, yaw) on the floor, in metres and radians: yaw along the
line from the back (blue) marker to the front (yellow) marker, position the
markers' midpoint moved by ``center_offset`` in the body frame.

Every check here exists so that a wrong pose never reaches the reward: a
learner takes a made-up pose at face value, while a missing one only costs
an episode. A frame gives no pose when
- a marker colour is not seen (no marker, or only one),
- no yellow/blue pair lies at the markers' known distance on the floor,
- the pose moved faster than the robot can since the last accepted one.
After a real teleport (a sim reset, the operator carrying the robot)
``reacquire_frames`` mutually consistent frames establish the new place.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields

import numpy as np
import yaml

from snapbot_description.markers import marker_geometry
from snapbot_localizer.calibration import Calibration
from snapbot_localizer.detector import DetectorConfig, HsvRange, Marker, MarkerDetector

_DET = DetectorConfig()


@dataclass
class LocalizerSettings:
    """Every parameter of the node, flat as in config/localizer.yaml (SI units)."""

    # Detector: colour thresholds (OpenCV HSV), marker size in pixels;
    # defaults and meaning in detector.DetectorConfig.
    yellow_hsv_low: list = field(default_factory=lambda: list(_DET.yellow.low))
    yellow_hsv_high: list = field(default_factory=lambda: list(_DET.yellow.high))
    blue_hsv_low: list = field(default_factory=lambda: list(_DET.blue.low))
    blue_hsv_high: list = field(default_factory=lambda: list(_DET.blue.high))
    min_radius_px: float = _DET.min_radius_px
    max_radius_px: float = _DET.max_radius_px
    hough_vote_share: float = _DET.hough_vote_share
    min_fill: float = _DET.min_fill
    open_kernel: int = _DET.open_kernel
    # Robot facts: the height of the discs' faces standing (see config/localizer.yaml);
    # their distance is the MJCF's (marker_distance).
    marker_height: float = 0.1364
    center_offset: list = field(default_factory=lambda: [0.0, 0.0])
    # Plausibility.
    marker_distance_tolerance: float = 0.012
    max_speed: float = 0.5
    max_yaw_rate: float = 6.0
    jump_margin: float = 0.02
    yaw_margin: float = 0.15
    reacquire_frames: int = 3

    @property
    def marker_distance(self) -> float:
        """m between the disc centres: snapbot_description's MJCF."""
        return marker_geometry().distance

    def detector_config(self) -> DetectorConfig:
        return DetectorConfig(
            HsvRange(tuple(self.yellow_hsv_low), tuple(self.yellow_hsv_high)),
            HsvRange(tuple(self.blue_hsv_low), tuple(self.blue_hsv_high)),
            float(self.min_radius_px), float(self.max_radius_px), float(self.hough_vote_share),
            float(self.min_fill), int(self.open_kernel))

    @classmethod
    def from_dict(cls, d: dict) -> 'LocalizerSettings':
        names = {f.name for f in fields(cls)}
        unknown = set(d) - names
        if unknown:
            raise ValueError(f'unknown localizer settings: {sorted(unknown)}')
        return cls(**d)

    @classmethod
    def from_params_file(cls, path) -> 'LocalizerSettings':
        """The core's settings out of a ROS parameter YAML (other node keys ignored)."""
        with open(path) as f:
            doc = yaml.safe_load(f)
        params = next(iter(doc.values()))['ros__parameters']
        names = {f.name for f in fields(cls)}
        return cls.from_dict({k: v for k, v in params.items() if k in names})

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass
class Estimate:
    """One frame's outcome: ``ok`` with a pose, or a reason and no pose."""

    ok: bool
    reason: str
    stamp: float
    x: float = math.nan
    y: float = math.nan
    yaw: float = math.nan
    markers: dict = field(default_factory=dict)
    #: The chosen pair's floor positions (m), when one was chosen.
    yellow_xy: tuple | None = None
    blue_xy: tuple | None = None


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


class Localizer:
    def __init__(self, calibration: Calibration, settings: LocalizerSettings | None = None):
        self.calibration = calibration
        self.settings = settings or LocalizerSettings()
        self.detector = MarkerDetector(self.settings.detector_config())
        self.reset()

    def reset(self) -> None:
        """Forget the track: the next good frame is accepted wherever it is."""
        self._last: Estimate | None = None
        self._pending: list[Estimate] = []

    def process(self, image: np.ndarray, stamp: float, order: str = 'rgb') -> Estimate:
        markers = self.detector.detect(image, order)
        est = self.measure(markers, stamp)
        return self.gate(est)

    def measure(self, markers: dict[str, list[Marker]], stamp: float) -> Estimate:
        """Pose from detected markers, without the motion check."""
        s = self.settings
        ys, bs = markers.get('yellow', []), markers.get('blue', [])
        if not ys and not bs:
            return Estimate(False, 'no marker', stamp, markers=markers)
        if not ys or not bs:
            return Estimate(False, f'only {"yellow" if ys else "blue"} marker', stamp, markers=markers)
        h = s.marker_height
        yxy = self.calibration.pixel_to_floor([(m.u, m.v) for m in ys], h)
        bxy = self.calibration.pixel_to_floor([(m.u, m.v) for m in bs], h)
        d = np.linalg.norm(yxy[:, None, :] - bxy[None, :, :], axis=2)
        i, j = np.unravel_index(np.argmin(np.abs(d - s.marker_distance)), d.shape)
        if abs(d[i, j] - s.marker_distance) > s.marker_distance_tolerance:
            return Estimate(False, f'implausible marker distance {d[i, j]:.3f} m '
                                   f'(expected {s.marker_distance:.3f} +- {s.marker_distance_tolerance:.3f})',
                            stamp, markers=markers)
        front, back = yxy[i], bxy[j]
        yaw = math.atan2(front[1] - back[1], front[0] - back[0])
        c, sn = math.cos(yaw), math.sin(yaw)
        ox, oy = s.center_offset
        mid = 0.5 * (front + back)
        return Estimate(True, 'ok', stamp, float(mid[0] + c * ox - sn * oy),
                        float(mid[1] + sn * ox + c * oy), yaw, markers,
                        tuple(map(float, front)), tuple(map(float, back)))

    def _consistent(self, a: Estimate, b: Estimate) -> tuple[bool, str]:
        s = self.settings
        dt = b.stamp - a.stamp
        dist = math.hypot(b.x - a.x, b.y - a.y)
        dyaw = abs(_wrap(b.yaw - a.yaw))
        if dist > s.max_speed * dt + s.jump_margin:
            return False, f'pose jump {dist:.3f} m in {dt:.3f} s (max speed {s.max_speed} m/s)'
        if dyaw > s.max_yaw_rate * dt + s.yaw_margin:
            return False, f'heading jump {math.degrees(dyaw):.1f} deg in {dt:.3f} s (max {s.max_yaw_rate} rad/s)'
        return True, ''

    def gate(self, est: Estimate) -> Estimate:
        """Reject a pose the robot cannot have reached since the last accepted one."""
        if not est.ok:
            return est
        if self._last is not None and est.stamp <= self._last.stamp:
            # Time went back (a sim reset, a replayed log): the old track means nothing.
            self.reset()
        if self._last is None:
            self._last = est
            return est
        ok, why = self._consistent(self._last, est)
        if ok:
            self._pending.clear()
            self._last = est
            return est
        if self._pending and not self._consistent(self._pending[-1], est)[0]:
            self._pending.clear()
        self._pending.append(est)
        if len(self._pending) >= self.settings.reacquire_frames:
            self._pending.clear()
            self._last = est
            est.reason = f'reacquired after {why}'
            return est
        return Estimate(False, why, est.stamp, markers=est.markers,
                        yellow_xy=est.yellow_xy, blue_xy=est.blue_xy)
