"""The walk-back's geometry (ROS-free): when the robot stands ready for an
episode, which gait cycle takes it there, and that, stepped with what the
hand-written gaits are assumed to do, it gets there from anywhere in view."""
import math
from dataclasses import replace

import numpy as np
import pytest

from dlpg_learner.settings import LearnerSettings
from snapbot_episode.walk_back import TURN_STEP, OwnGaits, WalkBack

VIEW = (-0.74, 0.74, -0.55, 0.55)        # the sim camera's floor at marker height
WORKSPACE = (-0.4, 0.4, -0.3, 0.3)
WALK = WalkBack(VIEW, 0.08, WORKSPACE, reach=0.5, heading_tolerance=math.radians(25))
MAX_STEPS = LearnerSettings.from_values().walk_back_max_steps


def test_ready_means_in_the_workspace_with_room_ahead():
    assert WALK.ready(0.0, 0.0, 0.0) and WALK.ready(0.0, 0.0, math.pi)      # along the long side
    assert not WALK.ready(0.0, 0.0, math.pi / 2)                             # 0.5 m ahead is past y 0.47
    assert not WALK.ready(0.3, 0.0, 0.0)                                     # facing the near edge
    assert WALK.ready(0.3, 0.0, math.pi)                                     # the same place, facing in
    assert not WALK.ready(0.5, 0.0, math.pi)                                 # outside the workspace


def test_a_turn_needs_room_around_the_robot_or_ahead_of_it():
    assert not WALK.ready(0.3, 0.0, 0.0) and WALK.ready(0.3, 0.0, 0.0, 'turn_left')   # facing the edge
    assert WALK.ready(0.0, 0.0, math.pi / 2, 'turn_right')
    assert WALK.ready(0.0, 0.25, math.pi, 'turn_left')          # near the edge, room ahead
    assert not WALK.ready(0.0, 0.25, math.pi / 2, 'turn_left')  # and facing it: neither
    assert not WALK.ready(0.5, 0.0, math.pi, 'turn_left')       # outside the workspace
    # Not ready for a turn: turned in place to room ahead, as for any context.
    assert WALK.step(0.0, 0.25, math.radians(80), 'turn_left') == WALK.step(0.0, 0.25, math.radians(80)) == 'turn_right'
    assert WALK.step(0.3, 0.0, 0.0, 'turn_left') is None and WALK.step(0.3, 0.0, 0.0) == 'turn_right'


def test_in_the_workspace_it_turns_the_short_way_to_room_ahead():
    assert WALK.step(0.0, 0.0, 0.0) is None
    assert WALK.step(0.0, 0.0, math.radians(80)) == 'turn_right'   # 0 deg is nearer than 180
    assert WALK.step(0.0, 0.0, math.radians(100)) == 'turn_left'
    assert WALK.step(0.3, 0.0, math.radians(-20)) == 'turn_right'  # to face back in, through -90
    # A window of ready headings narrower than a turn is not turned to (it would be stepped across).
    assert not WALK.ready(0.27, -0.09, math.radians(-30)) and WALK.ready(0.27, -0.09, math.radians(-45))
    assert WALK.step(0.27, -0.09, math.radians(-30)) == 'turn_left'


def test_outside_it_turns_towards_the_middle_then_walks():
    assert WALK.step(0.6, 0.0, 0.0) in ('turn_left', 'turn_right')
    assert WALK.step(0.6, 0.0, math.pi) == 'go_straight'
    assert WALK.step(0.0, -0.45, math.radians(80)) == 'go_straight'
    assert WALK.step(0.0, -0.45, math.radians(140)) == 'turn_right'


