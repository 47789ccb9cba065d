"""The reward node's ROS-free core: lead-in, pose track, episode score, the runner."""
import math
from dataclasses import replace

import numpy as np
import pytest

from snapbot_description import load_joint_table, make_plan
from snapbot_episode.episode import (
    STAGES,
    EpisodeFailed,
    EpisodeRunner,
    Executed,
    Track,
    lead_in,
    score_episode,
)
from snapbot_episode.rewards import reward_profile
from snapbot_episode.settings import RewardSettings
from snapbot_description.gaits import trot

TABLE = load_joint_table()
PROFILE = reward_profile('curriculum_1')
#: reward_node.yaml's episode settings, with no camera view (the robot's view unknown).
SETTINGS = RewardSettings.from_values().episode_settings()
SETTINGS = replace(SETTINGS, limits=replace(SETTINGS.limits, view=None))
LIMITS = SETTINGS.limits


def test_lead_in_ends_at_the_target_within_half_the_speed_limit():
    current = np.zeros(8)
    target = TABLE.upper * 0.9
    t, q = lead_in(current, target, TABLE.velocity, rate=20.0)
    np.testing.assert_allclose(q[-1], target)
    speed = np.abs(np.diff(np.vstack([current, q]), axis=0)) / 0.05
    assert np.all(speed <= 0.5 * TABLE.velocity * 1.05)
    make_plan(TABLE.names, t, q, 1, TABLE)  # a goal the executors accept


def test_lead_in_of_a_long_move_takes_longer():
    short = lead_in(np.zeros(8), np.full(8, 0.05), TABLE.velocity, min_duration=0.0)[0][-1]
    far = lead_in(np.zeros(8), np.full(8, 0.6), TABLE.velocity, min_duration=0.0)[0][-1]
    assert far > short


def walk(n=60, dx=0.002, dyaw=0.0, dt=0.1):
    track = Track()
    for i in range(n):
        track.add(i * dt, i * dx, 0.0, i * dyaw)
    return track.array()


def test_a_track_keeps_only_its_last_seconds_of_stamps():
    track = Track(2, keep=10.0)
    for i in range(3000):  # 300 s at 10 Hz
        track.add(0.1 * i, float(i))
    a = track.array()
    assert a[0, 0] == pytest.approx(289.9) and a[-1, 0] == pytest.approx(299.9)
    assert len(track) == 101
    np.testing.assert_array_equal(track.array(since=299.0)[:, 1], np.arange(2990, 3000))


def test_a_track_whose_clock_starts_again_forgets_the_old_rows():
    track = Track(2, keep=10.0)
    for t in (500.0, 501.0, 502.0):
        track.add(t, 1.0)
    track.add(495.0, 2.0)   # a little out of order: kept
    assert len(track) == 4
    track.add(0.5, 3.0)     # a restarted sim: sim time from zero
    np.testing.assert_array_equal(track.array(), [[0.5, 3.0]])


def test_a_good_episode_is_valid_and_scored():
    s = score_episode(PROFILE, 'go_straight', walk(), tracking_error=0.01, executed=True, limits=LIMITS)
    assert s.valid and s.message == ''
    assert s.measurement.d_fwd == pytest.approx(0.118)
    assert s.reward.r_fwd == pytest.approx(10 * 118.0)
    np.testing.assert_allclose(s.start, [0, 0, 0])


def test_a_turn_left_is_scored_with_the_left_context():
    s = score_episode(PROFILE, 'turn_left', walk(dx=0.0, dyaw=math.radians(1)), 0.0, True, limits=LIMITS)
    assert s.measurement.heading_change == pytest.approx(math.radians(59))
    assert s.reward.r_rot == pytest.approx(2.0 * 59)


def upright(track, tilt=0.1):
    return np.c_[track[:, 0], np.full(len(track), tilt)]


def test_lost_markers_while_upright_make_the_episode_invalid_but_still_reported():
    track = walk()
    gap = np.vstack([track[:10], track[40:]])   # 3 s without a pose
    s = score_episode(PROFILE, 'go_straight', gap, 0.0, True, tilts=upright(track),
                      limits=replace(LIMITS, max_pose_gap=1.0))
    assert s.outcome == 'invalid' and not s.valid and 'markers lost' in s.message
    few = score_episode(PROFILE, 'go_straight', track[:2], 0.0, True, limits=replace(LIMITS, min_poses=5))
    assert not few.valid and 'fewer than 5' in few.message


def test_a_tilt_past_the_limit_is_a_fall_scored_with_the_fall_reward():
    track = walk()
    tilts = upright(track)
    tilts[30:, 1] = math.radians(170)           # on its back, markers still "seen"
    s = score_episode(PROFILE, 'go_straight', track, 0.0, True, tilts=tilts, limits=LIMITS)
    assert s.outcome == 'fall' and s.valid      # learned from, not dropped
    assert s.reward.total == PROFILE.fall_reward < 0
    assert s.reward.r_fwd == pytest.approx(10 * 118.0)   # what it would have earned, for the record
    assert 'tilted 170 deg' in s.message
    below = score_episode(PROFILE, 'go_straight', track, 0.0, True, tilts=upright(track, math.radians(55)),
                          limits=LIMITS)
    assert below.outcome == 'valid'


