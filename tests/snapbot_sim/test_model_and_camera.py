"""The MJCF agrees with the joint table, and the camera shows the markers
where the ground truth and the camera model say they are (what the
localizer's tests build on)."""
import math

import cv2
import mujoco
import numpy as np
import pytest

from snapbot_description import load_joint_table
from snapbot_sim.simulator import SnapbotSim

TABLE = load_joint_table()


@pytest.fixture(scope='module')
def sim():
    s = SnapbotSim()
    yield s
    s.close()


def marker_centroid(img, colour):
    """Centre of the saturated yellow or blue pixels (image moments), or None."""
    hsv = cv2.cvtColor(img, cv2.COLOR_RGB2HSV)
    lo, hi = {'yellow': ((20, 150, 150), (35, 255, 255)), 'blue': ((100, 150, 150), (130, 255, 255))}[colour]
    mask = cv2.inRange(hsv, np.array(lo), np.array(hi))
    m = cv2.moments(mask, binaryImage=True)
    return None if m['m00'] == 0 else np.array([m['m10'] / m['m00'], m['m01'] / m['m00']])


def test_model_has_the_joint_tables_joints_in_order_with_its_limits(sim):
    m = sim.model
    hinges = [m.joint(i) for i in range(m.njnt) if m.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE]
    assert tuple(j.name for j in hinges) == TABLE.names
    np.testing.assert_allclose([j.range for j in hinges], np.c_[TABLE.lower, TABLE.upper], atol=1e-4)
    acts = [m.actuator(i) for i in range(m.nu)]
    assert tuple(a.name for a in acts) == TABLE.names
    np.testing.assert_allclose([a.ctrlrange for a in acts], np.c_[TABLE.lower, TABLE.upper], atol=1e-4)
    np.testing.assert_allclose([a.forcerange[1] for a in acts], TABLE.effort)


def test_total_mass_is_that_of_the_real_robot(sim):
    assert sim.model.body('torso').subtreemass[0] == pytest.approx(1.10, abs=0.02)


@pytest.mark.parametrize('pose', [(0.0, 0.0, 0.0), (0.4, -0.3, 1.2), (-0.5, 0.35, -2.8)])
def test_reset_puts_the_robot_at_the_pose_standing(sim, pose):
    sim.reset(*pose)
    x, y, yaw = sim.body_pose()
    assert (x, y) == pytest.approx(pose[:2], abs=2e-3)
    assert math.remainder(yaw - pose[2], 2 * math.pi) == pytest.approx(0.0, abs=1e-2)
    # Standing: the torso is well above the floor and the joints near home.
    assert sim.data.xpos[sim.model.body('torso').id, 2] > 0.09
    np.testing.assert_allclose(sim.joint_state()[0], TABLE.home, atol=0.05)
    assert sim.warnings() == {}


def test_yellow_marker_is_in_front_of_the_blue_one(sim):
    sim.reset(0.2, 0.1, 0.7)
    p = sim.marker_positions()
    heading = math.atan2(*(p['yellow'] - p['blue'])[::-1])
    assert heading == pytest.approx(0.7, abs=0.02)
    np.testing.assert_allclose((p['yellow'] + p['blue']) / 2, [0.2, 0.1], atol=3e-3)


def test_camera_covers_the_workspace_and_looks_straight_down(sim):
    cam = sim.camera_model()
    corners = cam.floor_point(np.array([[0, 0], [cam.width - 1, cam.height - 1]]))
    assert corners[1, 0] - corners[0, 0] >= 1.5       # image right = world +x
    assert corners[0, 1] - corners[1, 1] >= 1.1       # image down = world -y
    np.testing.assert_allclose(cam.project(corners), [[0, 0], [cam.width - 1, cam.height - 1]], atol=1e-9)
    np.testing.assert_allclose(cam.rotation @ [0, 0, 1], [0, 0, -1])


@pytest.mark.parametrize('pose', [(0.0, 0.0, 0.0), (0.5, 0.35, 2.0), (-0.6, -0.4, -1.0)])
def test_image_shows_both_discs_where_the_camera_model_projects_them(sim, pose):
    sim.reset(*pose)
    img = sim.render_camera()
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8
    cam = sim.camera_model()
    for colour, p in sim.marker_positions_3d().items():
        found = marker_centroid(img, colour)
        assert found is not None, f'no {colour} pixels: washed out?'
        np.testing.assert_allclose(found, cam.project(p), atol=0.6)


