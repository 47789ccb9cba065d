"""Synthetic pinhole views for the localizer's unit tests: discs drawn by
OpenCV with anti-aliasing at sub-pixel positions, projected by a camera that
the tests know exactly (independently of snapbot_localizer.calibration)."""
from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from snapbot_description.markers import marker_geometry

W, H = 640, 480
YELLOW_RGB = (235, 200, 20)
BLUE_RGB = (25, 60, 210)
FLOOR_RGB = (110, 110, 105)
MARKERS = marker_geometry()


class PinholeCamera:
    """A camera at height ``z`` above the floor origin, looking straight down,
    image x along floor -y and image y along floor -x (rotated like a real
    ceiling mount would be, so the tests do not rely on aligned axes)."""

    def __init__(self, z=2.0, fov_deg=60.0, w=W, h=H, tilt_deg=3.0, xy=(0.05, -0.03)):
        f = 0.5 * h / math.tan(math.radians(fov_deg) / 2)
        self.K = np.array([[f, 0, w / 2 - 0.5], [0, f, h / 2 - 0.5], [0, 0, 1.0]])
        # Camera axes (x right, y down, z forward) as columns in the floor frame.
        R = np.array([[0, -1, 0], [-1, 0, 0], [0, 0, -1.0]])
        t = math.radians(tilt_deg)
        tilt = np.array([[1, 0, 0], [0, math.cos(t), -math.sin(t)], [0, math.sin(t), math.cos(t)]])
        self.R_wc = tilt @ R
        self.C = np.array([xy[0], xy[1], z])
        self.size = (w, h)

    def project(self, pts):
        pts = np.atleast_2d(np.asarray(pts, float))
        if pts.shape[1] == 2:
            pts = np.column_stack([pts, np.zeros(len(pts))])
        pc = (pts - self.C) @ self.R_wc          # floor -> camera coordinates
        uv = (self.K @ pc.T).T
        return uv[:, :2] / uv[:, 2:3]

    def radius_px(self, xyz, r):
        a = self.project([xyz])[0]
        b = self.project([np.asarray(xyz) + [r, 0, 0]])[0]
        return float(np.linalg.norm(b - a))


def draw_disc(img, uv, r_px, rgb):
    s = 16
    cv2.circle(img, (int(round(uv[0] * s)), int(round(uv[1] * s))), int(round(r_px * s)),
               rgb, -1, cv2.LINE_AA, 4)


def render_robot(cam, x, y, yaw, dist=MARKERS.distance, height=0.1364, radius=MARKERS.radius,
                 show=('yellow', 'blue'), floor=FLOOR_RGB):
    """RGB image of the two markers of a robot at (x, y, yaw); returns it and
    the floor xy of the yellow (front) and blue (back) centres."""
    img = np.zeros((cam.size[1], cam.size[0], 3), np.uint8)
    img[:] = floor
    c, s = math.cos(yaw), math.sin(yaw)
    front = np.array([x + c * dist / 2, y + s * dist / 2, height])
    back = np.array([x - c * dist / 2, y - s * dist / 2, height])
    for name, p, rgb in (('yellow', front, YELLOW_RGB), ('blue', back, BLUE_RGB)):
        if name in show:
            draw_disc(img, cam.project([p])[0], cam.radius_px(p, radius), rgb)
    return img, front[:2], back[:2]


@pytest.fixture
def cam():
    return PinholeCamera()


@pytest.fixture
def cam_calibration(cam):
    from snapbot_localizer.calibration import Calibration
    return Calibration.from_camera(cam.K, cam.C, cam.R_wc, cam.size)


@pytest.fixture
def synth():
    """This module (PinholeCamera, render_robot, draw_disc, colours) for tests."""
    import sys
    return sys.modules[__name__]
