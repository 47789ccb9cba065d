"""The trajectory contract (snapbot_description.trajectory): one malformed goal
per rule, each refused with a reason that names what is wrong."""
import math

import numpy as np
import pytest

from snapbot_description import (
    MAX_REPEATS,
    TrajectoryError,
    load_joint_table,
    make_plan,
)

TABLE = load_joint_table()
NAMES = list(TABLE.names)
T = [0.0, 0.05, 0.10, 0.15]


def good_positions(n=len(T)):
    q = np.zeros((n, len(NAMES)))
    q[:, 0] = np.linspace(0.0, 0.2, n)
    return q


def test_joint_table_has_eight_joints_in_leg_order():
    assert NAMES == ['fl_hip', 'fl_knee', 'fr_hip', 'fr_knee', 'rl_hip', 'rl_knee', 'rr_hip', 'rr_knee']
    assert np.all(TABLE.lower < 0) and np.all(TABLE.upper > 0)
    assert TABLE.within_limits(TABLE.home).all()


def test_good_trajectory_plans_in_table_order_whatever_the_sender_order():
    order = NAMES[::-1]
    q = good_positions()
    plan = make_plan(order, T, q[:, ::-1], 1, TABLE)
    np.testing.assert_allclose(plan.positions, q)
    np.testing.assert_allclose(plan.times, T)


def test_repeats_play_a_zero_time_first_point_once():
    plan = make_plan(NAMES, T, good_positions(), 3, TABLE)
    # 4 points in the first cycle, 3 in each later one (t = 0 falls on t_last).
    assert len(plan) == 4 + 3 + 3
    np.testing.assert_allclose(np.diff(plan.times), 0.05)
    assert list(plan.repeat_index) == [0, 0, 0, 0, 1, 1, 1, 2, 2, 2]
    assert plan.duration == pytest.approx(0.45)


def test_repeats_with_a_late_first_point_keep_every_point():
    t = [0.05, 0.10, 0.15]
    plan = make_plan(NAMES, t, good_positions(3), 2, TABLE)
    np.testing.assert_allclose(plan.times, [0.05, 0.10, 0.15, 0.20, 0.25, 0.30])


def bad(**kw):
    args = dict(joint_names=NAMES, times=T, positions=good_positions(), repeats=1, table=TABLE)
    args.update(kw)
    with pytest.raises(TrajectoryError) as e:
        make_plan(**args)
    return str(e.value)


def test_refuses_no_joint_names():
    assert 'no joint names' in bad(joint_names=[])


def test_refuses_duplicate_joint_names():
    assert 'duplicate' in bad(joint_names=NAMES[:-1] + ['fl_hip'])


def test_refuses_unknown_joint_by_name():
    assert "'elbow'" in bad(joint_names=NAMES[:-1] + ['elbow'])


def test_refuses_missing_joint_by_name():
    msg = bad(joint_names=NAMES[:-1], positions=good_positions()[:, :-1])
    assert 'missing' in msg and 'rr_knee' in msg


def test_refuses_no_points():
    assert 'no points' in bad(times=[], positions=[])


def test_refuses_joint_names_that_do_not_match_the_points():
    q = [list(p) for p in good_positions()]
    q[2] = q[2][:5]
    assert 'point 2 has 5 positions for 8 joint names' in bad(positions=q)


def test_refuses_times_that_do_not_match_the_points():
    assert '3 times for 4 points' in bad(times=T[:3])


@pytest.mark.parametrize('value', [math.nan, math.inf, -math.inf])
def test_refuses_non_finite_positions(value):
    q = good_positions()
    q[1, 3] = value
    msg = bad(positions=q)
    assert 'point 1' in msg and NAMES[3] in msg


def test_refuses_non_finite_time():
    assert 'non-finite' in bad(times=[0.0, math.nan, 0.1, 0.15])


def test_refuses_negative_time():
    assert 'negative' in bad(times=[-0.05, 0.0, 0.05, 0.1])


@pytest.mark.parametrize('times', [[0.0, 0.05, 0.05, 0.1], [0.0, 0.1, 0.05, 0.15]])
def test_refuses_non_increasing_time(times):
    assert 'increase strictly' in bad(times=times)


def test_refuses_position_outside_joint_limits_with_the_numbers():
    q = good_positions()
    q[3, 1] = TABLE.upper[1] + 0.01
    msg = bad(positions=q)
    assert 'fl_knee' in msg and 'outside the limits' in msg and f'{TABLE.upper[1]:.4f}' in msg


def test_refuses_speed_beyond_the_servo():
    q = good_positions()
    q[1, 0] = 0.7   # 0.7 rad in 50 ms = 14 rad/s > 11.94
    assert 'rad/s exceeds' in bad(positions=q)


def test_refuses_a_wrap_around_jump_between_repeats():
    q = good_positions()
    q[:, 2] = [0.0, 0.0, 0.3, 0.6]   # the wrap back to 0.0 is 0.6 rad in 50 ms
    make_plan(NAMES, T, q, 1, TABLE)  # one cycle is fine
    assert 'exceeds' in bad(positions=q, repeats=2)


@pytest.mark.parametrize('repeats', [0, -1, MAX_REPEATS + 1, 1.5, True])
def test_refuses_bad_repeat_counts(repeats):
    assert 'repeats' in bad(repeats=repeats)


def test_refuses_a_goal_longer_than_the_contract_allows_repeats_included():
    longest = TABLE.max_trajectory_duration
    assert 0 < longest < 1e5   # the joint table bounds it
    far = [0.0, 1e5]
    assert f'longer than the {longest:g} s a goal may last' in bad(times=far, positions=good_positions(2))
    # Each cycle short enough, the repeats together too long.
    cycle = [0.0, longest / 2 + 1.0]
    make_plan(NAMES, cycle, good_positions(2), 1, TABLE)
    assert '(2 x ' in bad(times=cycle, positions=good_positions(2), repeats=2)
