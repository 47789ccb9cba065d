"""Snapbot's reward profiles (Table I) and the episode measurements they read."""
import math

import numpy as np
import pytest

from snapbot_episode.rewards import (
    EpisodeMeasurement,
    load_reward_profiles,
    measure,
    reward_profile,
)

PROFILES = load_reward_profiles()


def test_the_three_profiles_of_table_one():
    assert set(PROFILES) == {'scratch', 'curriculum_1', 'curriculum_2'}
    c1 = PROFILES['curriculum_1']
    assert c1.alpha == {'turn_left': 1.0, 'go_straight': 10.0, 'turn_right': 1.0}
    assert c1.beta == {'turn_left': 2.0, 'go_straight': -1.0, 'turn_right': -2.0}


@pytest.mark.parametrize('name', ['scratch', 'curriculum_1', 'curriculum_2'])
def test_turn_right_pays_for_clockwise_turns_in_every_profile(name):
    # Table I's curriculum_2 beta_R = +10 would pay turn_right for turning left.
    p = PROFILES[name]
    cw = EpisodeMeasurement(0.0, 0.0, math.radians(-30), 0.0)
    assert p('turn_right', cw).r_rot > 0
    assert p('turn_left', cw).r_rot < 0
    assert p.beta['turn_right'] == -p.beta['turn_left']


def test_terms_in_the_papers_units_and_their_sum():
    p = PROFILES['curriculum_2']
    ticks_per_rad = 1024 / math.radians(300)
    m = EpisodeMeasurement(d_fwd=0.12, d_total=0.2, heading_change=math.radians(-15),
                           tracking_error=110 / ticks_per_rad)
    r = p('go_straight', m)
    assert r.r_fwd == pytest.approx(2.0 * 120.0)        # mm
    assert r.r_rot == pytest.approx(-1.0 * 15.0)        # |deg| for go straight
    assert r.r_mov == pytest.approx(0.01 * 200.0)
    assert r.r_track == pytest.approx(-10.0 * 10.0)     # 10 ticks over the threshold
    assert r.total == pytest.approx(r.r_fwd + r.r_rot + r.r_mov + r.r_track)


def test_tracking_below_threshold_costs_nothing():
    p = PROFILES['scratch']
    assert p('turn_left', EpisodeMeasurement(0, 0, 0, math.radians(25))).r_track == 0.0


def test_unknown_context_and_profile_are_refused():
    with pytest.raises(ValueError, match='moonwalk'):
        PROFILES['scratch']('moonwalk', EpisodeMeasurement(0, 0, 0, 0))
    with pytest.raises(ValueError, match='unknown reward profile'):
        reward_profile('curriculum_3')


def test_measure_forward_along_the_start_heading_not_the_world_x():
    yaw0 = math.radians(90)    # facing world +y
    track = np.array([[1.0, 1.0, yaw0], [1.0, 1.05, yaw0], [1.02, 1.10, yaw0]])
    m = measure(track, 0.01)
    assert m.d_fwd == pytest.approx(0.10)
    assert m.d_total == pytest.approx(0.05 + math.hypot(0.02, 0.05))
    assert m.heading_change == pytest.approx(0.0)


def test_measure_unwraps_a_turn_through_plus_minus_pi():
    yaws = np.linspace(math.radians(150), math.radians(150 + 100), 30)
    yaws = np.angle(np.exp(1j * yaws))        # as a localizer reports them, in (-pi, pi]
    track = np.column_stack([np.zeros(30), np.zeros(30), yaws])
    assert measure(track, 0.0).heading_change == pytest.approx(math.radians(100))


@pytest.mark.parametrize('track', [np.zeros((1, 3)), np.zeros((5, 2)),
                                   np.array([[0, 0, 0], [np.nan, 0, 0]])])
def test_measure_refuses_bad_tracks(track):
    with pytest.raises(ValueError):
        measure(track, 0.0)
