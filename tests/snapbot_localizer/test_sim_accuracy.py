"""Accuracy on images rendered by the MuJoCo sim (snapbot_sim.SnapbotSim) at
poses across the camera's view, against the sim's ground truth: position
within 5 mm and heading within 2 degrees, also under changed lighting (of
the image and of the model's lights) and with image noise; and the markers'
tilt: right under the camera, a lower bound elsewhere, blind to a roll."""
import math
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from snapbot_localizer.calibration import Calibration
from snapbot_localizer.localizer import Localizer, LocalizerSettings
from snapbot_sim import simulator as sim_mod

PKG = Path(__file__).resolve().parents[2] / 'ros2_ws/src/snapbot_localizer'
SETTINGS = LocalizerSettings.from_params_file(PKG / 'config/localizer.yaml')
POS_TOL, YAW_TOL = 0.005, math.radians(2.0)


@pytest.fixture(scope='module')
def sim():
    s = sim_mod.SnapbotSim()
    yield s
    s.close()


def view_poses(sim, n_x=6, n_y=4, seed=0):
    """A grid over the whole view (markers fully inside it), random headings."""
    cm = sim.camera_model()
    corners = cm.floor_point(np.array([[0, 0], [cm.width - 1, cm.height - 1]]), SETTINGS.marker_height)
    margin = SETTINGS.marker_distance / 2 + 0.025 + 0.01   # half the pair + disc radius + 1 cm
    (x0, y0), (x1, y1) = np.sort(corners[:, :2], axis=0) + [[margin, margin], [-margin, -margin]]
    rng = np.random.default_rng(seed)
    return [(x, y, rng.uniform(-math.pi, math.pi)) for x in np.linspace(x0, x1, n_x)
            for y in np.linspace(y0, y1, n_y)]


def errors(sim, loc, poses, transform=lambda img, k: img):
    """(position error m, heading error rad) per pose; a pose without estimate fails."""
    out = []
    for k, pose in enumerate(poses):
        sim.reset(*pose)
        loc.reset()
        est = loc.process(transform(sim.render_camera(), k), 1.0)
        assert est.ok, f'no pose at {pose}: {est.reason}'
        x, y, yaw = sim.body_pose()
        out.append((math.hypot(est.x - x, est.y - y), abs(math.remainder(est.yaw - yaw, 2 * math.pi))))
    return np.array(out)


def noisy(sigma):
    def f(img, k):
        rng = np.random.default_rng(k)
        return np.clip(img + rng.normal(0.0, sigma, img.shape), 0, 255).astype(np.uint8)
    return f


def brightness(gain, offset):
    return lambda img, k: np.clip(img.astype(float) * gain + offset, 0, 255).astype(np.uint8)


@pytest.fixture(scope='module')
def localizer():
    return Localizer(Calibration.load(PKG / 'config/calibration_sim.yaml'), SETTINGS)


def test_shipped_calibration_matches_the_sims_camera(sim, localizer):
    cm = sim.camera_model()
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(-0.7, 0.7, 20), rng.uniform(-0.5, 0.5, 20), rng.uniform(0, 0.2, 20)])
    uv = cm.project(pts)
    for p, q in zip(pts, uv):
        assert np.linalg.norm(localizer.calibration.pixel_to_floor([q], p[2])[0] - p[:2]) < 1e-6


def test_marker_facts_in_config_match_the_model(sim):
    sim.reset()
    m = sim.marker_positions_3d()
    assert np.linalg.norm(m['yellow'][:2] - m['blue'][:2]) == pytest.approx(SETTINGS.marker_distance, abs=1e-4)
    assert m['yellow'][2] == pytest.approx(SETTINGS.marker_height, abs=5e-4)


@pytest.mark.parametrize('name, transform', [
    ('as rendered', lambda img, k: img),
    ('image at half brightness', brightness(0.5, 0)),
    ('image brighter', brightness(1.15, 40)),
    ('gaussian noise sigma 10', noisy(10.0)),
])
def test_accuracy_across_the_view(sim, localizer, name, transform):
    err = errors(sim, localizer, view_poses(sim), transform)
    assert err[:, 0].max() <= POS_TOL, f'{name}: position errors (mm) {np.round(1000 * err[:, 0], 2)}'
    assert err[:, 1].max() <= YAW_TOL, f'{name}: heading errors (deg) {np.round(np.degrees(err[:, 1]), 2)}'


