"""The walk-back on the real simulator: the hand-written gaits move the robot
as snapbot_episode.walk_back assumes, on the model and on every robot that is
not the model (snapbot_sim config/variants.yaml), and played one cycle at a
time from where the robot stands, as the learner plays them, they take it
from near the edge of the view to where it stands ready."""
import math

import pytest

from dlpg_learner.settings import LearnerSettings
from snapbot_description import gaits, load_joint_table
from snapbot_episode.episode import EpisodeRunner
from snapbot_episode.rewards import reward_profile
from snapbot_episode.settings import RewardSettings
from snapbot_episode.walk_back import TURN_MOVE, TURN_STEP, WalkBack
from snapbot_evaluation.sim_io import SimIO
from snapbot_sim.simulator import SnapbotSim
from snapbot_sim.variants import load_variants

TABLE = load_joint_table()
CYCLES = gaits.walk_back(table=TABLE)


def cycle(runner, context):
    """One cycle from where the robot stands, as the learner plays a walk-back
    step (the reward node's runner: a lead-in from where the legs are, no reset)."""
    return runner.run(reward_profile('curriculum_1'), context, *CYCLES[context], 1, skip_reset=True)


def moved(sim, runner, context):
    """(forward m, sideways m, turned rad) of one cycle."""
    x0, y0, a0 = sim.body_pose()
    assert cycle(runner, context).score.outcome == 'valid'
    x1, y1, a1 = sim.body_pose()
    c, s = math.cos(a0), math.sin(a0)
    return c * (x1 - x0) + s * (y1 - y0), -s * (x1 - x0) + c * (y1 - y0), math.remainder(a1 - a0, 2 * math.pi)


@pytest.mark.parametrize('robot', ['model', *load_variants()])
def test_each_walk_back_cycle_moves_the_robot_as_the_walk_back_assumes(robot):
    sim = SnapbotSim(**({} if robot == 'model' else load_variants()[robot]['params']))
    io = SimIO(sim, reset_pose=(0.0, 0.0, 0.3))
    runner = EpisodeRunner(io, TABLE, RewardSettings.from_values().episode_settings())
    try:
        io.reset()
        # Every change of gait the walk-back makes, each from where the last left the legs.
        for context in ('go_straight', 'turn_left', 'turn_right', 'go_straight', 'turn_right', 'turn_left'):
            fwd, side, turned = moved(sim, runner, context)
            if context == 'go_straight':
                assert fwd >= 0.11 and abs(turned) < math.radians(12), (robot, fwd, math.degrees(turned))
            else:
                sign = 1 if context == 'turn_left' else -1
                assert math.radians(39) <= sign * turned <= TURN_STEP, (robot, context, math.degrees(turned))
                assert math.hypot(fwd, side) < TURN_MOVE, (robot, context, fwd, side)
    finally:
        sim.close()


@pytest.mark.parametrize('start', [(0.45, 0.0, 0.0), (-0.3, 0.25, 1.2), (0.2, -0.4, -1.7)])
def test_played_closed_loop_from_near_the_edge_the_robot_walks_back_ready(start):
    reward, learner = RewardSettings.from_values(), LearnerSettings.from_values()
    walk = WalkBack(tuple(reward.view), reward.view_margin, tuple(reward.workspace), learner.walk_back_reach,
                    learner.walk_back_heading)
    sim = SnapbotSim()
    io = SimIO(sim, reset_pose=start)
    runner = EpisodeRunner(io, TABLE, reward.episode_settings())
    try:
        io.reset()
        assert not walk.ready(*sim.body_pose())
        steps = []
        while (context := walk.step(*sim.body_pose())) is not None:
            assert len(steps) < learner.walk_back_max_steps, (start, steps, sim.body_pose())
            run = cycle(runner, context)
            assert run.score.outcome == 'valid', run.score.message
            steps.append(context)
        assert walk.ready(*sim.body_pose()) and sim.tilt() < math.radians(20)
    finally:
        sim.close()
