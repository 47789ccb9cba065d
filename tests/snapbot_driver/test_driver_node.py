"""driver_node in its own process, on the unmodified SDK, against the emulated
servo bus on a pty, driven through its execute_trajectory action over real DDS.

The emulator runs in this process, so the test reads the wire directly:
every goal write and position read with its time. Tests that only send goals
share one driver; those that need the state at start-up or break the driver
(a silent servo, shutdown) get one of their own, so any order works.
"""
import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from sensor_msgs.msg import JointState
from snapbot_interfaces.action import ExecuteTrajectory
from std_srvs.srv import SetBool, Trigger

from harness.driver_rig import IDS, NAMES, START_TICKS, TABLE, XL, driver_rig, sine_trajectory, ticks
from snapbot_description import make_plan
from snapbot_ros.trajectory_server import trajectory_msg

pytestmark = pytest.mark.integration


@pytest.fixture(scope='module')
def shared_rig(ros_context, tmp_path_factory):
    with driver_rig(ros_context, tmp_path_factory.mktemp('driver')) as r:
        yield r


@pytest.fixture
def rig(shared_rig):
    """One driver for the tests that only send goals, brought home and torque on before
    each of them, so that none depends on where another left the servos."""
    torque = shared_rig.client.wait_for_service(SetBool, shared_rig.name('snapbot_driver/set_torque'))
    assert shared_rig.client.call(torque, SetBool.Request(data=True)).success
    home = shared_rig.client.wait_for_service(Trigger, shared_rig.name('snapbot_driver/go_home'))
    resp = shared_rig.client.call(home, Trigger.Request(), timeout=60.0)
    assert resp.success, resp.message
    return shared_rig


@pytest.fixture
def own_rig(ros_context, tmp_path):
    """A fresh driver: for a test that needs the start-up state or breaks the driver."""
    with driver_rig(ros_context, tmp_path) as r:
        yield r


def test_start_up_moves_nothing_and_publishes_the_measured_pose(own_rig):
    rig = own_rig
    goals = rig.emu.goals()
    assert goals, 'torque-on must first set goals'
    assert all(g == START_TICKS for _, g in goals)       # only "stay where you are"
    assert all(abs(rig.emu.state(i).present - START_TICKS[i]) < 1 for i in IDS)
    msg = rig.client.wait_for_message(JointState, rig.name('joint_states'))
    assert list(msg.name) == NAMES
    expected = rig.cal.to_rad(np.array([START_TICKS[i] for i in rig.cal.ids]))
    np.testing.assert_allclose(msg.position, expected, atol=1e-6)


def test_go_home_moves_slowly_to_the_home_pose(own_rig):
    rig = own_rig
    n0 = len(rig.emu.goals())
    client = rig.client.wait_for_service(Trigger, rig.name('snapbot_driver/go_home'))
    resp = rig.client.call(client, Trigger.Request(), timeout=60.0)
    assert resp.success, resp.message
    home = ticks(rig.cal, TABLE.home)[0]
    assert rig.emu.goals()[-1][1] == home
    assert all(abs(rig.emu.state(i).present - home[i]) <= 1 for i in IDS)
    # Every step of the home move is small: 0.3 rad/s at 20 Hz is under 4 XL-320 ticks.
    steps = np.array([[g[i] for i in IDS] for _, g in rig.emu.goals()[n0 - 1:]])
    assert np.abs(np.diff(steps, axis=0)).max() <= 4


def test_goals_reach_the_servos_in_order_and_never_early(rig):
    t, q = sine_trajectory()
    plan = make_plan(NAMES, t, q, 2, TABLE)
    n0 = len(rig.emu.goals())
    status, result = rig.run(t, q, repeats=2)
    assert status == GoalStatus.STATUS_SUCCEEDED and result.success, result.message
    new = rig.emu.goals()[n0:]
    assert [g for _, g in new] == ticks(rig.cal, plan.positions)   # direction and offset applied
    stamps = np.array([w for w, _ in new])
    assert np.all(np.diff(stamps) > 0)
    # Commands are slept to, not sent as fast as the bus goes: the run spans the
    # plan (less one period, for when this process noted the first write late).
    assert stamps[-1] - stamps[0] >= plan.times[-1] - plan.times[0] - 0.05
    assert result.points_executed == len(plan)


