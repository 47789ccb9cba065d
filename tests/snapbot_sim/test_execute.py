"""SnapbotSim.execute: a Plan played at its timestamps, its tracking errors,
the tracks of the last run, feedback and cancel."""
import inspect
import threading
import time

import numpy as np
import pytest

from snapbot_description import TrajectoryPlayer, load_joint_table, make_plan
from snapbot_description import gaits
from snapbot_sim.settings import SimConfig
from snapbot_sim.simulator import SnapbotSim

TABLE = load_joint_table()


@pytest.fixture(scope='module')
def sim():
    return SnapbotSim()


def plan_of(trajectory, repeats=1):
    t, q = trajectory
    return make_plan(TABLE.names, t, q, repeats, TABLE)


def test_simulator_offers_the_trajectory_executor_protocol(sim):
    for name in ('execute', 'joint_state'):
        want = inspect.signature(getattr(TrajectoryPlayer, name)).parameters
        have = inspect.signature(getattr(sim, name)).parameters
        assert list(have) == [p for p in want if p != 'self']
    q, dq = sim.joint_state()
    assert q.shape == dq.shape == (len(TABLE),)


def test_run_lasts_the_plan_and_tracks_every_command(sim):
    plan = plan_of(gaits.trot(), repeats=3)
    sim.reset()
    progress = []
    result = sim.execute(plan, progress.append, lambda: False)
    assert result.success and not result.canceled and result.message == ''
    assert result.points_executed == len(plan) == 121
    # Held one command interval after the last command.
    assert result.duration == pytest.approx(plan.duration + 0.05, abs=1e-6)
    track = sim.last_run
    assert track.measured.shape == track.commanded.shape == (121, 8)
    np.testing.assert_allclose(track.commanded, plan.positions)
    np.testing.assert_allclose(track.times, np.append(plan.times[1:], plan.duration + 0.05))
    assert track.pose[-1, 0] == pytest.approx(sim.body_pose()[0])
    errors = np.abs(track.commanded - track.measured).max(axis=0)
    np.testing.assert_allclose(result.joint_tracking_errors, errors)
    assert result.max_tracking_error == pytest.approx(errors.max())
    # A gait well inside the servo's speed: tracking within a few ticks' worth.
    assert 0.005 < result.max_tracking_error < 0.3
    # Feedback for the first and the last command at least, in order.
    assert progress[0].progress == pytest.approx(1 / 121) and progress[0].repeat_index == 0
    assert progress[-1].progress == pytest.approx(1.0) and progress[-1].repeat_index == 2
    assert np.all(np.diff([p.progress for p in progress]) > 0)
    assert progress[-1].max_tracking_error == pytest.approx(result.max_tracking_error)


def test_a_jump_beyond_the_servo_speed_shows_as_tracking_error(sim):
    t = np.array([0.0, 0.05, 0.1])
    q = np.zeros((3, 8))
    q[1, 1] = 0.55  # 11 rad/s: allowed by the table, but the leg lags
    plan = make_plan(TABLE.names, t, q, 1, TABLE)
    sim.reset()
    result = sim.execute(plan)
    assert result.joint_tracking_errors[1] > 0.1
    assert result.joint_tracking_errors[1] == pytest.approx(result.max_tracking_error)


def test_cancel_stops_at_once_and_holds_the_pose(sim):
    plan = plan_of(gaits.trot(), repeats=3)
    sim.reset()
    calls = []

    def should_cancel():
        calls.append(1)
        return len(calls) > 30

    result = sim.execute(plan, None, should_cancel)
    assert result.canceled and not result.success
    assert result.points_executed == 30 and 'cancel' in result.message
    assert sim.time == pytest.approx(sim.last_run.times[-1])
    q_stop = sim.joint_state()[0]
    pose_stop = np.array(sim.body_pose())
    sim.step(500)
    np.testing.assert_allclose(sim.joint_state()[0], q_stop, atol=0.05)
    np.testing.assert_allclose(sim.body_pose()[:2], pose_stop[:2], atol=0.01)


def test_a_cancel_between_two_commands_far_apart_stops_within_a_control_period():
    """The next command 30 s away: the cancel is not left waiting for it."""
    from snapbot_sim.simulator import CANCEL_PERIOD
    s = SnapbotSim(real_time_factor=1.0)
    plan = make_plan(TABLE.names, [0.0, 30.0], np.tile(TABLE.home, (2, 1)), 1, TABLE)
    asked = []

    def should_cancel():
        asked.append(s.time)
        return s.time > 0.3
    result = s.execute(plan, None, should_cancel)
    assert result.canceled and not result.success and result.points_executed == 1
    assert 0.3 < s.time <= 0.3 + CANCEL_PERIOD + 1e-6   # in sim time, however far the next command was


def test_pacing_changes_nothing_but_the_wall_clock():
    t, q = gaits.trot(duration=0.5, period=0.5)
    tracks = []
    for factor in (0.0, 1.0, 20.0):
        s = SnapbotSim(real_time_factor=factor)
        s.execute(make_plan(TABLE.names, t, q, 1, TABLE))
        tracks.append(np.c_[s.last_run.measured, s.last_run.pose])
    np.testing.assert_array_equal(tracks[0], tracks[1])
    np.testing.assert_array_equal(tracks[0], tracks[2])


