"""One episode, ROS-free: reset, lead-in, play, measure, score.

``EpisodeRunner`` runs an episode against anything that offers the few
things an episode needs (``EpisodeIO``): a clock, a reset hook, the joints,
a trajectory player, and pose and tilt tracks fed as measurements arrive. The reward
node gives it ROS (the node's clock, so ``use_sim_time`` works); the
evaluator gives it the simulator in-process. Both score the same way.

An episode ends in one of three outcomes (docs/graph.md):

- ``valid``: scored with its profile and learned from;
- ``fall``: the torso tipped past ``fall_tilt``, or past ``guard_tilt``
  while the trajectory played (the guard stopped it and the servos held:
  a fall caught before it happened), or the markers were lost mid-view
  while no tilt measured meanwhile said the robot was upright; scored with the
  profile's ``fall_reward`` and learned from, so the learner learns away;
- ``invalid``: it could not be run or measured (a refused or failed
  trajectory, markers lost while upright, too few poses); kept on disk,
  never learned from.

A robot that walks out of the camera's view is not lost: the episode is
``truncated`` and scored on the poses seen until it left (a lower bound of
what it did, since it had to walk at least to the edge).
"""
from __future__ import annotations

import math
import threading
import time
from collections import deque
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from snapbot_description import make_plan
from snapbot_description.motion import smooth_move
from snapbot_episode.rewards import EpisodeMeasurement, Reward, RewardProfile, measure

#: What the episode log keeps of every scored episode (EpisodeResult's field names).
LOG_FIELDS = ('outcome', 'r_fwd', 'r_rot', 'r_mov', 'r_track', 'd_fwd', 'd_total', 'heading_change',
              'tracking_error', 'max_tilt', 'truncated', 'message')


class EpisodeFailed(Exception):
    """The episode could not be run at all (refused, no reset, no answer)."""


#: The cause of a failed episode, by its words, and what the operator can do about it.
FIXES = (
    ('no pose of the robot', 'the camera does not see the robot (out of view, markers covered, or no '
                             'localizer): put it back in view; scripts/topic_echo.sh /snapbot/pose shows '
                             'when it is seen'),
    ('servo fault', "check the named servo's cable and power, then torque on again "
                    '(/snapbot_driver/set_torque, data: true)'),
    ('driver in fault', 'fix what the driver names, then torque on again (/snapbot_driver/set_torque, data: true)'),
    ('behind the plan', 'the driver or its computer stalled; the next episode runs as usual'),
    ('the robot leans', 'set the robot back on its feet'),
)


#: What the person at the robot is asked to do, by why no episode can start
#: where the robot is (the reward node's reset: workspace; OperatorCall).
OPERATOR_TASKS = {
    'out_of_view': "carry the robot back into the camera's view, inside the workspace, on its feet",
    'outside_workspace': 'carry the robot back inside the workspace (the middle of the view)',
    'leaning': 'set the robot back on its feet, inside the workspace',
    'fallen': 'set the robot back on its feet, inside the workspace',
}


def explain(message: str) -> str:
    """A failure's message with what to do about it, where that is known."""
    fix = next((what for words, what in FIXES if words in message), None)
    return f'{message}. What to do: {fix}' if fix and 'What to do' not in message else message


def lead_in(current: np.ndarray, target: np.ndarray, max_speed: np.ndarray,
            min_duration: float = 0.5, rate: float = 20.0) -> tuple[np.ndarray, np.ndarray]:
    """A smooth move from the current joints to the trajectory's first point.

    Without it the first command of an episode could ask a servo for a jump
    across its whole range. The one planner of moves to a pose
    (snapbot_description.motion): it starts and ends at rest, no joint faster
    than half its speed limit, at least ``min_duration`` s. Returns (times
    from 1/rate s, positions), ending exactly at ``target``.
    """
    return smooth_move(current, target, 0.5 * np.asarray(max_speed, float), rate, min_duration)