def test_reported_tracking_error_matches_the_emulated_lag(rig):
    t = np.arange(0, 21) / 20.0
    q = np.zeros((len(t), 8))
    q[:, 0] = np.maximum(0.0, 0.75 - 3.0 * np.abs(t - 0.25))   # up and down at 3 rad/s
    n_goals, n_reads = len(rig.emu.goals()), len(rig.emu.reads())
    status, result = rig.run(t, q)
    assert result.success, result.message
    goals, reads = rig.emu.goals()[n_goals:], rig.emu.reads()[n_reads:]
    # Ground truth from the wire: the driver reads right after each command,
    # which shows where the previous goal got the servos, and once more one
    # period after the last command.
    def error(goal, read):
        return [abs(goal[i] - read[i]) * XL.rad_per_tick for i in rig.cal.ids]
    truth = np.zeros(8)
    for k in range(1, len(goals)):
        first_read = next(r for when, r in reads if when > goals[k][0])
        truth = np.maximum(truth, error(goals[k - 1][1], first_read))
    final_read = [r for when, r in reads if when > goals[-1][0]][1]  # [0] is the immediate one
    truth = np.maximum(truth, error(goals[-1][1], final_read))
    errors = np.array(result.joint_tracking_errors)
    np.testing.assert_allclose(errors, truth, atol=XL.rad_per_tick + 1e-9)
    assert list(result.joint_names) == NAMES
    assert result.max_tracking_error == pytest.approx(errors.max())
    assert errors[0] > 0.05            # 3 rad/s asked of a 2 rad/s servo lags
    assert np.all(errors[1:] <= XL.rad_per_tick)   # the still joints do not


BAD_GOALS = {
    'nan': lambda t, q: (t, np.where(np.arange(8) == 2, np.nan, q), NAMES, 1),
    'unknown joint': lambda t, q: (t, q, NAMES[:-1] + ['tail'], 1),
    'outside joint limits': lambda t, q: (t, q + np.eye(8)[1] * 0.9, NAMES, 1),
    'outside calibrated range': lambda t, q: (t, q + np.eye(8)[7] * 0.6, NAMES, 1),
    'too fast': lambda t, q: (t, q + np.outer(np.arange(len(t)) % 2, np.eye(8)[0]) * 0.7, NAMES, 1),
    'times not increasing': lambda t, q: (t[::-1], q, NAMES, 1),
    'zero repeats': lambda t, q: (t, q, NAMES, 0),
}


@pytest.mark.parametrize('case', list(BAD_GOALS))
def test_bad_goal_is_refused_with_no_write_to_the_bus(rig, case):
    t, q = np.array([0.0, 0.05, 0.10, 0.15]), np.zeros((4, 8))
    times, positions, names, repeats = BAD_GOALS[case](t, q)
    since = rig.emu.instructions[-1][0]
    status, result = rig.run(times, positions, repeats, names)
    assert status == GoalStatus.STATUS_ABORTED and not result.success
    assert result.message.startswith('refused'), result.message
    rig.wait_polls()
    assert rig.writes_since(since) == []


def test_torque_service_switches_all_servos_and_torque_on_does_not_move(rig):
    client = rig.client.wait_for_service(SetBool, rig.name('snapbot_driver/set_torque'))
    assert rig.client.call(client, SetBool.Request(data=False)).success
    assert not any(rig.emu.state(i).torque for i in IDS)
    since = rig.emu.instructions[-1][0]
    _, result = rig.run([0.0, 0.05], np.zeros((2, 8)))
    assert not result.success and 'torque is off' in result.message
    assert rig.writes_since(since) == []
    present = {i: round(rig.emu.state(i).present) for i in IDS}
    assert rig.client.call(client, SetBool.Request(data=True)).success
    assert rig.emu.goals()[-1][1] == present
    assert all(rig.emu.state(i).torque for i in IDS)