def tipped(sim, localizer, pose, pitch, roll=0.0):
    """(true tilt, the localizer's estimate or None without a pose), rad."""
    sim.reset(*pose)
    sim.tip(pitch, roll)
    localizer.reset()
    est = localizer.process(sim.render_camera(), 1.0)
    return sim.tilt(), est.tilt if est.ok else None


@pytest.mark.parametrize('yaw', [0.0, 1.0, 2.2])
def test_the_markers_tilt_under_the_camera_is_the_torsos(sim, localizer, yaw):
    for deg in (-30, -15, 15, 30):
        truth, est = tipped(sim, localizer, (0.0, 0.0, yaw), math.radians(deg))
        assert est is not None and est == pytest.approx(truth, abs=math.radians(3)), (deg, est)


def test_the_markers_tilt_elsewhere_is_a_lower_bound_and_blind_to_a_roll(sim, localizer):
    """Off the camera's axis the rays slant: a disc raised and one lowered
    look like a level pair further apart, so the estimate, the least tilt
    that explains the image, can only fall short of the truth."""
    seen = 0
    for x, y in ((0.3, 0.0), (0.5, 0.35), (-0.5, -0.35), (0.0, 0.35)):
        for yaw in (0.0, 1.0, 2.2):
            for deg in (-30, -15, 0, 15, 30):
                truth, est = tipped(sim, localizer, (x, y, yaw), math.radians(deg))
                if est is not None:
                    seen += 1
                    assert est <= truth + math.radians(3), ((x, y, yaw, deg), math.degrees(est))
            _, rolled = tipped(sim, localizer, (x, y, yaw), 0.0, math.radians(25))
            assert rolled is not None and rolled < math.radians(15)
    assert seen >= 45   # of 60: beyond about 30 deg near the edge the pose itself is lost


@pytest.fixture
def dim_warm_lights(sim):
    """The model's lights dimmed to about a third and tinted warm, restored afterwards."""
    m = sim.model
    saved = (m.light_diffuse.copy(), m.vis.headlight.ambient.copy(), m.vis.headlight.diffuse.copy())
    m.light_diffuse[:] *= np.array([0.45, 0.38, 0.3])
    m.vis.headlight.ambient[:] = np.array([0.35, 0.35, 0.35]) * [0.45, 0.38, 0.3]
    m.vis.headlight.diffuse[:] = np.array([0.25, 0.25, 0.25]) * [0.45, 0.38, 0.3]
    yield
    m.light_diffuse[:], m.vis.headlight.ambient[:], m.vis.headlight.diffuse[:] = saved


def test_accuracy_under_dim_warm_light_with_noise(sim, localizer, dim_warm_lights):
    err = errors(sim, localizer, view_poses(sim, 4, 3, seed=1), noisy(6.0))
    assert err[:, 0].max() <= POS_TOL and err[:, 1].max() <= YAW_TOL, np.round(err * [1000, 57.3], 2)


@pytest.mark.parametrize('hidden, reason', [(('yellow', 'blue'), 'no marker'), (('blue',), 'only yellow marker'),
                                            (('yellow',), 'only blue marker')])
def test_covered_markers_give_no_pose(sim, localizer, hidden, reason):
    """A marker covered (its disc painted the torso's grey) yields no pose, not a guess."""
    m = sim.model
    ids = {c: m.material(f'marker_{c}').id for c in ('yellow', 'blue')}
    saved = m.mat_rgba.copy()
    try:
        for c in hidden:
            m.mat_rgba[ids[c]] = m.mat_rgba[m.material('plastic').id]
        sim.reset(0.2, -0.1, 0.7)
        localizer.reset()
        est = localizer.process(sim.render_camera(), 1.0)
    finally:
        m.mat_rgba[:] = saved
    assert not est.ok and est.reason == reason


