"""Find Snapbot's yellow and blue circle markers in a camera image (ROS-free).

Pipeline, per colour: HSV threshold -> morphological opening (drops noise
speckles) -> connected blobs of a plausible area -> ``cv2.HoughCircles`` on a
crop around each blob, as in the paper (Fig. 5b), which keeps only round
blobs and gives their radius -> the centroid (image moments) of the mask
inside the found circle, a sub-pixel centre that Hough's 1 px accumulator
grid cannot give.

Thresholds use saturation and hue, not brightness, with a low value floor:
dimming or brightening the scene scales V but leaves H and S nearly alone.
OpenCV's hue runs 0..179 (degrees / 2).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

COLOURS = ('yellow', 'blue')


@dataclass
class HsvRange:
    """Inclusive HSV box, OpenCV units (H 0..179, S and V 0..255)."""

    low: tuple[int, int, int]
    high: tuple[int, int, int]

    def mask(self, hsv: np.ndarray) -> np.ndarray:
        return cv2.inRange(hsv, np.array(self.low, np.uint8), np.array(self.high, np.uint8))


@dataclass
class DetectorConfig:
    """Colour thresholds and the size of a marker in the image (values:
    config/localizer.yaml, through LocalizerSettings.detector_config())."""

    yellow: HsvRange
    blue: HsvRange
    #: Marker radius in the image (px); blobs far outside are not markers.
    min_radius_px: float
    max_radius_px: float
    #: HOUGH_GRADIENT accumulator threshold as a share of the blob's
    #: circumference (its edge pixels): 0.2 found discs of radius 3.5..20 px
    #: under noise and rejected lines, triangles and most squares.
    hough_vote_share: float
    #: Share of the found circle the mask must fill (a ring or a crescent is no marker).
    min_fill: float
    #: Opening kernel (px, odd; 1 disables): removes speckles from noise.
    open_kernel: int

    def range_for(self, colour: str) -> HsvRange:
        return getattr(self, colour)


@dataclass
class Marker:
    """One detected circle: sub-pixel centre (u right, v down, pixel centres at
    integers), radius (px) of a disc with the mask's area."""

    colour: str
    u: float
    v: float
    radius: float
    #: Hough's own centre, kept for diagnostics and the debug image.
    hough_uv: tuple[float, float]


def to_hsv(image: np.ndarray, order: str = 'rgb') -> np.ndarray:
    code = {'rgb': cv2.COLOR_RGB2HSV, 'bgr': cv2.COLOR_BGR2HSV}[order]
    return cv2.cvtColor(image, code)


class MarkerDetector:
    """Finds every round blob of each marker colour; choosing the pair is the localizer's job."""

    def __init__(self, config: DetectorConfig | None = None):
        if config is None:  # the node's defaults
            from snapbot_localizer.localizer import LocalizerSettings
            config = LocalizerSettings.from_values().detector_config()
        self.config = config
        k = max(1, int(self.config.open_kernel))
        self._kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)) if k > 1 else None

    def masks(self, image: np.ndarray, order: str = 'rgb') -> dict[str, np.ndarray]:
        hsv = to_hsv(image, order)
        out = {}
        for colour in COLOURS:
            m = self.config.range_for(colour).mask(hsv)
            if self._kernel is not None:
                m = cv2.morphologyEx(m, cv2.MORPH_OPEN, self._kernel)
            out[colour] = m
        return out

    def detect(self, image: np.ndarray, order: str = 'rgb') -> dict[str, list[Marker]]:
        """Markers of each colour, largest first."""
        return {c: self._circles(m, c) for c, m in self.masks(image, order).items()}

    def _circles(self, mask: np.ndarray, colour: str) -> list[Marker]:
        cfg = self.config
        r_min, r_max = cfg.min_radius_px, cfg.max_radius_px
        n, _, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        found = []
        for i in range(1, n):
            x, y, w, h, area = stats[i]
            # A disc of radius r covers pi r^2; allow a partly eroded or merged blob.
            if area < 0.5 * np.pi * r_min ** 2 or max(w, h) > 2.6 * r_max:
                continue
            m = self._refine(mask, x, y, w, h, area, colour)
            if m is not None:
                found.append(m)
        found.sort(key=lambda m: -m.radius)
        return found

    def _refine(self, mask, x, y, w, h, area, colour) -> Marker | None:
        cfg = self.config
        pad = int(np.ceil(cfg.max_radius_px * 0.25)) + 4
        x0, y0 = max(0, x - pad), max(0, y - pad)
        x1, y1 = min(mask.shape[1], x + w + pad), min(mask.shape[0], y + h + pad)
        crop = mask[y0:y1, x0:x1]
        # The gradient method on a smoothed mask: on a hard 0/255 mask its
        # edge directions are coarse, and HOUGH_GRADIENT_ALT misplaced small
        # discs by 2 px or missed them in a third of noisy test images.
        circles = cv2.HoughCircles(
            cv2.GaussianBlur(crop, (3, 3), 0), cv2.HOUGH_GRADIENT, dp=1.0,
            minDist=float(max(crop.shape)), param1=100,
            param2=max(4.0, cfg.hough_vote_share * 2 * np.pi * np.sqrt(area / np.pi)),
            minRadius=int(np.floor(cfg.min_radius_px)), maxRadius=int(np.ceil(cfg.max_radius_px)))
        if circles is None:
            return None
        cu, cv_, r = (float(a) for a in circles[0][0])
        # Moments of the mask inside a slightly enlarged circle: a sub-pixel
        # centre that ignores other blobs reaching into the crop.
        yy, xx = np.ogrid[:crop.shape[0], :crop.shape[1]]
        inside = (xx - cu) ** 2 + (yy - cv_) ** 2 <= (1.2 * r + 1.0) ** 2
        disc = np.where(inside, crop, 0).astype(np.uint8)
        mom = cv2.moments(disc, binaryImage=True)
        if mom['m00'] < cfg.min_fill * np.pi * r * r:
            return None
        u = mom['m10'] / mom['m00'] + x0
        v = mom['m01'] / mom['m00'] + y0
        # Radius of the disc with the mask's area: steadier than Hough's, which
        # moves in steps of its accumulator.
        return Marker(colour, u, v, float(np.sqrt(mom['m00'] / np.pi)), (cu + x0, cv_ + y0))


def draw_markers(image: np.ndarray, markers: dict[str, list[Marker]], pose_text: str = '') -> np.ndarray:
    """Copy of the image with the found circles and a status line, for the debug topic."""
    out = image.copy()
    paint = {'yellow': (255, 0, 255), 'blue': (0, 255, 0)}
    for colour, ms in markers.items():
        for m in ms:
            c = (int(round(m.u)), int(round(m.v)))
            cv2.circle(out, c, int(round(m.radius)), paint[colour], 1)
            cv2.drawMarker(out, c, paint[colour], cv2.MARKER_CROSS, 6, 1)
    if pose_text:
        cv2.putText(out, pose_text, (5, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 0, 0), 1)
    return out
