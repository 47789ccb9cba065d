"""Pixels to floor coordinates: a homography, stored in YAML (ROS-free).

The homography maps an undistorted pixel (u right, v down) to (x, y) in
metres on a horizontal plane ``plane_height`` metres above the floor, in the
floor frame (REP 103, z up). Four or more known points give it, with no
camera model at all.

The markers ride on the robot's back, above the floor: seen from a ceiling
camera they look farther from the image centre than their floor position
(parallax, about 3 % at 7 cm under a 2 m camera, i.e. centimetres at the edge
of the view). When the YAML also holds the camera matrix, the homography is
decomposed into the camera's pose and re-aimed at any height, which removes
that error; calibrating directly on the markers (``calibrate --markers``)
puts the plane at the markers' height and needs no intrinsics.

YAML keys: ``homography`` (3x3), ``plane_height`` (m), optional
``camera_matrix`` (3x3) and ``dist_coeffs`` (OpenCV order k1 k2 p1 p2 [k3...]),
optional ``image_size`` [width, height], free-form ``source``.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import yaml


@dataclass
class Calibration:
    homography: np.ndarray
    plane_height: float = 0.0
    camera_matrix: np.ndarray | None = None
    dist_coeffs: np.ndarray | None = None
    image_size: tuple[int, int] | None = None
    source: str = ''

    def __post_init__(self):
        self.homography = np.asarray(self.homography, float).reshape(3, 3)
        if self.camera_matrix is not None:
            self.camera_matrix = np.asarray(self.camera_matrix, float).reshape(3, 3)
        if self.dist_coeffs is not None:
            self.dist_coeffs = np.asarray(self.dist_coeffs, float).ravel()
            if self.camera_matrix is None:
                raise ValueError('dist_coeffs need camera_matrix')
        self._by_height: dict[float, np.ndarray] = {}

    # --- pixels -> floor -------------------------------------------------
    def undistort(self, uv) -> np.ndarray:
        """Pixel positions as an ideal pinhole camera with the same matrix would see them."""
        uv = np.asarray(uv, float).reshape(-1, 2)
        if self.dist_coeffs is None or not np.any(self.dist_coeffs):
            return uv
        pts = cv2.undistortPoints(uv.reshape(-1, 1, 2), self.camera_matrix, self.dist_coeffs,
                                  P=self.camera_matrix)
        return pts.reshape(-1, 2)

    def pixel_to_floor(self, uv, height: float | None = None) -> np.ndarray:
        """Floor (x, y) in metres of image points that lie ``height`` m above the floor.

        ``height`` None means the calibrated plane. Returns shape (N, 2).
        """
        H = self.homography_at(self.plane_height if height is None else height)
        pts = self.undistort(uv)
        return cv2.perspectiveTransform(pts.reshape(-1, 1, 2), H).reshape(-1, 2)

    def floor_to_pixel(self, xy, height: float | None = None) -> np.ndarray:
        """Inverse of pixel_to_floor (undistorted pixels); for drawing and checks."""
        H = np.linalg.inv(self.homography_at(self.plane_height if height is None else height))
        xy = np.asarray(xy, float).reshape(-1, 1, 2)
        return cv2.perspectiveTransform(xy, H).reshape(-1, 2)

    def floor_view(self, height: float) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) m of the plane ``height`` m up that the image
        covers: the box through the image's outer corners (exact for a camera
        looking straight down, larger than the view for a tilted one)."""
        if self.image_size is None:
            raise ValueError('the calibration has no image_size: its floor view is unknown')
        w, h = self.image_size
        corners = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [-0.5, h - 0.5], [w - 0.5, h - 0.5]])
        xy = self.pixel_to_floor(corners, height)
        return (float(xy[:, 0].min()), float(xy[:, 0].max()), float(xy[:, 1].min()), float(xy[:, 1].max()))

    def homography_at(self, height: float) -> np.ndarray:
        """Pixel -> plane homography for a plane ``height`` m above the floor."""
        if math.isclose(height, self.plane_height, abs_tol=1e-9):
            return self.homography
        key = round(float(height), 9)
        if key not in self._by_height:
            if self.camera_matrix is None:
                raise ValueError(
                    f'calibration is for height {self.plane_height} m; re-aiming it at '
                    f'{height} m needs camera_matrix in the calibration YAML')
            K = self.camera_matrix
            r1, r2, r3, t = camera_pose_from_homography(K, self.homography)
            t_h = t + r3 * (height - self.plane_height)
            G = K @ np.column_stack([r1, r2, t_h])
            self._by_height[key] = np.linalg.inv(G / G[2, 2])
        return self._by_height[key]

    def camera_position(self) -> np.ndarray | None:
        """Camera centre (x, y, z) in the floor frame, if the intrinsics are known."""
        if self.camera_matrix is None:
            return None
        r1, r2, r3, t = camera_pose_from_homography(self.camera_matrix, self.homography)
        R = np.column_stack([r1, r2, r3])
        c = -R.T @ t
        c[2] += self.plane_height
        return c

    # --- YAML -------------------------------------------------------------
    def to_dict(self) -> dict:
        d = {'homography': [[float(v) for v in row] for row in self.homography],
             'plane_height': float(self.plane_height)}
        if self.camera_matrix is not None:
            d['camera_matrix'] = [[float(v) for v in row] for row in self.camera_matrix]
        if self.dist_coeffs is not None:
            d['dist_coeffs'] = [float(v) for v in self.dist_coeffs]
        if self.image_size is not None:
            d['image_size'] = [int(v) for v in self.image_size]
        if self.source:
            d['source'] = self.source
        return d

    @classmethod
    def from_dict(cls, d: dict) -> 'Calibration':
        size = d.get('image_size')
        return cls(d['homography'], float(d.get('plane_height', 0.0)), d.get('camera_matrix'),
                   d.get('dist_coeffs'), tuple(size) if size else None, d.get('source', ''))

    @classmethod
    def load(cls, path) -> 'Calibration':
        with open(path) as f:
            return cls.from_dict(yaml.safe_load(f))

    def save(self, path, comment: str = '') -> None:
        text = yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=None)
        head = ''.join(f'# {line}\n' for line in comment.splitlines())
        Path(path).write_text(head + text)

    # --- construction -------------------------------------------------------
    @classmethod
    def from_points(cls, pixels, floor_xy, plane_height=0.0, camera_matrix=None,
                    dist_coeffs=None, image_size=None, source='') -> 'Calibration':
        """Least-squares homography from >= 4 pixel/floor pairs (not three on a line)."""
        pixels = np.asarray(pixels, float).reshape(-1, 2)
        floor_xy = np.asarray(floor_xy, float).reshape(-1, 2)
        if len(pixels) != len(floor_xy) or len(pixels) < 4:
            raise ValueError(f'need >= 4 pixel/floor pairs, got {len(pixels)}/{len(floor_xy)}')
        cal = cls(np.eye(3), plane_height, camera_matrix, dist_coeffs, image_size, source)
        und = cal.undistort(pixels)
        H, _ = cv2.findHomography(und, floor_xy, 0)
        if H is None or abs(np.linalg.det(H)) < 1e-15:
            raise ValueError('points give no homography (three or more on a line?)')
        cal.homography = H / H[2, 2]
        return cal

    @classmethod
    def from_camera(cls, camera_matrix, cam_position, cam_rotation, image_size=None,
                    dist_coeffs=None, source='') -> 'Calibration':
        """Exact floor homography of a known pinhole camera.

        ``cam_rotation`` has the camera's axes (OpenCV: x right, y down, z
        forward) as columns in the floor frame; ``cam_position`` is its centre.
        """
        K = np.asarray(camera_matrix, float)
        R_wc = np.asarray(cam_rotation, float).reshape(3, 3)
        R = R_wc.T                                  # floor -> camera
        t = -R @ np.asarray(cam_position, float)
        G = K @ np.column_stack([R[:, 0], R[:, 1], t])   # floor (x, y, 1) -> pixel
        H = np.linalg.inv(G)
        return cls(H / H[2, 2], 0.0, K, dist_coeffs, image_size, source)

    def reprojection_errors(self, pixels, floor_xy) -> np.ndarray:
        """Distance (m) on the plane between each point and its mapped pixel."""
        return np.linalg.norm(self.pixel_to_floor(pixels) - np.asarray(floor_xy, float).reshape(-1, 2), axis=1)


