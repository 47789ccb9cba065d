"""Pixel -> floor calibration: homography from points, YAML, marker-height
parallax through the camera matrix, lens distortion, the calibrate command."""
import subprocess
import sys

import cv2
import numpy as np
import pytest
import yaml

from snapbot_localizer.calibration import Calibration, main

GRID = np.array([[x, y] for x in (-0.6, 0.0, 0.6) for y in (-0.4, 0.0, 0.4)])


def test_four_points_give_the_floor_map(cam):
    cal = Calibration.from_points(cam.project(GRID[[0, 2, 6, 8]]), GRID[[0, 2, 6, 8]])
    rng = np.random.default_rng(0)
    xy = rng.uniform([-0.7, -0.5], [0.7, 0.5], (50, 2))
    assert np.abs(cal.pixel_to_floor(cam.project(xy)) - xy).max() < 1e-6
    assert np.abs(cal.floor_to_pixel(xy) - cam.project(xy)).max() < 1e-3


def test_yaml_round_trip(cam, tmp_path):
    cal = Calibration.from_points(cam.project(GRID), GRID, camera_matrix=cam.K, image_size=(640, 480),
                                  dist_coeffs=[0.01, 0, 0, 0, 0])
    cal.save(tmp_path / 'c.yaml', 'a comment')
    back = Calibration.load(tmp_path / 'c.yaml')
    assert np.allclose(back.homography, cal.homography) and np.allclose(back.camera_matrix, cam.K)
    assert back.image_size == (640, 480) and np.allclose(back.dist_coeffs, cal.dist_coeffs)


def test_camera_matrix_corrects_marker_height(cam):
    """A floor calibration plus the camera matrix maps points 7 cm up to where they are."""
    cal = Calibration.from_points(cam.project(GRID), GRID, camera_matrix=cam.K)
    xy = np.array([[0.6, 0.4], [-0.5, 0.3], [0.0, 0.0]])
    uv = cam.project(np.column_stack([xy, np.full(3, 0.07)]))
    naive = cal.pixel_to_floor(uv)            # as if the markers lay on the floor
    assert np.linalg.norm(naive - xy, axis=1).max() > 0.02
    assert np.abs(cal.pixel_to_floor(uv, 0.07) - xy).max() < 1e-6
    assert cal.camera_position() == pytest.approx(cam.C, abs=1e-6)


def test_other_height_without_camera_matrix_is_refused(cam):
    cal = Calibration.from_points(cam.project(GRID), GRID)
    with pytest.raises(ValueError, match='camera_matrix'):
        cal.pixel_to_floor([[320, 240]], 0.07)


def test_distortion_is_removed_from_marker_pixels(cam):
    dist = np.array([-0.25, 0.08, 0.001, -0.001, 0.0])
    rvec, _ = cv2.Rodrigues(cam.R_wc.T)
    tvec = -cam.R_wc.T @ cam.C

    def seen(xy):
        pts = np.column_stack([xy, np.zeros(len(xy))])
        return cv2.projectPoints(pts, rvec, tvec, cam.K, dist)[0].reshape(-1, 2)

    wide = GRID * [1.6, 3.0]                  # out to the corners of the view
    cal = Calibration.from_points(seen(wide), wide, camera_matrix=cam.K, dist_coeffs=dist)
    xy = np.array([[0.9, 1.1], [-0.3, 0.2], [-0.8, -1.0]])
    assert np.abs(cal.pixel_to_floor(seen(xy)) - xy).max() < 1e-4
    plain = Calibration.from_points(seen(wide), wide)
    assert np.abs(plain.pixel_to_floor(seen(xy)) - xy).max() > 0.02


@pytest.mark.parametrize('pts', [GRID[:3], GRID[[0, 1, 2, 2]]])
def test_too_few_or_degenerate_points_are_refused(cam, pts):
    with pytest.raises(ValueError):
        Calibration.from_points(cam.project(pts), pts)


def test_calibrate_command_from_point_pairs(cam, tmp_path):
    spec = {'points': [{'pixel': [float(u), float(v)], 'floor': [float(x), float(y)]}
                       for (u, v), (x, y) in zip(cam.project(GRID), GRID)],
            'image_size': [640, 480]}
    (tmp_path / 'pairs.yaml').write_text(yaml.safe_dump(spec))
    assert main(['--points', str(tmp_path / 'pairs.yaml'), '--out', str(tmp_path / 'cal.yaml')]) == 0
    cal = Calibration.load(tmp_path / 'cal.yaml')
    assert np.abs(cal.pixel_to_floor(cam.project([[0.3, -0.2]])) - [0.3, -0.2]).max() < 1e-6
    spec['points'] = spec['points'][:3]
    (tmp_path / 'bad.yaml').write_text(yaml.safe_dump(spec))
    assert main(['--points', str(tmp_path / 'bad.yaml'), '--out', str(tmp_path / 'x.yaml')]) == 1


def test_calibrate_command_from_detected_markers(cam, synth, tmp_path):
    """Robot photographed at measured places: the plane lands at the markers' height."""
    views = []
    for k, (x, y, yaw) in enumerate([(-0.5, -0.3, 0.3), (0.5, -0.3, 2.0), (0.4, 0.35, -1.0), (-0.4, 0.3, 3.0)]):
        img, front, back = synth.render_robot(cam, x, y, yaw)
        cv2.imwrite(str(tmp_path / f'v{k}.png'), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
        views.append({'image': f'v{k}.png', 'yellow': front.tolist(), 'blue': back.tolist()})
    (tmp_path / 'views.yaml').write_text(yaml.safe_dump({'marker_height': 0.1364, 'views': views}))
    out = subprocess.run([sys.executable, '-m', 'snapbot_localizer.calibration', '--markers',
                          str(tmp_path / 'views.yaml'), '--out', str(tmp_path / 'cal.yaml')],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    cal = Calibration.load(tmp_path / 'cal.yaml')
    assert cal.plane_height == 0.1364
    uv = cam.project([[0.1, 0.1, 0.1364]])
    assert np.linalg.norm(cal.pixel_to_floor(uv)[0] - [0.1, 0.1]) < 0.003