def test_camera_parameters_change_the_image():
    s = SnapbotSim(camera_height=2.0, camera_fovy=40.0, image_width=320, image_height=240, render_samples=4)
    try:
        img = s.render_camera()
        cam = s.camera_model()
        assert img.shape == (240, 320, 3)
        assert cam.position[2] == pytest.approx(2.0)
        assert cam.fy == pytest.approx(120 / math.tan(math.radians(20)))
        for colour, p in s.marker_positions_3d().items():
            np.testing.assert_allclose(marker_centroid(img, colour), cam.project(p), atol=0.6)
    finally:
        s.close()


def test_markers_stay_saturated_under_the_scene_lights(sim):
    sim.reset()
    img = sim.render_camera()
    hsv = cv2.cvtColor(img, cv2.COLOR_RGB2HSV)
    cam = sim.camera_model()
    for p in sim.marker_positions_3d().values():
        u, v = np.round(cam.project(p)).astype(int)
        assert hsv[v, u, 1] > 230 and hsv[v, u, 2] > 200


def test_goals_are_quantised_to_servo_ticks(sim):
    q = sim.quantize(np.full(8, 0.1234))
    tick = load_joint_table().servo_tick
    assert tick == pytest.approx(math.radians(300.0) / 1024)  # the paper's servo
    np.testing.assert_allclose(q / tick, np.round(q / tick), atol=1e-9)
    assert np.all(np.abs(q - 0.1234) <= tick / 2)
    np.testing.assert_allclose(sim.quantize(np.full(8, 5.0)), TABLE.upper)


def test_sim_yaml_holds_every_simconfig_field_and_bad_values_are_refused():
    from snapbot_sim.settings import SimConfig
    config = SimConfig.from_values()  # refuses a YAML that misses a field or has an unknown one
    assert config.camera_height == 1.2 and config.operator_area == (-0.4, 0.4, -0.3, 0.3)
    with pytest.raises(ValueError, match=r'pose_rate must be in \[0, 1000\], got -5.0'):
        config.replace(pose_rate=-5)
    with pytest.raises(ValueError, match="image_width must be an integer, got 6.5"):
        SnapbotSim(image_width=6.5)
    # The view the reward node judges walking out by: at the markers' height, 1.48 m x 1.10 m.
    x0, x1, y0, y1 = config.floor_view(0.1364)
    assert (x1 - x0, y1 - y0) == (pytest.approx(1.477, abs=1e-3), pytest.approx(1.107, abs=1e-3))


def test_reset_draws_friction_and_mass_from_their_ranges_and_never_compounds():
    """Domain randomisation: each reset scales the nominal floor and robot anew."""
    nominal = SnapbotSim()
    friction0, mass0 = nominal.model.geom_friction[:, 0].copy(), nominal.model.body_mass.sum()
    sim = SnapbotSim(friction_scale=(0.8, 1.2), mass_scale=(0.9, 1.1), seed=4)
    drawn = []
    for _ in range(6):
        sim.reset()
        f, m = sim.dynamics
        drawn.append((f, m))
        assert 0.8 <= f <= 1.2 and 0.9 <= m <= 1.1
        np.testing.assert_allclose(sim.model.geom_friction[:, 0], friction0 * f)
        assert sim.model.body_mass.sum() == pytest.approx(mass0 * m)
        assert sim.data.xpos[sim.model.body('torso').id, 2] > 0.09  # standing on any of these floors
    assert len(set(drawn)) == 6
    # The same seed draws the same floors; a fixed range [a, a] draws nothing,
    # so the reset noise is what the unrandomised sim draws.
    again = SnapbotSim(friction_scale=(0.8, 1.2), mass_scale=(0.9, 1.1), seed=4)
    again.reset()
    assert again.dynamics == drawn[0]
    fixed = SnapbotSim(friction_scale=(1.1, 1.1), mass_scale=(1.0, 1.0), reset_noise=0.03, seed=2)
    plain = SnapbotSim(reset_noise=0.03, seed=2)
    assert fixed.dynamics == (1.1, 1.0) and plain.dynamics == (1.0, 1.0)
    fixed.reset(), plain.reset()
    assert fixed.body_pose()[2] == pytest.approx(plain.body_pose()[2], abs=2e-3)
    with pytest.raises(ValueError, match=r'mass_scale must be \[lo, hi\] with 0 < lo <= hi, got \[1.2, 0.8\]'):
        SnapbotSim(mass_scale=(1.2, 0.8))
    for s in (nominal, sim, again, fixed, plain):
        s.close()


