"""The one planner of moves to a pose (snapbot_description.motion), which the
reward node's lead-in, the driver's approach and its go-home all use."""
import math

import numpy as np
import pytest

from snapbot_description import load_joint_table
from snapbot_description.motion import smooth_move

TABLE = load_joint_table()


def test_a_move_starts_and_ends_at_rest_and_lands_exactly_on_the_target():
    a, b = TABLE.home, TABLE.clip(TABLE.home + 0.6)
    t, q = smooth_move(a, b, 1.0, 20.0)
    assert (q[-1] == b).all()
    assert np.allclose(np.diff(t), 0.05) and t[0] == pytest.approx(0.05)
    v = np.diff(np.vstack([a, q]), axis=0) / 0.05
    assert np.abs(v[0]).max() < 0.1 * np.abs(v).max()       # eased in
    assert np.abs(v[-1]).max() < 0.1 * np.abs(v).max()      # and out


@pytest.mark.parametrize('speed', [0.3, np.linspace(0.2, 1.0, 8)])
def test_no_joint_is_faster_than_its_peak_speed(speed):
    a = TABLE.home
    b = TABLE.clip(a + np.linspace(-0.8, 0.8, 8))
    t, q = smooth_move(a, b, speed, 50.0)
    v = np.abs(np.diff(np.vstack([a, q]), axis=0)) / 0.02
    assert (v <= np.broadcast_to(speed, (8,)) + 1e-9).all()
    # ... and not much slower: the duration is the least the speed allows, rounded up to a period.
    need = np.max(np.abs(b - a) * math.pi / 2 / speed)
    assert need <= t[-1] < need + 0.02 + 1e-9


def test_a_short_move_lasts_its_minimum_and_at_least_two_periods():
    t, _ = smooth_move(TABLE.home, TABLE.home, 1.0, 20.0, min_duration=0.5)
    assert t[-1] == pytest.approx(0.5) and len(t) == 10
    t, q = smooth_move(TABLE.home, TABLE.home, 1.0, 20.0)
    assert len(t) == 2 and (q == TABLE.home).all()


@pytest.mark.parametrize('kw, reason', [
    ({'peak_speed': 0.0}, 'positive'), ({'rate': -1.0}, 'positive'),
    ({'target': np.full(8, np.nan)}, 'finite'), ({'target': np.zeros(7)}, 'one pose'),
])
def test_bad_arguments_are_refused_with_the_reason(kw, reason):
    args = {'current': TABLE.home, 'target': TABLE.home, 'peak_speed': 1.0, 'rate': 20.0, **kw}
    with pytest.raises(ValueError, match=reason):
        smooth_move(**args)