class Track:
    """Stamped rows as they arrive (stamp s, values...), thread-safe.

    Poses are (stamp, x m, y m, yaw rad); tilts (stamp, tilt rad). Only the
    last ``keep`` s of stamps are kept, more than any episode looks back: a
    track that kept everything held 260 000 poses after a 1200-episode run,
    and copying it for each episode's score cost 60 ms a copy. A stamp more
    than ``keep`` s before the newest means the clock started again (a
    restarted sim): the rows from before are dropped."""

    def __init__(self, width: int = 4, keep: float = 120.0):
        self.width, self.keep = width, keep
        self._lock = threading.Lock()
        self._rows: deque[tuple[float, ...]] = deque()

    def add(self, stamp: float, *values: float) -> None:
        if len(values) != self.width - 1:
            raise ValueError(f'a row has {self.width - 1} values after the stamp, got {len(values)}')
        stamp = float(stamp)
        with self._lock:
            rows = self._rows
            if rows and stamp < rows[-1][0] - self.keep:
                rows.clear()
            rows.append((stamp, *map(float, values)))
            while rows[0][0] < stamp - self.keep:
                rows.popleft()

    def clear(self) -> None:
        with self._lock:
            self._rows.clear()

    def latest(self, since: float = -math.inf) -> tuple[float, ...] | None:
        """The newest row, or None when there is none stamped at or after
        ``since``: a tilt from before the markers were lost says nothing of now."""
        with self._lock:
            return self._rows[-1] if self._rows and self._rows[-1][0] >= since else None

    def __len__(self) -> int:
        with self._lock:
            return len(self._rows)

    def array(self, since: float = -math.inf) -> np.ndarray:
        """(N, width) of the rows stamped at or after ``since``."""
        with self._lock:
            a = np.array(self._rows, dtype=float).reshape(-1, self.width)
        return a[a[:, 0] >= since]



@dataclass(frozen=True)
class EpisodeLimits:
    """What makes an episode valid, a fall, or truncated: the reward node's
    settings (reward_node.yaml holds the values; RewardSettings.episode_settings)."""

    min_poses: int
    """Fewer poses in an episode (and not a fall): invalid."""
    max_pose_gap: float
    """s without a pose: the markers were lost."""
    fall_tilt: float
    """rad: the torso's up axis tipping further from the vertical is a fall."""
    view: tuple[float, float, float, float] | None
    """xmin, xmax, ymin, ymax (m) of the floor the camera sees; None: unknown."""
    view_margin: float
    """m: markers lost within this of the view's edge mean the robot walked out."""
    guard_tilt: float = math.inf
    """rad: the torso tipping further ends the trajectory, the servos holding
    where they are: a fall caught before it happens (inf: no guard)."""
    start_tilt: float = math.inf
    """rad: leaning further, no episode starts where the robot stands."""


@dataclass(frozen=True)
class Score:
    reward: Reward
    measurement: EpisodeMeasurement
    outcome: str          # 'valid', 'invalid' or 'fall'
    message: str
    start: np.ndarray     # (x, y, yaw)
    end: np.ndarray
    max_tilt: float = math.nan   # rad; nan without a tilt source
    truncated: bool = False
    stamps: tuple[float, float] = (math.nan, math.nan)   # s, of start and end; nan without poses

    @property
    def valid(self) -> bool:
        """May be learned from: a fall is a (bad) result, not a lost episode."""
        return self.outcome != 'invalid'

    def log(self) -> dict:
        """The LOG_FIELDS of this score, as the learner node logs an EpisodeResult."""
        values = {**vars(self.reward), **vars(self.measurement), 'outcome': self.outcome,
                  'max_tilt': self.max_tilt, 'truncated': self.truncated, 'message': self.message}
        return {k: values[k] for k in LOG_FIELDS}


def near_edge(x: float, y: float, limits: EpisodeLimits) -> bool:
    """Whether (x, y) m is within view_margin of the camera view's edge (markers
    lost there: the robot walked out of view, not lost mid-view)."""
    if limits.view is None:
        return False
    x0, x1, y0, y1 = limits.view
    m = limits.view_margin
    return not (x0 + m <= x <= x1 - m and y0 + m <= y <= y1 - m)


