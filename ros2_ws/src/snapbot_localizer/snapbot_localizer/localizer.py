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

With the pose comes a tilt estimate from the markers' spacing (marker_tilt):
the least tilt of the yellow-blue line that explains the image, a lower
bound that cannot see a roll about that line (docs/localizer.md, tilt).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import yaml

from snapbot_description.joints import share_dir
from snapbot_description.markers import marker_geometry
from snapbot_localizer.calibration import Calibration
from snapbot_localizer.detector import DetectorConfig, HsvRange, Marker, MarkerDetector
from snapbot_ros.settings import NodeSettings, require


def _hsv(name: str, v: tuple) -> None:
    require(len(v) == 3 and 0 <= v[0] <= 179 and 0 <= v[1] <= 255 and 0 <= v[2] <= 255,
            f'{name} must be [H, S, V] with H in 0..179 and S, V in 0..255 (OpenCV HSV), got {list(v)}')


@dataclass(frozen=True)
class LocalizerSettings(NodeSettings):
    """Every parameter of the node, flat as in config/localizer.yaml (SI units;
    what each means: that file's comments). No defaults here: the YAML holds them."""

    CONFIG = ('snapbot_localizer', 'localizer.yaml')
    # The image source (subscription and its QoS, or the device and its timer),
    # the calibration and the debug publisher are set up at start-up.
    READ_ONLY = frozenset({'calibration_file', 'camera_device', 'camera_rate', 'publish_debug_image',
                           'image_reliability'})

    # Sources.
    calibration_file: str          # '' = share/snapbot_localizer/config/calibration_sim.yaml
    camera_device: str             # '' = subscribe /camera/image_raw; '0' = /dev/video0; a path or URL
    camera_rate: float             # Hz, polling a camera_device
    publish_debug_image: bool      # /snapbot_localizer/debug_image
    image_reliability: str         # 'reliable' or 'best_effort' (a camera driver that only offers that)
    # Detector: colour thresholds (OpenCV HSV), marker size in pixels (detector.DetectorConfig).
    yellow_hsv_low: tuple[int, ...]   # H 0..179, S, V 0..255
    yellow_hsv_high: tuple[int, ...]
    blue_hsv_low: tuple[int, ...]
    blue_hsv_high: tuple[int, ...]
    min_radius_px: float
    max_radius_px: float
    hough_vote_share: float        # Hough accumulator threshold / blob circumference
    min_fill: float                # share of the found circle the colour must fill
    open_kernel: int               # px, odd: removes noise speckles from the masks
    # Robot facts: the height of the discs' faces standing (see config/localizer.yaml);
    # their distance is the MJCF's (marker_distance).
    marker_height: float           # m, the discs' faces above the floor, standing
    center_offset: tuple[float, ...]  # m, body frame, from the markers' midpoint to the robot's origin
    # Plausibility: no pose rather than a wrong one.
    marker_distance_tolerance: float  # m on the floor
    max_speed: float               # m/s
    max_yaw_rate: float            # rad/s
    jump_margin: float             # m, allowed on top of max_speed * dt
    yaw_margin: float              # rad, allowed on top of max_yaw_rate * dt
    reacquire_frames: int          # consistent frames that confirm a teleport (a reset)

    def check(self) -> None:
        require(self.image_reliability in ('reliable', 'best_effort'),
                f"image_reliability must be 'reliable' or 'best_effort', got {self.image_reliability!r}")
        require(self.camera_rate > 0, f'camera_rate must be positive, got {self.camera_rate}')
        for colour in ('yellow', 'blue'):
            low, high = getattr(self, f'{colour}_hsv_low'), getattr(self, f'{colour}_hsv_high')
            _hsv(f'{colour}_hsv_low', low)
            _hsv(f'{colour}_hsv_high', high)
            require(all(a <= b for a, b in zip(low, high)),
                    f'{colour}_hsv_low {list(low)} must not exceed {colour}_hsv_high {list(high)}')
        require(0 < self.min_radius_px < self.max_radius_px,
                f'0 < min_radius_px < max_radius_px must hold, got {self.min_radius_px}, {self.max_radius_px}')
        require(0 < self.hough_vote_share <= 1, f'hough_vote_share must be in (0, 1], got {self.hough_vote_share}')
        require(0 <= self.min_fill <= 1, f'min_fill must be in [0, 1], got {self.min_fill}')
        require(self.open_kernel >= 1 and self.open_kernel % 2 == 1,
                f'open_kernel must be an odd number of pixels >= 1, got {self.open_kernel}')
        require(self.marker_height >= 0, f'marker_height must be >= 0, got {self.marker_height}')
        require(len(self.center_offset) == 2, f'center_offset must be [x, y], got {list(self.center_offset)}')
        for name in ('marker_distance_tolerance', 'max_speed', 'max_yaw_rate'):
            require(getattr(self, name) > 0, f'{name} must be positive, got {getattr(self, name)}')
        for name in ('jump_margin', 'yaw_margin'):
            require(getattr(self, name) >= 0, f'{name} must be >= 0, got {getattr(self, name)}')
        require(self.reacquire_frames >= 1, f'reacquire_frames must be at least 1, got {self.reacquire_frames}')

    def calibration(self) -> Calibration:
        """The floor calibration of calibration_file ('' = the sim camera's)."""
        return Calibration.load(self.calibration_file
                                or share_dir('snapbot_localizer') / 'config' / 'calibration_sim.yaml')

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
    def from_params_file(cls, path) -> 'LocalizerSettings':
        """The settings out of a ROS parameter YAML on top of the defaults (other node keys ignored)."""
        with open(path) as f:
            doc = yaml.safe_load(f)
        params = next(iter(doc.values()))['ros__parameters']
        names = set(cls.types())
        return cls.from_values({k: v for k, v in params.items() if k in names})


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
    #: rad, the least tilt of the marker line that explains the image (marker_tilt).
    tilt: float = math.nan