def test_a_trajectory_stopped_by_the_tilt_guard_is_a_fall_learned_from_said_to_be_caught():
    track = walk()
    tilts = upright(track)
    tilts[30:, 1] = math.radians(40)            # stopped at 37 deg, held, stayed at 40
    s = score_episode(PROFILE, 'go_straight', track, 0.0, False, 'canceled after 30 of 60 commands',
                      tilts=tilts, limits=LIMITS, caught_tilt=math.radians(37))
    assert s.outcome == 'fall' and s.valid and s.reward.total == PROFILE.fall_reward
    assert s.message.startswith('caught: tilted 37 deg (guard 35)') and 'canceled' not in s.message
    tilts[40:, 1] = math.radians(120)           # went over all the same
    over = score_episode(PROFILE, 'go_straight', track, 0.0, False, 'canceled', tilts=tilts, limits=LIMITS,
                         caught_tilt=math.radians(37))
    assert over.outcome == 'fall' and over.message.startswith('tilted 120 deg (limit 60), although caught at 37')
    # A cancel that is not the guard's stays a failed trajectory.
    assert score_episode(PROFILE, 'go_straight', track, 0.0, False, 'canceled', tilts=tilts[:30],
                         limits=LIMITS).outcome == 'invalid'


def test_markers_lost_mid_view_without_a_tilt_source_are_a_fall():
    track = walk()                               # ends at x = 0.118 m, mid-view
    limits = replace(LIMITS, view=(-0.7, 0.7, -0.5, 0.5))
    s = score_episode(PROFILE, 'go_straight', track[:20], 0.0, True, end_time=track[-1, 0], limits=limits)
    assert s.outcome == 'fall' and 'mid-view' in s.message


def test_walking_out_of_view_is_scored_on_the_poses_seen():
    track = walk(n=60, dx=0.015)                 # 0.89 m in 6 s
    limits = replace(LIMITS, view=(-0.7, 0.7, -0.5, 0.5), view_margin=0.08)
    seen = track[track[:, 1] <= 0.65]            # the camera lost it near the edge
    for tilts in (None, upright(track)):         # the camera path, and the sim's with its tilt
        s = score_episode(PROFILE, 'go_straight', seen, 0.0, True, tilts=tilts, end_time=track[-1, 0],
                          limits=limits)
        assert s.outcome == 'valid' and s.truncated and 'out of view' in s.message
        assert s.measurement.d_fwd == pytest.approx(seen[-1, 1])
        assert s.reward.r_fwd == pytest.approx(10 * 1000 * seen[-1, 1])


def test_a_fault_during_a_fall_is_reported_as_the_fault():
    track = walk()
    s = score_episode(PROFILE, 'go_straight', track, 0.0, False, 'servo 3 silent',
                      tilts=upright(track, math.radians(120)), limits=LIMITS)
    assert s.outcome == 'invalid' and 'servo 3 silent' in s.message


def test_a_failed_trajectory_is_invalid_with_the_executor_reason():
    s = score_episode(PROFILE, 'go_straight', walk(), 0.0, False, 'servo 3 silent', limits=LIMITS)
    assert not s.valid and 'servo 3 silent' in s.message


def test_no_pose_at_all_gives_an_invalid_zero_episode():
    s = score_episode(PROFILE, 'turn_right', np.zeros((0, 4)), 0.0, True, limits=LIMITS)
    assert not s.valid
    assert s.reward.total == 0.0


class BacklogIO:
    """An IO whose clock runs ahead of its poses: the play's poses are still
    queued when the motion ends and trickle in one per 10 ms of the clock,
    as on a loaded host with the sim far faster than real time."""

    has_tilt = False

    def __init__(self):
        self.t, self.queue = 0.0, []
        self.poses, self.tilts = Track(4), Track(2)

    def now(self):
        return self.t

    def ok(self):
        return True

    def sleep(self, seconds):
        self.t += seconds

    def until(self, condition, timeout, what):
        end = self.t + timeout
        while not condition():
            if self.t >= end:
                raise EpisodeFailed(f'timed out waiting for {what}')
            self.t += 0.01
            self.deliver()

    def deliver(self):
        """What arrives in one 10 ms tick of the clock: the next queued pose."""
        if self.queue:
            self.poses.add(*self.queue.pop(0))

    def reset(self):
        self.poses.add(self.t, 0.0, 0.0, 0.0)

    def joints(self, timeout):
        return TABLE.home.copy()

    def execute(self, times, positions, repeats, what, guard_tilt=math.inf):
        """One goal: the lead-in and the hold standing, then the trot's 6 s going
        0.1 m forward, then 1 s at rest; a pose every 1/30 s of the clock."""
        t0, duration = self.t, repeats * float(times[-1])
        begin = duration - 3 * float(trot()[0][-1])
        stamps = t0 + np.arange(1, int((duration + 1.0) * 30) + 1) / 30
        self.queue += [(s, 0.1 * min(1.0, max(0.0, (s - t0 - begin) / (duration - begin))), 0.0, 0.0)
                       for s in stamps]
        self.t = t0 + duration
        return Executed(True, '', 0.01, duration, t0, len(times))