def test_calibrate_from_detected_markers_then_localize(sim, tmp_path):
    """The `calibrate --markers` path end to end: four views of the robot at
    known places give a marker-plane calibration good to the same accuracy."""
    views = []
    for k, pose in enumerate([(-0.6, -0.4, 0.5), (0.6, -0.4, 2.0), (0.6, 0.4, -1.0), (-0.6, 0.4, 3.0), (0, 0, 1.2)]):
        sim.reset(*pose)
        cv2.imwrite(str(tmp_path / f'v{k}.png'), cv2.cvtColor(sim.render_camera(), cv2.COLOR_RGB2BGR))
        views.append({'image': f'v{k}.png', **{c: p.tolist() for c, p in sim.marker_positions().items()}})
    (tmp_path / 'views.yaml').write_text(yaml.safe_dump({'marker_height': SETTINGS.marker_height, 'views': views}))
    run = subprocess.run([sys.executable, '-m', 'snapbot_localizer.calibration', '--markers',
                          str(tmp_path / 'views.yaml'), '--params', str(PKG / 'config/localizer.yaml'),
                          '--out', str(tmp_path / 'cal.yaml')], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    loc = Localizer(Calibration.load(tmp_path / 'cal.yaml'), SETTINGS)
    err = errors(sim, loc, view_poses(sim, 4, 3, seed=2))
    assert err[:, 0].max() <= POS_TOL and err[:, 1].max() <= YAW_TOL, np.round(err * [1000, 57.3], 2)


def test_ignoring_the_marker_height_would_fail_the_budget(sim):
    """The markers ride 0.14 m up: mapped as if on the floor, edge poses are centimetres off.
    (Shows the accuracy tests above can fail, and why the camera matrix is in the YAML.)"""
    from dataclasses import replace
    cal = Calibration.load(PKG / 'config/calibration_sim.yaml')
    flat = Localizer(cal, replace(SETTINGS, marker_height=0.0, marker_distance_tolerance=0.05))
    err = errors(sim, flat, view_poses(sim, 3, 2))
    assert err[:, 0].max() > 0.05


@pytest.mark.parametrize('gait', ['trot', 'turn'])
def test_every_frame_of_a_walk_gives_a_pose(gait):
    """Frames every 0.05 s of sim time through a 6 s gait: the motion check
    never rejects real walking, and the poses stay close to the truth. The
    torso tilts while a leg pair lifts (the discs bob 0.129..0.140 m), which
    a top view cannot see: heading errors then reach about 2 deg, so this
    test allows 3 deg; the 2 deg budget above is for a robot at rest."""
    from snapbot_description import load_joint_table, make_plan
    from snapbot_description import gaits
    table = load_joint_table()
    t, q = gaits.trot() if gait == 'trot' else gaits.turn('left')
    s = sim_mod.SnapbotSim()
    try:
        frames = []
        s.reset(-0.3, -0.2, 0.3)
        s.add_observer(0.05, lambda sim: frames.append((sim.time, sim.snapshot()[1], sim.body_pose())))
        assert s.execute(make_plan(table.names, t, q, 3, table)).success
        loc = Localizer(Calibration.load(PKG / 'config/calibration_sim.yaml'), SETTINGS)
        err = []
        for time_s, qpos, (x, y, yaw) in frames:
            est = loc.process(s.render_camera(qpos), 10.0 + time_s)
            assert est.ok, f'{gait} at t = {time_s:.2f} s: {est.reason}'
            err.append((math.hypot(est.x - x, est.y - y), abs(math.remainder(est.yaw - yaw, 2 * math.pi))))
        start, end = frames[0][2], frames[-1][2]
        assert math.hypot(end[0] - start[0], end[1] - start[1]) > 0.05 or abs(end[2] - start[2]) > 0.5
    finally:
        s.close()
    err = np.array(err)
    assert len(err) >= 100
    assert err[:, 0].max() <= POS_TOL and err[:, 1].max() <= math.radians(3.0), np.round(err * [1000, 57.3], 2)