#: m between the two heights at which a pixel's ray is taken (marker_tilt).
RAY_STEP = 0.1


def marker_tilt(calibration: Calibration, front_px, back_px, height: float, distance: float) -> float:
    """The least tilt of the front-back marker line from the horizontal that
    explains the two discs' pixels (rad, 0..pi/2), their midpoint taken at
    ``height`` and their centres ``distance`` apart.

    Each pixel is a ray: its point at height ``height`` + e is p + e b on the
    floor (p, b from the calibration at two heights). Upright, both discs sit
    at ``height`` and their floor points are ``distance`` apart; tipped by t
    along their line, one rises and the other drops by e = distance sin(t) / 2,
    and |(p1 + e b1) - (p2 - e b2)|^2 + (2 e)^2 = distance^2, a quadratic in e. Its two roots are the front raised and the
    front lowered, which the image cannot tell apart; near the view's edge,
    where the rays slant, they differ a lot. The smaller one is returned, so
    that a tilt guard never stops a robot the camera cannot show is tipping.
    A roll about the marker line does not move the discs' centres apart and
    is not seen at all. NaN for a calibration without the camera matrix
    (its rays are not known)."""
    try:
        return _least_tilt(calibration, front_px, back_px, height, distance)
    except ValueError:
        return math.nan


def _least_tilt(calibration, front_px, back_px, height, distance) -> float:
    # Each ray's point at height + e: p + e b (p at height, b per metre of height).
    (p1, p2), (q1, q2) = (calibration.pixel_to_floor([front_px, back_px], z) for z in (height, height + RAY_STEP))
    v, w = p1 - p2, (q1 - p1 + q2 - p2) / RAY_STEP   # front up by e, back down by e: v + e w apart
    qa, qb, qc = float(w @ w) + 4.0, 2.0 * float(v @ w), float(v @ v) - distance ** 2
    disc = qb * qb - 4.0 * qa * qc
    if disc < 0.0:  # spread further than the discs can be: upright, within the noise
        return 0.0
    e = min(abs(-qb + r * math.sqrt(disc)) for r in (1.0, -1.0)) / (2.0 * qa)
    return math.asin(min(1.0, 2.0 * e / distance))


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


class Localizer:
    def __init__(self, calibration: Calibration, settings: LocalizerSettings | None = None):
        self.calibration = calibration
        self.settings = settings or LocalizerSettings.from_values()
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
        tilt = marker_tilt(self.calibration, (ys[i].u, ys[i].v), (bs[j].u, bs[j].v), h, s.marker_distance)
        return Estimate(True, 'ok', stamp, float(mid[0] + c * ox - sn * oy),
                        float(mid[1] + sn * ox + c * oy), yaw, markers,
                        tuple(map(float, front)), tuple(map(float, back)), tilt)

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
