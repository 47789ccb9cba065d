"""Pose from the two markers, and every way a frame gives no pose instead of a wrong one."""
import math
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from snapbot_localizer.localizer import Localizer, LocalizerSettings

CONFIG = Path(__file__).resolve().parents[2] / 'ros2_ws/src/snapbot_localizer/config/localizer.yaml'


@pytest.fixture
def loc(cam_calibration):
    return Localizer(cam_calibration, LocalizerSettings.from_params_file(CONFIG))


def test_config_yaml_is_the_settings_and_bad_values_are_refused():
    params = yaml.safe_load(CONFIG.read_text())['/**']['ros__parameters']
    settings = LocalizerSettings.from_values()  # every field from the YAML, nothing else in it
    assert settings.as_dict() == params
    assert settings.marker_distance == pytest.approx(0.07)  # the MJCF's discs
    with pytest.raises(ValueError, match='must not exceed yellow_hsv_high'):
        settings.replace(yellow_hsv_low=[40, 90, 50])
    with pytest.raises(ValueError, match='open_kernel must be an odd number'):
        settings.replace(open_kernel=4)


@pytest.mark.parametrize('x, y, yaw', [(0.0, 0.0, 0.0), (0.4, -0.3, 1.0), (-0.5, 0.6, -2.5), (0.7, 0.8, math.pi)])
def test_pose_is_the_midpoint_heading_back_to_front(loc, synth, cam, x, y, yaw):
    img, _, _ = synth.render_robot(cam, x, y, yaw)
    est = loc.process(img, 1.0)
    assert est.ok, est.reason
    assert (est.x, est.y) == pytest.approx((x, y), abs=0.002)
    assert abs(math.remainder(est.yaw - yaw, 2 * math.pi)) < math.radians(1.0)


@pytest.mark.parametrize('show, reason', [((), 'no marker'), (('yellow',), 'only yellow marker'),
                                          (('blue',), 'only blue marker')])
def test_missing_markers_give_no_pose(loc, synth, cam, show, reason):
    img, _, _ = synth.render_robot(cam, 0.1, 0.2, 0.3, show=show)
    est = loc.process(img, 1.0)
    assert not est.ok and est.reason == reason and math.isnan(est.x)


@pytest.mark.parametrize('dist', [0.04, 0.11])
def test_markers_at_an_implausible_distance_give_no_pose(loc, synth, cam, dist):
    img, _, _ = synth.render_robot(cam, 0.1, 0.2, 0.3, dist=dist)
    est = loc.process(img, 1.0)
    assert not est.ok and est.reason.startswith('implausible marker distance')


def test_a_stray_yellow_disc_does_not_move_the_pose(loc, synth, cam):
    """Of several yellow candidates, the one at the markers' distance from blue is taken."""
    img, _, _ = synth.render_robot(cam, 0.1, 0.2, 0.3)
    synth.draw_disc(img, cam.project([[-0.4, -0.3, 0.0]])[0], 11, synth.YELLOW_RGB)
    est = loc.process(img, 1.0)
    assert est.ok and (est.x, est.y) == pytest.approx((0.1, 0.2), abs=0.002)


def test_a_jump_faster_than_the_robot_gives_no_pose(loc, synth, cam):
    assert loc.process(synth.render_robot(cam, 0.0, 0.0, 0.0)[0], 10.0).ok
    # 0.3 m in 0.1 s is 3 m/s: a false detection, not the robot.
    est = loc.process(synth.render_robot(cam, 0.3, 0.0, 0.0)[0], 10.1)
    assert not est.ok and est.reason.startswith('pose jump')
    # Turning half a turn in 0.1 s is as impossible.
    est = loc.process(synth.render_robot(cam, 0.0, 0.0, math.pi)[0], 10.2)
    assert not est.ok and est.reason.startswith('heading jump')
    # A walking pace is fine, measured from the last accepted pose.
    assert loc.process(synth.render_robot(cam, 0.01, 0.0, 0.05)[0], 10.3).ok


def test_a_teleport_is_accepted_after_consistent_frames(loc, synth, cam):
    """A sim reset or a carried robot: reacquire_frames steady frames confirm the new place."""
    assert loc.process(synth.render_robot(cam, 0.0, 0.0, 0.0)[0], 1.0).ok
    far = synth.render_robot(cam, 0.5, 0.4, 1.0)[0]
    results = [loc.process(far, 1.0 + 0.1 * k) for k in range(1, 4)]
    assert [r.ok for r in results] == [False, False, True]
    assert results[-1].reason.startswith('reacquired') and results[-1].x == pytest.approx(0.5, abs=0.002)


def test_time_going_back_restarts_the_track(loc, synth, cam):
    assert loc.process(synth.render_robot(cam, 0.0, 0.0, 0.0)[0], 5.0).ok
    assert loc.process(synth.render_robot(cam, 0.5, 0.4, 1.0)[0], 0.1).ok


def test_core_imports_without_rclpy():
    """The detector, calibration and localizer run where ROS does not (scripts, notebooks)."""
    code = ("import sys; sys.modules['rclpy'] = None; "
            "import snapbot_localizer.detector, snapbot_localizer.calibration, snapbot_localizer.localizer")
    run = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