def test_cancel_stops_motion_and_holds(rig):
    t = np.arange(0, 81) / 20.0               # 4 s, slow: 0.3 rad over 2 s and back
    q = np.zeros((len(t), 8))
    q[:, 1] = 0.3 * np.sin(np.pi * t / 4.0)
    fb = []
    handle = rig.client.send_goal(rig.action, ExecuteTrajectory.Goal(
        trajectory=trajectory_msg(NAMES, t, q), repeats=1), feedback=fb)
    assert handle.accepted
    rig.client.spin_until(lambda: fb and fb[-1].progress > 0.2, 20.0, 'feedback past 20 %')
    rig.client.wait_future(handle.cancel_goal_async(), 10.0, 'cancel response')
    status, result = rig.client.get_result(handle, 20.0)
    assert status == GoalStatus.STATUS_CANCELED and not result.success
    assert 0 < result.points_executed < len(t)
    rig.wait_polls(3)                                          # the hold is on the wire
    n_after = len(rig.emu.goals())
    last_goal = rig.emu.goals()[-1][1]
    rig.client.spin_until(lambda: all(abs(rig.emu.state(i).present - last_goal[i]) <= 1 for i in IDS),
                          10.0, 'the servos at the hold')
    rig.wait_polls()
    assert len(rig.emu.goals()) == n_after                     # nothing commanded after the hold
    assert all(abs(rig.emu.state(i).present - last_goal[i]) <= 1 for i in IDS)   # standing still
    assert last_goal[2] > 512 + 5                              # held mid-way, not sent home


def test_silent_servo_mid_trajectory_fails_with_its_id_and_the_others_hold(own_rig):
    rig = own_rig
    t, q = sine_trajectory(duration=2.0, amp=0.3)
    fb = []
    handle = rig.client.send_goal(rig.action, ExecuteTrajectory.Goal(
        trajectory=trajectory_msg(NAMES, t, q), repeats=1), feedback=fb)
    assert handle.accepted
    rig.client.spin_until(lambda: fb and fb[-1].progress > 0.25, 20.0, 'feedback past 25 %')
    rig.emu.set_silent(4)
    status, result = rig.client.get_result(handle, 20.0)
    assert status == GoalStatus.STATUS_ABORTED and not result.success
    assert 'servo 4' in result.message and 'no reply' in result.message, result.message
    assert result.points_executed < len(t)
    rig.wait_polls(3)                                          # the hold is on the wire
    n_after = len(rig.emu.goals())
    hold = rig.emu.goals()[-1][1]
    rig.client.spin_until(lambda: all(abs(rig.emu.state(i).present - hold[i]) <= 1 for i in IDS if i != 4),
                          10.0, 'the servos at the hold')
    rig.wait_polls()
    assert len(rig.emu.goals()) == n_after
    for i in IDS:
        if i != 4:
            s = rig.emu.state(i)
            assert s.torque and s.goal == hold[i] and abs(s.present - hold[i]) <= 1


def test_shutdown_turns_torque_off(own_rig):
    rig = own_rig
    code = rig.node.stop()          # SIGINT, as ros2 run / the launcher would
    assert code == 0, rig.node.output()
    assert not any(rig.emu.state(i).torque for i in IDS)



def test_diagnostics_show_each_servos_temperature_and_voltage_and_a_hot_one_is_an_error(own_rig):
    """What `ros2 topic echo /diagnostics` shows on the robot (the rig's driver is namespaced)."""
    from diagnostic_msgs.msg import DiagnosticArray
    rig = own_rig
    first = rig.client.wait_for_message(DiagnosticArray, rig.name('diagnostics'), timeout=30.0,
                                        predicate=lambda m: len(m.status) == 8)
    names = [s.name for s in first.status]
    assert names == [f'snapbot_driver: servo {i} ({n})' for i, n in zip(rig.cal.ids, NAMES)]
    for s in first.status:
        values = {kv.key: kv.value for kv in s.values}
        assert s.level == bytes([0]) and set(values) == {'temperature_c', 'voltage_v', 'load'}
        assert float(values['voltage_v']) == pytest.approx(rig.emu.state(1).voltage, abs=0.11)
    rig.emu.set_temperature(rig.cal.ids[2], 63.0)
    hot = rig.client.wait_for_message(DiagnosticArray, rig.name('diagnostics'), timeout=30.0,
                                      predicate=lambda m: len(m.status) == 8 and m.status[2].level == bytes([2]))
    assert hot.status[2].message.startswith('hot: 6') and all(s.level == bytes([0]) for s in hot.status[3:])