def camera_pose_from_homography(K, H_pixel_to_plane):
    """Rotation columns r1, r2, r3 and translation t (plane -> camera) of a plane homography.

    Zhang's decomposition: inv(H) ~ K [r1 r2 t]; the scale makes r1, r2 unit
    length, the sign puts the plane in front of the camera, and an SVD makes
    the rotation orthonormal again after noise.
    """
    B = np.linalg.inv(K) @ np.linalg.inv(H_pixel_to_plane)
    lam = 2.0 / (np.linalg.norm(B[:, 0]) + np.linalg.norm(B[:, 1]))
    if B[2, 2] * lam < 0:
        lam = -lam
    r1, r2, t = lam * B[:, 0], lam * B[:, 1], lam * B[:, 2]
    U, _, Vt = np.linalg.svd(np.column_stack([r1, r2, np.cross(r1, r2)]))
    R = U @ Vt
    return R[:, 0], R[:, 1], R[:, 2], t


# --- console command --------------------------------------------------------
_USAGE = """\
Compute the pixel->floor calibration YAML.

  calibrate --points pairs.yaml --out calibration.yaml
      pairs.yaml: points: [{pixel: [u, v], floor: [x, y]}, ...]   (>= 4, metres)
      optional: plane_height, camera_matrix, dist_coeffs, image_size

  calibrate --markers views.yaml --out calibration.yaml [--params localizer.yaml]
      views.yaml: marker_height: 0.07
                  views: [{image: a.png, yellow: [x, y], blue: [x, y]}, ...]  (>= 2 views)
      The robot stands at measured places; its markers are detected in each
      image (thresholds from --params, the node's parameter YAML) and their
      floor positions pair with the detected centres. The plane is the
      markers' height, so no intrinsics are needed.
"""


