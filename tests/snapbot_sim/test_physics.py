"""Servo-like actuation and ground contact: the robot stands on its torque
limit, walks forward with a trot, turns both ways, is deterministic, and
random in-range commands raise no MuJoCo warning."""
import math

import numpy as np
import pytest

from snapbot_description import load_joint_table, make_plan
from snapbot_ros.settings import node_defaults
from snapbot_description import gaits
from snapbot_sim.simulator import SnapbotSim

TABLE = load_joint_table()
HIPS = [TABLE.index(f'{leg}_hip') for leg in gaits.LEGS]


@pytest.fixture(scope='module')
def sim():
    return SnapbotSim()


def run(sim, trajectory, repeats=3):
    t, q = trajectory
    sim.reset()
    result = sim.execute(make_plan(TABLE.names, t, q, repeats, TABLE))
    assert result.success, result.message
    x, y, _ = sim.body_pose()
    return x, y, math.degrees(sim.last_run.pose[-1, 2]), result


def test_stands_on_four_legs_and_on_a_diagonal_pair(sim):
    sim.reset()
    sim.step(1000)
    torso = sim.model.body('torso').id
    assert sim.data.xpos[torso, 2] > 0.10
    np.testing.assert_allclose(sim.joint_state()[0], TABLE.home, atol=0.03)
    # Holding the body takes a good share of the stall torque, but not all.
    share = np.abs(sim.data.actuator_force[HIPS]) / TABLE.effort[HIPS]
    assert np.all((share > 0.1) & (share < 0.6))
    q = TABLE.home.copy()
    q[[TABLE.index('fr_hip'), TABLE.index('rl_hip')]] = -0.6
    sim.set_command(q)
    sim.step(1000)
    assert sim.data.xpos[torso, 2] > 0.09
    assert abs(sim.joint_state()[0][TABLE.index('fl_hip')]) < 0.1


def test_trot_walks_forward_several_centimetres_in_six_seconds(sim):
    x, y, yaw, _ = run(sim, gaits.trot())
    assert x > 0.05
    assert abs(y) < x / 3 and abs(yaw) < 15


def test_trot_with_swapped_knee_signs_walks_backward(sim):
    t, q = gaits.trot()
    x, _, _, _ = run(sim, (t, -q * np.where(np.isin(np.arange(8), HIPS), -1, 1)))
    assert x < -0.05


@pytest.mark.parametrize('direction, sign', [('left', 1), ('right', -1)])
def test_turning_pattern_turns_tens_of_degrees_the_right_way(sim, direction, sign):
    x, y, yaw, _ = run(sim, gaits.turn(direction))
    assert sign * yaw > 20
    assert math.hypot(x, y) < 0.05


def test_servo_goal_moves_at_most_at_the_joint_velocity(sim):
    sim.reset()
    j = TABLE.index('fl_knee')
    q = TABLE.home.copy()
    q[j] = TABLE.upper[j]
    sim.set_command(q)
    steps = 10  # 0.02 s: the rate-limited goal has gone 0.24 rad of 0.70
    sim.step(steps)
    assert sim.joint_state()[0][j] <= TABLE.velocity[j] * steps * sim.model.opt.timestep + 0.01
    sim.step(200)
    assert sim.joint_state()[0][j] == pytest.approx(TABLE.upper[j], abs=0.05)


def test_the_rate_limit_is_the_same_a_step_at_a_time_and_in_runs_of_steps():
    """Each servo target moves velocity x timestep a step towards its goal and
    takes the goal once within that: bit for bit the same floats whether the
    physics runs a step at a time (an observer every step) or in runs, where
    one numpy call makes a run's targets (SnapbotSim._ramp)."""
    lo, hi = TABLE.lower, TABLE.upper
    goal = np.where(np.arange(len(TABLE)) % 2 == 0, lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))
    goal[0] = TABLE.home[0] + 0.01  # within a step of its goal from the start

    def run(every_step):
        s = SnapbotSim(seed=0)
        act = [s.model.actuator(n).id for n in TABLE.names]
        ctrl = []
        if every_step:
            s.add_observer(s.model.opt.timestep, lambda sim: ctrl.append(sim.data.ctrl[act].copy()))
        start = s.data.ctrl[act].copy()
        s.set_command(goal)
        with s.lock:
            ramp = s._ramp(150)
        s.step(150)
        return s.data.qpos.copy(), ctrl, ramp, start, s.goal

    (a, ctrl, ramp, target, quantized), (b, *_) = run(True), run(False)
    np.testing.assert_array_equal(a, b)
    most = TABLE.velocity * SnapbotSim().model.opt.timestep
    reference = []
    while not np.array_equal(target, quantized):
        diff = quantized - target
        target = np.where(np.abs(diff) <= most, quantized, target + np.clip(diff, -most, most))
        reference.append(target)
    assert 20 < len(reference) < 150
    np.testing.assert_array_equal(ramp, reference)  # up to the step that reaches the goal
    np.testing.assert_array_equal(ctrl[:len(reference)], reference)
    assert all(np.array_equal(c, quantized) for c in ctrl[len(reference):]) and len(ctrl) == 150


def test_same_seed_same_run_different_seed_different_run():
    def track(seed):
        s = SnapbotSim(seed=seed, reset_noise=0.05)
        t, q = gaits.trot()
        s.execute(make_plan(TABLE.names, t, q, 1, TABLE))
        return np.c_[s.last_run.measured, s.last_run.pose]
    a, b, c = track(3), track(3), track(4)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 1e-3


def test_random_in_range_commands_raise_no_mujoco_warning(sim):
    rng = np.random.default_rng(0)
    sim.reset()
    for _ in range(200):  # 10 s, a new goal every 0.05 s
        sim.set_command(rng.uniform(TABLE.lower, TABLE.upper))
        sim.step(25)
        assert np.all(np.abs(sim.data.actuator_force) <= TABLE.effort + 1e-9)
    assert sim.warnings() == {}
    assert np.all(np.isfinite(sim.data.qpos))


@pytest.mark.parametrize('pattern', ['trot', 'left', 'right'])
def test_the_fast_sim_walks_and_turns_as_the_default_one(sim, pattern):
    """train_sim.sh --fast trains on config/fast.yaml (a 4 ms step): its
    physics must still move the robot as the 2 ms sim does, or what it
    trains would not transfer to the sim the evaluator plays."""
    fast = SnapbotSim(**node_defaults('snapbot_sim', 'fast.yaml'))
    assert fast.model.opt.timestep > sim.model.opt.timestep
    trajectory = gaits.trot() if pattern == 'trot' else gaits.turn(pattern)
    (x0, y0, yaw0, _), (x1, y1, yaw1, _) = run(sim, trajectory), run(fast, trajectory)
    assert math.hypot(x1 - x0, y1 - y0) < 0.1 * max(0.05, math.hypot(x0, y0))
    assert abs(yaw1 - yaw0) < 3
    assert fast.warnings() == {}
    assert abs(fast.last_run.tilt.max() - sim.last_run.tilt.max()) < math.radians(2)