def score_episode(profile: RewardProfile, context: str, track: np.ndarray,
                  tracking_error: float, executed: bool, exec_message: str = '', *,
                  limits: EpisodeLimits, tilts: np.ndarray | None = None,
                  end_time: float | None = None, caught_tilt: float = math.nan) -> Score:
    """Score one episode from its pose track (N, 4: stamp, x, y, yaw).

    ``tilts`` (M, 2: stamp, rad) come from the sim's IMU, or from the markers
    on the robot (the localizer's estimate, lost with them); None where there
    is no tilt source. Falls are then judged from markers lost mid-view with
    no tilt measured meanwhile. ``end_time`` is when the robot was last asked to be seen
    (the settle after the motion), so that markers lost before the end count.
    ``caught_tilt`` (rad) is where the tilt guard stopped the trajectory: a
    fall for learning, caught before it happened.
    Whatever goes wrong, a Score comes back with its outcome and reason.
    """
    track = np.asarray(track, float).reshape(-1, 4)
    tilts = np.zeros((0, 2)) if tilts is None else np.asarray(tilts, float).reshape(-1, 2)
    max_tilt = float(tilts[:, 1].max()) if len(tilts) else math.nan
    if not math.isfinite(tracking_error):
        tracking_error, te_problem = 0.0, 'tracking error not measured'
    else:
        te_problem = ''

    # Were the markers lost, and where?
    lost, where, gap = '', None, (math.nan, math.nan)
    if len(track) > 1 and np.max(np.diff(track[:, 0])) > limits.max_pose_gap:
        i = int(np.argmax(np.diff(track[:, 0])))
        lost, where, gap = f'no pose for {track[i + 1, 0] - track[i, 0]:.2f} s', i, (track[i, 0], track[i + 1, 0])
    elif len(track) and end_time is not None and end_time - track[-1, 0] > limits.max_pose_gap:
        lost, where = f'no pose for the last {end_time - track[-1, 0]:.2f} s', len(track) - 1
        gap = (track[-1, 0], end_time)
    # A tilt measured while the markers were lost says how the robot stood (an
    # IMU); one lost with them (the localizer's, from the markers) says nothing.
    tilt_in_gap = bool(np.any((tilts[:, 0] > gap[0]) & (tilts[:, 0] < gap[1]))) if lost else False
    truncated = bool(lost) and near_edge(track[where, 1], track[where, 2], limits)
    seen = track[:where + 1] if truncated else track

    caught = math.isfinite(caught_tilt)
    problems = []
    if not executed and not caught:
        problems.append(f'trajectory failed: {exec_message}')
    if te_problem:
        problems.append(te_problem)
    if max_tilt > limits.fall_tilt:
        outcome, why = 'fall', f'tilted {math.degrees(max_tilt):.0f} deg (limit {math.degrees(limits.fall_tilt):.0f})'
        if caught:
            why += f', although caught at {math.degrees(caught_tilt):.0f} deg'
    elif caught:
        outcome, why = 'fall', (f'caught: tilted {math.degrees(caught_tilt):.0f} deg (guard '
                                f'{math.degrees(limits.guard_tilt):.0f}), the trajectory stopped and the servos held')
    elif lost and not truncated and not tilt_in_gap and executed:
        outcome, why = 'fall', f'{lost} mid-view: markers lost while moving, taken as a fall'
    else:
        outcome, why = 'valid', ''
        if lost and not truncated:
            problems.append(f'{lost} while upright: markers lost')
        if len(seen) < limits.min_poses:
            problems.append(f'robot seen in {len(seen)} poses, fewer than {limits.min_poses} (markers lost?)')
        if problems:
            outcome = 'invalid'
    if outcome == 'fall' and not executed and not caught:
        outcome = 'invalid'  # a servo fault mid-fall: the fault is what is reported
        why = ''

    if len(seen) >= 2:
        m = measure(seen[:, 1:], tracking_error)
        start, end = seen[0, 1:], seen[-1, 1:]
    else:
        m = EpisodeMeasurement(0.0, 0.0, 0.0, tracking_error)
        start = end = seen[0, 1:] if len(seen) else np.zeros(3)
    r = profile(context, m)
    if outcome == 'fall':
        # The terms stay what the poses seen would have earned, for the record.
        r = Reward(profile.fall_reward, r.r_fwd, r.r_rot, r.r_mov, r.r_track)
    notes = ([why] if why else []) + problems + (['walked out of view: scored on the poses seen']
                                                 if truncated else [])
    stamps = (float(seen[0, 0]), float(seen[-1, 0])) if len(seen) else (math.nan, math.nan)
    return Score(r, m, outcome, '; '.join(notes), start, end, max_tilt, truncated, stamps)


# --- running an episode ------------------------------------------------------