def test_with_friction_patches_the_floor_under_the_torso_sets_the_friction_not_the_reset():
    """friction_patch: each square has its own draw, the same for the seed
    whatever was visited first; walking onto another square changes the
    friction mid-run, a reset at the same place does not."""
    nominal = SnapbotSim()
    friction0 = nominal.model.geom_friction[:, 0].copy()
    sim = SnapbotSim(friction_scale=(0.8, 1.2), mass_scale=(0.9, 1.1), friction_patch=0.3, seed=3)
    squares = [sim.floor_friction(0.3 * i + 0.15, 0.15) for i in range(-3, 3)]
    assert all(0.8 <= f <= 1.2 for f in squares) and len(set(squares)) == 6
    assert sim.floor_friction(0.16, 0.29) == squares[3]   # the same square
    other = SnapbotSim(friction_scale=(0.8, 1.2), friction_patch=0.3, seed=3)
    assert [other.floor_friction(0.3 * i + 0.15, 0.15) for i in reversed(range(-3, 3))] == squares[::-1]
    masses = set()
    for _ in range(3):
        sim.reset(0.15, 0.15)
        assert sim.dynamics[0] == squares[3]
        masses.add(sim.dynamics[1])
    assert len(masses) == 3   # the mass is still drawn at each reset
    sim.reset(-0.75, 0.15)
    assert sim.dynamics[0] == squares[0]
    # Dragged onto the next square, the sim's own look at the floor applies its friction.
    sim.reset(0.29, 0.15)
    root = sim.model.jnt_qposadr[sim.model.joint('root').id]
    sim.data.qpos[root] += 0.05
    sim.step(int(0.1 / sim.model.opt.timestep))
    assert sim.dynamics[0] == squares[4]
    np.testing.assert_allclose(sim.model.geom_friction[:, 0], friction0 * squares[4])
    with pytest.raises(ValueError, match=r'friction_patch must be in \[0, 10\], got -0.3'):
        SnapbotSim(friction_patch=-0.3)
    for s in (nominal, sim, other):
        s.close()

def test_servo_load_is_the_share_of_the_effort_limit_and_grows_with_the_mass():
    """What scripts/bench.sh torque_margin reports: standing at home, every servo
    holds the robot below its limit, and a heavier robot takes more torque."""
    light, heavy = SnapbotSim(), SnapbotSim(mass_scale=(1.5, 1.5))
    for s in (light, heavy):
        s.idle(0.5)
    a, b = light.servo_load(), heavy.servo_load()
    assert a.shape == (len(TABLE),) and np.all(a >= 0) and np.all(b <= 1.0 + 1e-9)
    assert b.sum() > 1.2 * a.sum()
    light.close(), heavy.close()


def _set_body(sim, x=0.0, y=0.0, roll=0.0):
    """Place the torso by hand (no physics): for what the camera could see."""
    q = sim._root_q
    sim.data.qpos[q:q + 7] = [x, y, 0.3, math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0]
    mujoco.mj_forward(sim.model, sim.data)


@pytest.mark.parametrize('x, y, roll_deg, seen', [
    (0.0, 0.0, 0.0, True), (0.5, 0.3, 0.0, True),
    (1.0, 0.0, 0.0, False), (0.0, -0.8, 0.0, False),   # outside the image
    (0.0, 0.0, 50.0, True), (0.0, 0.0, 80.0, False),   # the limit is 70 deg
    (0.0, 0.0, 180.0, False)])                          # on its back
def test_markers_visible_only_where_the_camera_could_see_them(sim, x, y, roll_deg, seen):
    _set_body(sim, x, y, math.radians(roll_deg))
    try:
        assert sim.tilt() == pytest.approx(math.radians(roll_deg), abs=1e-6)
        assert sim.markers_visible() is seen
        if seen:  # and the camera really shows both discs
            img = sim.render_camera()
            assert marker_centroid(img, 'yellow') is not None and marker_centroid(img, 'blue') is not None
    finally:
        sim.reset()