def kinematic(x, y, yaw, context, rng, turns=(39, 62), walk=(0.11, 0.18)):
    """What the walk-back assumes of one cycle (tests/snapbot_evaluation/
    test_walk_back_sim.py checks it on every robot variant): a turn 39-62 deg,
    moving 4 cm at most; a trot 11-18 cm forward, turning 12 deg at most."""
    if context == 'go_straight':
        d, yaw = rng.uniform(*walk), yaw + math.radians(rng.uniform(-12, 12))
        return x + d * math.cos(yaw), y + d * math.sin(yaw), yaw
    turn = math.radians(rng.uniform(*turns)) * (1 if context == 'turn_left' else -1)
    return x + rng.uniform(-0.04, 0.04), y + rng.uniform(-0.04, 0.04), yaw + turn


@pytest.mark.parametrize('turns, walk', [((39, 62), (0.11, 0.18)),    # the hand-written gaits
                                         ((40, 70), (0.10, 0.20))])   # a run's own ones
def test_from_anywhere_in_view_it_stands_ready_within_the_learners_step_limit(turns, walk):
    rng = np.random.default_rng(0)
    walker = replace(WALK, turn_step=math.radians(turns[1]))
    worst = 0
    for _ in range(400):
        pose = (rng.uniform(-0.62, 0.62), rng.uniform(-0.45, 0.45), rng.uniform(-math.pi, math.pi))
        for steps in range(MAX_STEPS + 1):
            context = walker.step(*pose)
            if context is None:
                break
            pose = kinematic(*pose, context, rng, turns, walk)
            # Never walks itself out of view on the way.
            assert VIEW[0] < pose[0] < VIEW[1] and VIEW[2] < pose[1] < VIEW[3]
        assert context is None, f'not ready after {MAX_STEPS} cycles, at {pose}'
        worst = max(worst, steps)
    assert worst <= MAX_STEPS


def test_a_walk_back_that_cannot_be_met_is_refused():
    with pytest.raises(ValueError, match='workspace'):
        WalkBack(VIEW, 0.08, (0.4, -0.4, -0.3, 0.3), 0.5, 0.4)
    with pytest.raises(ValueError, match='heading_tolerance'):
        WalkBack(VIEW, 0.08, WORKSPACE, 0.5, 0.0)


def test_own_gaits_walk_back_once_their_last_episodes_from_the_policy_all_pass():
    from snapbot_episode.rewards import load_criteria
    own = OwnGaits(load_criteria(), last=3, repeats=3)
    for _ in range(2):
        own.add('go_straight', 'policy', 'valid', 0.40, 0.05)
    own.add('go_straight', 'prior', 'valid', 0.40, 0.05)          # p0's random paths say nothing of the policy
    assert not own.passing('go_straight')
    own.add('go_straight', 'policy', 'valid', 0.40, 0.05)
    assert own.passing('go_straight')
    own.add('go_straight', 'policy', 'valid', 0.40, math.radians(30))   # veered past 15 deg: short again
    assert not own.passing('go_straight')
    for h in (2.6, 3.0, 2.8):
        own.add('turn_left', 'policy', 'valid', 0.0, h, moved=0.02)
    assert own.passing('turn_left') and not own.passing('turn_right')
    # A turn that walks as it turns (or of unknown motion) does not walk back:
    # it turns where the robot stands, often at the view's edge.
    for moved in (0.10, math.nan):
        own.add('turn_right', 'policy', 'valid', 0.0, -2.4, moved=moved)
        own.add('turn_right', 'policy', 'valid', 0.0, -2.4, moved=0.02)
        own.add('turn_right', 'policy', 'valid', 0.0, -2.4, moved=0.02)
        assert not own.passing('turn_right')
    own.add('turn_right', 'policy', 'valid', 0.0, -2.4, moved=0.02)
    assert own.passing('turn_right')
    assert own.turn_step(['turn_left']) == pytest.approx(1.2 * 3.0 / 3)   # the widest cycle, 20 % to spare
    assert own.turn_step([]) == TURN_STEP
    own.add('turn_left', 'policy', 'fall', 0.0, 2.5)
    assert not own.passing('turn_left')
    assert not OwnGaits(load_criteria(), last=0, repeats=3).passing('turn_left')   # 0: hand-written only