@dataclass(frozen=True)
class Executed:
    """What a trajectory player reports for one goal."""

    ok: bool
    message: str = ''
    max_tracking_error: float = math.nan   # rad
    duration: float = 0.0                  # s
    started: float = math.nan              # s, the first command, in the poses' clock; nan: not known
    points: int = -1                       # commands sent; -1: not known
    caught_tilt: float = math.nan          # rad: the tilt at which the guard stopped the goal; nan: not stopped


class EpisodeIO(Protocol):
    """What an episode needs from the robot, the sim or the ROS graph.

    Every time is in one clock: the one the poses are stamped with (ROS time
    on the graph, sim time in-process). ``poses`` and ``tilts`` are Tracks
    that the IO feeds as measurements arrive; ``has_tilt`` says whether a
    tilt source exists at all (the sim's physics) or falls are judged from
    the markers alone (the camera on the robot)."""

    poses: Track
    tilts: Track
    has_tilt: bool

    def now(self) -> float: ...
    def sleep(self, seconds: float) -> None: ...
    def until(self, condition, timeout: float, what: str) -> None:
        """Return once condition() holds; raise EpisodeFailed(what) after timeout s."""
    def ok(self) -> bool: ...
    def reset(self) -> None: ...
    def joints(self, timeout: float) -> np.ndarray: ...
    def execute(self, times: np.ndarray, positions: np.ndarray, repeats: int, what: str,
                guard_tilt: float = math.inf) -> Executed:
        """Play one goal; a tilt past guard_tilt measured while it plays cancels it
        (the player holds) and comes back as Executed.caught_tilt."""


def legs_home(io: EpisodeIO, table, lead_in_time: float, settle_time: float, joints_timeout: float,
              what: str = 'legs home') -> Executed:
    """The legs home from where they are, at a lead-in's speed, then
    settle_time of rest: a robot left leaning, or an episode that starts
    where the last one ended with the legs where a reset puts them."""
    t, q = lead_in(table.clip(io.joints(joints_timeout)), table.home, table.velocity, lead_in_time)
    done = io.execute(t, q, 1, what)
    io.sleep(settle_time)
    return done


@dataclass(frozen=True)
class EpisodeSettings:
    """The reward node's timing, s (reward_node.yaml holds the values;
    RewardSettings.episode_settings)."""

    lead_in_time: float
    settle_time: float
    pose_timeout: float
    limits: EpisodeLimits
    lead_in_hold: float
    one_goal: bool = True
    """The lead-in, the hold and the episode as one goal, found in the poses by
    the goal's start (EpisodeRunner); False: two goals, the episode's ends
    found by when replies came (a player whose start is not in the poses' clock)."""


def episode_settings(p: dict) -> EpisodeSettings:
    """EpisodeSettings from the reward node's parameters (RewardSettings checked them)."""
    view = tuple(float(v) for v in p['view']) if p.get('view') else None
    limits = EpisodeLimits(int(p['min_poses']), float(p['max_pose_gap']), float(p['fall_tilt']),
                           view, float(p['view_margin']), float(p['guard_tilt']), float(p['start_tilt']))
    return EpisodeSettings(float(p['lead_in_time']), float(p['settle_time']), float(p['pose_timeout']), limits,
                           float(p['lead_in_hold']))


@dataclass(frozen=True)
class EpisodeRun:
    score: Score
    executed: Executed
    timing: dict = field(default_factory=dict)
    """Wall seconds of each stage (STAGES), for profiling only: nothing is decided on them."""


#: The stages of an episode, as EpisodeRun.timing names them. With one goal
#: 'lead_in' only plans the lead-in, 'play' runs it and the episode, and
#: 'start_pose' picks the start pose from the track once the end pose is in.
STAGES = ('reset', 'joints', 'lead_in', 'play', 'settle', 'end_pose', 'start_pose', 'score')
#: s: a pose stamped this close after the episode's first command is of its start (stamps in ns).
STAMP_TOLERANCE = 1e-6


class _Stopwatch:
    """Wall time between laps (perf_counter): where an episode's time goes."""

    def __init__(self):
        self.times: dict[str, float] = {}
        self._last = time.perf_counter()

    def lap(self, stage: str) -> None:
        now = time.perf_counter()
        self.times[stage] = self.times.get(stage, 0.0) + now - self._last
        self._last = now


def _until_first_after(track: np.ndarray, t: float) -> np.ndarray:
    """The rows of a track stamped up to t, and the first one stamped after it."""
    later = track[track[:, 0] > t]
    first = later[[int(np.argmin(later[:, 0]))]] if len(later) else later
    return np.vstack([track[track[:, 0] <= t], first])