def test_a_bad_real_time_factor_is_refused():
    for bad in (-1.0, float('nan'), float('inf')):
        with pytest.raises(ValueError, match='real_time_factor'):
            SnapbotSim(real_time_factor=bad)
        with pytest.raises(ValueError, match='idle_time_factor'):
            SnapbotSim(idle_time_factor=bad)
    with pytest.raises(ValueError, match='idle_fast_time'):
        SnapbotSim(idle_fast_time=-0.1)
    # The robot's world is real time between goals too.
    with pytest.raises(ValueError, match='idle_time_factor 1'):
        SimConfig.from_values({'servo_bus': '/tmp/bus', 'real_time_factor': 1.0, 'idle_time_factor': 5.0})


def test_idle_runs_at_the_real_time_factor_only_for_a_while_after_a_goal_or_a_reset():
    """What an episode waits for comes right after a goal or a reset; after
    idle_fast_time of sim time nobody waits on the world and it slows down."""
    s = SnapbotSim(real_time_factor=0.0, idle_time_factor=50.0, idle_fast_time=0.2)
    assert s.idle_factor == 0.0
    s.idle(0.1)
    assert s.idle_factor == 0.0
    s.idle(0.1)
    assert s.idle_factor == 50.0
    s.execute(make_plan(TABLE.names, *gaits.trot(duration=0.2, period=0.2), 1, TABLE))
    assert s.idle_factor == 0.0
    s.idle(0.2)
    assert s.idle_factor == 50.0
    s.reset()
    assert s.idle_factor == 0.0


def test_a_reset_cuts_short_the_idle_world_sleeping_at_real_time():
    """Between episodes the world idles at real time in chunks; the reward
    node waits on the fast world right after a reset, not for the chunk."""
    s = SnapbotSim(real_time_factor=0.0, idle_time_factor=1.0, idle_fast_time=0.0)
    s.idle(0.01)  # the pacer's start
    took = []

    def idle():
        t = time.monotonic()
        s.idle(1.0)  # one chunk (no observers), then a 1 s sleep
        took.append(time.monotonic() - t)
    thread = threading.Thread(target=idle)
    thread.start()
    time.sleep(0.1)
    s.reset()
    thread.join(5.0)
    assert took and took[0] < 0.6, f'idle slept {took} s after the reset'


def test_idle_pacing_changes_nothing_but_the_wall_clock():
    states = []
    for fast, slow in ((0.0, 0.0), (20.0, 50.0)):
        s = SnapbotSim(real_time_factor=fast, idle_time_factor=slow, idle_fast_time=0.1)
        s.execute(make_plan(TABLE.names, *gaits.trot(duration=0.2, period=0.2), 1, TABLE))
        s.idle(0.3)
        states.append(np.r_[s.clock, s.data.qpos, s.data.qvel])
    np.testing.assert_array_equal(states[0], states[1])


@pytest.mark.parametrize('timestep', [0.002, 0.004])
def test_how_long_the_robot_stood_before_a_goal_changes_nothing_in_it(timestep):
    """With rest_hold the state a goal starts from does not depend on the idle
    time before it, and neither may its commands' steps: at 4 ms a 20 Hz point
    falls half way between steps, and counted from the sim's clock the float
    error at each start time picked which step (the --fast runs differed)."""
    plan = make_plan(TABLE.names, *gaits.trot(), 2, TABLE)
    tracks = []
    for idle in (0.0, 0.7, 3.3, 41.9):
        s = SnapbotSim(timestep=timestep, real_time_factor=0.0, idle_time_factor=0.0, seed=0)
        s.reset(rest=True)
        if idle:
            s.idle(idle)
        s.execute(plan)
        tracks.append(np.c_[s.last_run.measured, s.last_run.pose])
    for track in tracks[1:]:
        np.testing.assert_array_equal(track, tracks[0])


def test_clock_never_goes_back_and_a_reset_takes_no_time(sim):
    sim.reset()
    c0 = sim.clock
    sim.step(100)
    assert sim.clock == pytest.approx(c0 + 0.2)
    sim.reset(0.1, 0.0, 0.0)
    assert sim.time == 0.0 and sim.clock == pytest.approx(c0 + 0.2)
    sim.idle(0.1)
    assert sim.clock == pytest.approx(c0 + 0.3)


def test_idle_servos_reach_and_hold_their_last_goal(sim):
    """Between goals the world goes on: a goal the servos lag behind is still
    reached after the plan ends, and then held."""
    sim.reset()
    last = TABLE.home.copy()
    last[0] = TABLE.lower[0] * 0.8  # lift a foot faster than the servo follows in one interval
    plan = make_plan(TABLE.names, [0.0, 0.1], [TABLE.home, last], 1, TABLE)
    sim.execute(plan)
    lag = abs(sim.joint_state()[0][0] - last[0])
    assert lag > 0.05
    assert sim.idle(1.0)
    np.testing.assert_allclose(sim.joint_state()[0][0], last[0], atol=0.02)
    held = sim.joint_state()[0]
    sim.idle(1.0)
    np.testing.assert_allclose(sim.joint_state()[0], held, atol=0.01)  # on three feet: it settles a little


def test_idle_does_nothing_while_a_plan_executes(sim):
    sim.reset()
    seen = []

    def feedback(_progress):  # runs while the plan executes
        t = sim.time
        seen.append((sim.idle(0.5), sim.time - t))
    sim.execute(make_plan(TABLE.names, *gaits.trot(), 1, TABLE), feedback)
    assert seen and all(r == (False, 0.0) for r in seen)


def test_goal_in_another_joint_order_runs_in_table_order(sim):
    t, q = gaits.trot()
    names = list(TABLE.names)[::-1]
    plan = make_plan(names, t, q[:, ::-1], 1, TABLE)  # make_plan reorders to the table
    assert plan.joint_names == TABLE.names
    sim.reset()
    assert sim.execute(plan).success
