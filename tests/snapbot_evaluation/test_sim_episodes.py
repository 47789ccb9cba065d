"""The reward node's EpisodeRunner on the real simulator (in-process SimIO):
a walk is valid, a robot on its back is a fall, a robot that walks out of
the camera's view is truncated; and the evaluator checks a policy with it."""
import math
from dataclasses import replace

import mujoco
import numpy as np
import pytest

from dlpg.trainer import Trainer, load_config
from snapbot_description import load_joint_table
from snapbot_episode.episode import EpisodeRunner
from snapbot_episode.rewards import load_mirror_contexts, meets, reward_profile
from snapbot_episode.settings import RewardSettings
from snapbot_evaluation.evaluate import evaluate, load_evaluation, summary
from snapbot_evaluation.sim_io import SimIO
from snapbot_description import gaits
from snapbot_sim.simulator import SnapbotSim

TABLE = load_joint_table()
PROFILE = reward_profile('curriculum_1')
SETTINGS = RewardSettings.from_values().episode_settings()


def run(sim, gait=gaits.trot, **io):
    t, q = gait(table=TABLE)
    try:
        return EpisodeRunner(SimIO(sim, **io), TABLE, SETTINGS).run(PROFILE, 'go_straight', t, q, 3).score
    finally:
        sim.close()


def test_the_hand_written_trot_is_a_valid_upright_walk():
    s = run(SnapbotSim())
    assert s.outcome == 'valid' and not s.truncated, s.message
    assert s.measurement.d_fwd > 0.15 and s.max_tilt < math.radians(30)


def test_a_robot_thrown_on_its_back_is_a_fall_and_the_camera_sees_nothing_after():
    sim = SnapbotSim()
    flipped = []

    def throw(s):  # mid-episode, turn the torso over and let physics take it from there
        if s.time > 2.5 and not flipped:
            q = s._root_q
            s.data.qpos[q + 2] += 0.15
            s.data.qpos[q + 3:q + 7] = [0.0, 1.0, 0.0, 0.0]
            mujoco.mj_forward(s.model, s.data)
            flipped.append(s.time)
    sim.add_observer(0.05, throw)
    io = SimIO(sim)
    t, q = gaits.trot(table=TABLE)
    s = EpisodeRunner(io, TABLE, SETTINGS).run(PROFILE, 'go_straight', t, q, 3).score
    assert flipped and s.outcome == 'fall' and s.valid
    assert s.reward.total == PROFILE.fall_reward
    assert 'tilted' in s.message and s.max_tilt > math.radians(150)
    io.sleep(2.5)   # the guard stopped the goal at once: lying there, the robot shows no discs
    poses = io.poses.array()
    assert poses[-1, 0] < io.now() - 2.0   # no pose once the discs face the floor


def test_the_tilt_guard_stops_a_trajectory_that_would_throw_the_robot_over():
    """gaits.flip (seed 2) played to the end lands the robot on its back; with
    the guard (reward_node.yaml's guard_tilt) it is stopped where it tips past
    it, the servos hold, and the robot stays on its feet: a fall, caught."""
    t, q = gaits.flip(seed=2, table=TABLE)
    outcomes = {}
    for guard in (math.pi, SETTINGS.limits.guard_tilt):
        settings = replace(SETTINGS, limits=replace(SETTINGS.limits, guard_tilt=guard))
        sim = SnapbotSim()
        io = SimIO(sim)
        try:
            r = EpisodeRunner(io, TABLE, settings).run(PROFILE, 'go_straight', t, q, 3)
            io.sleep(2.0)
            outcomes[guard] = r, sim.tilt()
        finally:
            sim.close()
    (free, free_tilt), (held, held_tilt) = outcomes.values()
    assert free.score.outcome == 'fall' and free_tilt > math.radians(150)     # on its back
    assert held.score.outcome == 'fall' and held.score.valid and held.score.message.startswith('caught')
    assert held.executed.caught_tilt > SETTINGS.limits.guard_tilt
    assert held.executed.points < free.executed.points
    assert held_tilt < SETTINGS.limits.fall_tilt                                # still on its feet


def test_walking_out_of_the_view_is_truncated_not_lost():
    s = run(SnapbotSim(), reset_pose=(0.55, 0.0, 0.0))
    assert s.outcome == 'valid' and s.truncated, s.message
    assert s.end[0] > SETTINGS.limits.view[1] - SETTINGS.limits.view_margin
    assert s.measurement.d_fwd > 0.05