def one_goal(lead_t: np.ndarray, lead_q: np.ndarray, hold: float, plan) -> tuple[np.ndarray, np.ndarray, float]:
    """The lead-in, a hold at the first point and the episode's plan as one
    trajectory (times, positions, s from its start at which the episode's
    first command goes out). The episode's commands keep their times from
    that point; its first goes out there, as it would open a goal of its own."""
    begin = float(lead_t[-1]) + hold
    ep_t = begin + np.concatenate([[0.0], plan.times[1:]])
    return np.concatenate([lead_t, ep_t]), np.concatenate([lead_q, plan.positions]), begin


class EpisodeRunner:
    """Reset, lead-in to the first point, play, settle, score (one episode).

    With ``one_goal`` (the default; the reward node under use_sim_time) the
    lead-in, a hold of ``lead_in_hold`` at the first point and the
    episode go to the trajectory player as one goal, and the start pose, the end pose
    (``settle_time`` after the motion) and the track between them are picked
    by their stamps relative to the goal's start (Executed.started). Two
    goals left the robot standing between them for as long as the reply took
    to come and go, and the sim's world, which goes on between goals, made
    the start state of the episode depend on the wall clock
    (docs/speed.md, reproducibility). The servos' tracking error is the
    player's, over the whole goal: the lead-in's (a smooth move at half the
    speed limit) counts too.
    """

    def __init__(self, io: EpisodeIO, table, settings: EpisodeSettings):
        self.io, self.table, self.s = io, table, settings

    def run(self, profile: RewardProfile, context: str, times: np.ndarray, positions: np.ndarray,
            repeats: int, skip_reset: bool = False) -> EpisodeRun:
        """Raises EpisodeFailed when nothing could be run; otherwise a scored run."""
        io, s = self.io, self.s
        watch = _Stopwatch()
        if not skip_reset:
            io.reset()
        else:   # from where the robot stands (deploy): it must be seen before anything moves
            try:
                io.until(lambda: len(io.poses.array(since=io.now() - s.pose_timeout)) > 0, s.pose_timeout,
                         'a pose of the robot')
            except EpisodeFailed:
                raise EpisodeFailed(f'no pose of the robot in the last {s.pose_timeout:.1f} s: '
                                    'nothing was played') from None
            # A robot held where the guard caught it would be caught again at once.
            leaning = io.tilts.latest(since=io.now() - s.pose_timeout) if io.has_tilt else None
            if leaning is not None and leaning[1] > s.limits.start_tilt:
                raise EpisodeFailed(f'the robot leans {math.degrees(leaning[1]):.0f} deg (start_tilt '
                                    f'{math.degrees(s.limits.start_tilt):.0f}): nothing was played')
        watch.lap('reset')
        q0 = io.joints(s.pose_timeout)
        watch.lap('joints')
        # From where the joints are, clipped: a joint pressed a hair past its
        # limit must not make the player refuse the whole lead-in.
        lead_t, lead_q = lead_in(self.table.clip(q0), positions[0], self.table.velocity, s.lead_in_time)
        watch.lap('lead_in')
        if s.one_goal:
            executed, t_start, end_time = self._one_goal(lead_t, lead_q, times, positions, repeats, watch)
        else:
            executed, t_start, end_time = self._two_goals(lead_t, lead_q, times, positions, repeats, watch)
        poses = _until_first_after(io.poses.array(since=t_start), end_time - 1e-9)
        tilts = _until_first_after(io.tilts.array(since=t_start), end_time - 1e-9) if io.has_tilt else None
        score = score_episode(profile, context, poses, executed.max_tracking_error, executed.ok,
                              executed.message, tilts=tilts, end_time=end_time, limits=s.limits,
                              caught_tilt=executed.caught_tilt)
        watch.lap('score')
        return EpisodeRun(score, executed, watch.times)

    def _one_goal(self, lead_t, lead_q, times, positions, repeats, watch):
        """The lead-in, the hold and the episode as one goal; the start and the
        end pose found by their stamps from the goal's start. (the episode as
        Executed, the start pose's stamp, the end time)"""
        io, s = self.io, self.s
        plan = make_plan(self.table.names, times, positions, repeats, self.table)
        goal_t, goal_q, begin = one_goal(lead_t, lead_q, s.lead_in_hold, plan)
        executed = io.execute(goal_t, goal_q, 1, 'episode', s.limits.guard_tilt)
        watch.lap('play')
        caught = math.isfinite(executed.caught_tilt)  # a first point that tips the robot over is a fall too
        if not executed.ok and 0 <= executed.points <= len(lead_t) and not caught:
            raise EpisodeFailed(f'lead-in failed: {executed.message}')
        if not math.isfinite(executed.started):
            raise EpisodeFailed('the trajectory player did not say when the goal started (result.start)')
        # In the poses' clock: when the episode began, when its motion ended.
        t_begin = executed.started + begin
        end_time = executed.started + executed.duration + s.settle_time
        io.sleep(end_time - io.now())
        watch.lap('settle')
        self._end_pose(end_time)
        watch.lap('end_pose')
        # The episode starts at the last pose stamped by its first command (the
        # robot as it began; all of them have arrived with the end pose).
        before = io.poses.array(since=t_begin - s.pose_timeout)
        before = before[before[:, 0] <= t_begin + STAMP_TOLERANCE]
        if not len(before):
            raise EpisodeFailed(f'no pose of the robot within {s.pose_timeout:.1f} s before the episode began')
        watch.lap('start_pose')
        # What the episode itself took, without the lead-in and the hold.
        executed = replace(executed, duration=max(0.0, executed.duration - begin), started=t_begin)
        return executed, float(before[-1, 0]), end_time

    def _two_goals(self, lead_t, lead_q, times, positions, repeats, watch):
        """The lead-in, then the episode, each a goal of its own; the start pose
        is the first after the lead-in, the end pose the first settle_time after
        the episode's result came. (for executors whose start is not known in
        the poses' clock: the robot, the sim on the wall clock)"""
        io, s = self.io, self.s
        lead = io.execute(lead_t, lead_q, 1, 'lead-in', s.limits.guard_tilt)
        if not lead.ok and math.isfinite(lead.caught_tilt):
            t_start = (io.poses.latest() or (io.now(),))[0]
            return lead, t_start, io.now()
        if not lead.ok:
            raise EpisodeFailed(f'lead-in failed: {lead.message}')
        watch.lap('lead_in')
        t_start = self.pose_after(io.now(), s.pose_timeout)[0]
        watch.lap('start_pose')
        executed = io.execute(times, positions, repeats, 'episode', s.limits.guard_tilt)
        watch.lap('play')
        io.sleep(s.settle_time)
        end_time = io.now()
        watch.lap('settle')
        self._end_pose(end_time)
        watch.lap('end_pose')
        return executed, t_start, end_time

    def _end_pose(self, end_time: float) -> None:
        """Wait for the first pose stamped after end_time (or give up: the score says why).

        Not for a robot that lies fallen then: a tilt stamped after end_time
        past ``fall_tilt`` says that the camera sees no markers and the
        episode is a fall. Waiting out ``max_pose_gap`` for a pose that
        cannot come cost every fall half a second of wall time (the reward
        node's wall-clock floor of a wait) in sim time at 50x. The poses from
        before the fall have come by then: each was published before the
        tilts stamped after it."""
        def lies_fallen() -> bool:
            last = self.io.tilts.latest() if self.io.has_tilt else None
            return last is not None and last[0] > end_time - 1e-9 and last[1] > self.s.limits.fall_tilt
        try:
            self.pose_after(end_time - 1e-9, self.s.limits.max_pose_gap, give_up=lies_fallen)
        except EpisodeFailed:
            pass  # lost markers, a fall, out of view

    def pose_after(self, after: float, gap: float, give_up=None) -> tuple[float, ...] | None:
        """The latest pose once one stamped after ``after`` (the IO's clock) has arrived.

        Fails only after ``gap`` s in which no pose arrived at all: poses still
        on their way (a loaded host, the clock running ahead of a queue of
        poses) are late, not lost. None once ``give_up()`` holds."""
        def stamp():
            return (self.io.poses.latest() or (-math.inf,))[0]
        stop = give_up or (lambda: False)
        while True:
            last = stamp()
            if last > after:
                return self.io.poses.latest()
            if stop():
                return None
            self.io.until(lambda: stamp() != last or stop(), gap, f'a pose (none for {gap:.1f} s)')