def test_poses_queued_behind_the_clock_are_late_not_lost():
    t, q = trot()
    run = EpisodeRunner(BacklogIO(), TABLE, SETTINGS).run(PROFILE, 'go_straight', t, q, 3)
    assert run.score.outcome == 'valid', run.score.message
    assert run.score.measurement.d_fwd == pytest.approx(0.1, abs=1e-6)
    assert set(run.timing) == set(STAGES)


class FallIO(BacklogIO):
    """The same trot, but the robot tips onto its back 2 s into the goal: its
    poses stop there (markers facing away), its tilts go on at 180 degrees.
    Each pose and tilt arrives within 10 ms of the clock after its stamp."""

    def __init__(self, has_tilt):
        super().__init__()
        self.has_tilt = has_tilt
        self.tilt_queue = []

    def deliver(self):
        for queue, track in ((self.queue, self.poses), (self.tilt_queue, self.tilts)):
            while queue and queue[0][0] <= self.t:
                track.add(*queue.pop(0))

    def execute(self, times, positions, repeats, what, guard_tilt=math.inf):
        t0 = self.t
        executed = super().execute(times, positions, repeats, what)
        fall = t0 + 2.0
        self.tilt_queue += [(s, 0.1 if s < fall else math.pi) for s, *_ in self.queue]
        self.queue = [row for row in self.queue if row[0] < fall]
        self.t = t0
        return executed


@pytest.mark.parametrize('tilt_age', [0.0, 2 * SETTINGS.pose_timeout])
def test_a_gait_from_where_the_robot_stands_is_refused_only_for_a_lean_measured_now(tilt_age):
    """Deploy's pre-check: a robot leaning past start_tilt plays nothing, but a
    lean measured before the markers were last lost (the markers' tilt goes
    with them) is not the robot's tilt now."""
    io = BacklogIO()
    io.has_tilt, io.t = True, 10.0
    io.tilts.add(io.t - tilt_age, LIMITS.start_tilt + 0.1)
    io.poses.add(io.t, 0.0, 0.0, 0.0)
    t, q = trot()
    runner = EpisodeRunner(io, TABLE, SETTINGS)
    if tilt_age < SETTINGS.pose_timeout:
        with pytest.raises(EpisodeFailed, match='leans .* nothing was played'):
            runner.run(PROFILE, 'go_straight', t, q, 3, skip_reset=True)
        assert not io.queue
    else:
        assert runner.run(PROFILE, 'go_straight', t, q, 3, skip_reset=True).executed.ok


def test_a_robot_lying_fallen_ends_its_episode_without_waiting_out_the_pose_gap():
    t, q = trot()
    limits = replace(LIMITS, max_pose_gap=1.0)
    settings = replace(SETTINGS, limits=limits)
    runner = EpisodeRunner(FallIO(has_tilt=True), TABLE, settings)
    run = runner.run(PROFILE, 'go_straight', t, q, 3)
    assert run.score.outcome == 'fall', run.score.message
    end_time = run.executed.started + run.executed.duration + runner.s.settle_time
    # Done with the first tilt after the end (within a pose period and a tick), not a second later.
    assert runner.io.now() < end_time + 0.05
    # Without a tilt source the lost markers are all there is: the gap is waited out.
    runner = EpisodeRunner(FallIO(has_tilt=False), TABLE, settings)
    run = runner.run(PROFILE, 'go_straight', t, q, 3)
    assert run.score.outcome == 'fall', run.score.message
    assert runner.io.now() >= end_time + limits.max_pose_gap - 0.02


def test_the_reward_nodes_workspace_and_view_are_the_sims_operator_area_and_camera():
    """Stated apart (the robot computer has no sim), so held equal here: the sim's
    operator puts the robot where the reward node waits for it, and the view is
    the sim camera's at marker height, to the last bit."""
    from snapbot_localizer.localizer import LocalizerSettings
    from snapbot_sim.settings import SimConfig
    sim, reward = SimConfig.from_values(), RewardSettings.from_values()
    assert sim.operator_area == reward.workspace
    assert sim.operator_tilt == reward.start_tilt   # it rights what the reward node will not start from
    assert sim.floor_view(LocalizerSettings.from_values().marker_height) == reward.view