def test_a_run_with_a_tight_fall_limit_calls_the_walk_a_fall():
    tight = replace(SETTINGS, limits=replace(SETTINGS.limits, fall_tilt=math.radians(1.0)))
    t, q = gaits.trot(table=TABLE)
    sim = SnapbotSim()
    s = EpisodeRunner(SimIO(sim), TABLE, tight).run(PROFILE, 'go_straight', t, q, 3).score
    sim.close()
    assert s.outcome == 'fall'


@pytest.mark.parametrize('context, d_fwd, heading, ok', [
    ('go_straight', 0.31, math.radians(10), True), ('go_straight', 0.29, 0.0, False),
    ('go_straight', 0.5, math.radians(-20), False), ('turn_left', 0.0, math.radians(95), True),
    ('turn_left', 0.0, math.radians(-95), False), ('turn_right', 0.1, math.radians(-91), True),
    ('turn_right', 0.1, math.radians(80), False)])
def test_the_gait_criteria(context, d_fwd, heading, ok):
    assert meets(context, load_evaluation()['criteria'], d_fwd, heading) is ok


def test_the_evaluator_plays_each_context_in_perturbed_sims():
    trainer = Trainer.from_joint_table(load_config(), TABLE, mirror_contexts=load_mirror_contexts())
    cfg = load_evaluation()
    trials = evaluate(trainer, ['turn_left', 'go_straight', 'turn_right'], TABLE, PROFILE, SETTINGS,
                      repeats=3, rate=20.0, cfg=cfg, trials=2)
    assert [t.context for t in trials] == ['turn_left'] * 2 + ['go_straight'] * 2 + ['turn_right'] * 2
    assert trials[0].friction_scale == 1.0 and trials[1].friction_scale != 1.0
    lo, hi = cfg['friction_scale']
    assert all(lo <= t.friction_scale <= hi for t in trials)
    s = summary(trials)
    assert set(s) == {'turn_left', 'go_straight', 'turn_right'}
    # an untrained policy (the home pose, nearly) walks nowhere: no context passes
    assert not any(v['pass'] for v in s.values())
    assert all(np.isfinite(t.d_fwd) for t in trials)


def test_a_gait_asked_for_a_robot_out_of_view_moves_nothing_and_says_what_to_do():
    """Deploy: the gait starts from where the robot stands; there, outside the
    camera's view, nothing is played and the message names cause and fix."""
    from snapbot_episode.episode import EpisodeFailed, explain
    sim = SnapbotSim()
    io = SimIO(sim, reset_pose=(1.2, 0.0, 0.0))   # past the image's edge (about 0.83 m)
    io.reset()
    played = []
    io.execute = lambda *a, **k: played.append(a)
    t, q = gaits.trot(table=TABLE)
    try:
        with pytest.raises(EpisodeFailed) as failed:
            EpisodeRunner(io, TABLE, SETTINGS).run(PROFILE, 'go_straight', t, q, 3, skip_reset=True)
    finally:
        sim.close()
    assert not played
    message = explain(str(failed.value))
    assert message.startswith(f'no pose of the robot in the last {SETTINGS.pose_timeout:.1f} s: nothing was played')
    assert 'What to do: the camera does not see the robot' in message and 'put it back in view' in message


def test_the_per_update_evaluation_plays_on_the_variant_trained_on(tmp_path, monkeypatch):
    """evaluate_every_update on a run trained with --variant plays on that robot
    (its sim parameters reach every trial) and says so in evaluations.jsonl."""
    from types import SimpleNamespace

    import snapbot_evaluation.evaluate as ev
    from dlpg_learner.run import Stage
    from snapbot_episode.rewards import load_contexts, load_reward_profiles
    from snapbot_sim.variants import variant
    played = []
    real = ev.perturbed_sim
    monkeypatch.setattr(ev, 'perturbed_sim', lambda k, cfg, seed, robot=None: played.append(robot) or real(
        k, cfg, seed, robot))
    trainer = Trainer.from_joint_table(load_config(), TABLE, mirror_contexts=load_mirror_contexts())
    run = SimpleNamespace(trainer=trainer, contexts=load_contexts(), table=TABLE, stages=[Stage('curriculum_2', 10)],
                          repeats=1, rate=20.0, dir=tmp_path, episodes_done=0)
    line = ev.evaluate_run(run, load_reward_profiles(), SETTINGS, trials=1, variant_name='servos_weak')
    assert line['variant'] == 'servos_weak' and played and all(r == variant('servos_weak') for r in played)
    assert '"variant": "servos_weak"' in (tmp_path / 'evaluations.jsonl').read_text()
    with pytest.raises(ValueError, match='known: '):
        ev.evaluate_run(run, load_reward_profiles(), SETTINGS, trials=1, variant_name='servos_wek')