def _detector_from_params(path):
    from snapbot_localizer.localizer import LocalizerSettings
    if not path:
        return LocalizerSettings.from_values().detector_config()
    return LocalizerSettings.from_params_file(path).detector_config()


def marker_pairs(views_yaml: Path, params_file: str | None = None):
    """Detected marker pixels and their floor positions from a views YAML."""
    from snapbot_localizer.detector import MarkerDetector
    spec = yaml.safe_load(views_yaml.read_text())
    det = MarkerDetector(_detector_from_params(params_file))
    pixels, floor, size = [], [], None
    for view in spec['views']:
        img_path = (views_yaml.parent / view['image'])
        bgr = cv2.imread(str(img_path))
        if bgr is None:
            raise ValueError(f'cannot read image {img_path}')
        size = (bgr.shape[1], bgr.shape[0])
        found = det.detect(bgr, order='bgr')
        for colour in ('yellow', 'blue'):
            if len(found[colour]) != 1:
                raise ValueError(f'{img_path}: {len(found[colour])} {colour} markers, need exactly 1')
            m = found[colour][0]
            pixels.append((m.u, m.v))
            floor.append(view[colour])
    return np.array(pixels), np.array(floor, float), float(spec['marker_height']), size, spec


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='calibrate', description=_USAGE,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument('--points', type=Path, help='YAML of pixel/floor pairs')
    src.add_argument('--markers', type=Path, help='YAML of robot views with marker floor positions')
    ap.add_argument('--params', help='localizer parameter YAML (marker thresholds)')
    ap.add_argument('--out', type=Path, required=True, help='calibration YAML to write')
    args = ap.parse_args(argv)
    try:
        if args.points:
            spec = yaml.safe_load(args.points.read_text())
            pixels = np.array([p['pixel'] for p in spec['points']], float)
            floor = np.array([p['floor'] for p in spec['points']], float)
            height, size = float(spec.get('plane_height', 0.0)), spec.get('image_size')
            src_name = f'points from {args.points.name}'
        else:
            pixels, floor, height, size, spec = marker_pairs(args.markers, args.params)
            src_name = f'markers detected in {len(spec["views"])} views of {args.markers.name}'
        cal = Calibration.from_points(pixels, floor, height, spec.get('camera_matrix'),
                                      spec.get('dist_coeffs'), size, src_name)
    except (ValueError, KeyError, OSError) as e:
        print(f'calibrate: {e}', file=sys.stderr)
        return 1
    err = cal.reprojection_errors(pixels, floor)
    cal.save(args.out, f'pixel -> floor calibration, written by `calibrate` ({src_name}).\n'
                       f'{len(err)} points, RMS residual {1000 * np.sqrt(np.mean(err ** 2)):.2f} mm, '
                       f'max {1000 * err.max():.2f} mm.')
    print(f'wrote {args.out}: {len(err)} points, RMS residual {1000 * np.sqrt(np.mean(err ** 2)):.2f} mm, '
          f'max {1000 * err.max():.2f} mm')
    return 0


if __name__ == '__main__':
    sys.exit(main())
