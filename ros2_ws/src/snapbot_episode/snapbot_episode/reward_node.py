"""reward_node: runs one episode per /dlpg/run_episode call and scores it.

The episode itself (reset, lead-in, play, settle, score with its outcome:
valid, invalid or fall) is episode.EpisodeRunner; this node gives it the
graph: the node's clock (ROS time, so ``use_sim_time`` works), the pose and
tilt topics, /joint_states, the ExecuteTrajectory action and the reset hook.
It publishes /dlpg/reward and /dlpg/episode. Parameters: config/reward_node.yaml
(settings.RewardSettings); the topics and the action are read-only.

ROS surface (names relative: a worker's namespace holds; the topic
parameters in brackets):

| endpoint | type | role |
| --- | --- | --- |
| dlpg/run_episode | snapbot_interfaces/RunEpisode | service: one episode, scored (or a walk-back step) |
| dlpg/reward | std_msgs/Float64 | published: each episode's reward |
| dlpg/episode | snapbot_interfaces/EpisodeResult | published: each episode's breakdown |
| [action] snapbot/execute_trajectory | snapbot_interfaces/ExecuteTrajectory | action client: the driver or the sim |
| [reset_service] snapbot_sim/reset | snapbot_interfaces/ResetSim | client: the sim's reset (reset: sim) |
| snapbot/operator | snapbot_interfaces/OperatorCall | published, latched (reset: workspace): a person is needed, or no longer |
| snapbot/operator_done | std_srvs/Trigger | service: the operator says the robot is back; the reset goes on |
| [pose_topic] snapbot/pose | geometry_msgs/PoseStamped | subscribed (*) |
| [tilt_topic] snapbot_sim/imu | sensor_msgs/Imu | subscribed (*) ('' = none) |
| joint_states | sensor_msgs/JointState | subscribed (*) |
| /clock | rosgraph_msgs/Clock | subscribed (*) under use_sim_time |

(*) On a second node of this process, /reward_intake (snapbot_ros.intake):
the episode's thread takes these messages itself, without an executor, at a
fifth of the CPU. `ros2 node info /reward_intake` lists them.
"""
import json
import math
import threading
import time
from dataclasses import replace

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState
from snapbot_interfaces.action import ExecuteTrajectory
from snapbot_interfaces.msg import EpisodeResult, OperatorCall
from snapbot_interfaces.srv import ResetSim, RunEpisode
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from snapbot_description import TrajectoryError, load_joint_table
from snapbot_episode.episode import OPERATOR_TASKS, EpisodeFailed, EpisodeRunner, Executed, Track, explain, legs_home
from snapbot_episode.rewards import load_reward_profiles
from snapbot_episode.settings import RewardSettings
from snapbot_ros.floor_pose import floor_pose, floor_pose_msg
from snapbot_ros.intake import Intake
from snapbot_ros.node_main import in_thread, run_node
from snapbot_ros.node_parameters import ParameterSettings
from snapbot_ros.operator import OPERATOR_QOS, OPERATOR_TOPIC
from snapbot_ros.ready import Answered, cancel_unknown_goal, get_parameters_of
from snapbot_ros.stamps import seconds, time_msg
from snapbot_ros.tilt import tilt
from snapbot_ros.trajectory_server import SafeActionClient, plan_from_msg, trajectory_msg

#: s of wall time without the ROS clock moving before a wait gives up (a dead sim).
CLOCK_STALL = 10.0
#: s of wall time a wait for a condition lasts at least before it times out. In
#: sim time far faster than real time a second of ROS time passes in a few
#: milliseconds, less than a pose takes to arrive on a loaded machine; without
#: this floor poses still on their way were taken as markers lost.
MIN_WAIT_WALL = 0.5
#: s of ROS time a pose or a tilt stays the robot's now (a markers' tilt stops with the markers).
FRESH = 0.5
#: s of wall time a wait for another node's reply lasts at least: at factor 50
#: the 5 s of ROS time to accept a goal were 0.1 s of wall time, and on a host at
#: load 16 a goal accepted later than that was abandoned while the sim played it.
MIN_REPLY_WALL = 5.0
#: Episodes in a row whose server is on the graph but does not answer: this
#: node is cut off from it (see Unanswered) and stops, with the cause.
CUT_OFF_EPISODES = 3
#: The DDS participant lease of the graph (scripts/fastdds.xml), for the message.
LEASE = '60 s'


class Unanswered(EpisodeFailed):
    """A server on the graph that does not answer our probes. After a process
    stood still for longer than the DDS lease, the peers that dropped it match
    its endpoints no more when it comes back (eProsima/Fast-DDS#155): the link
    is gone until one side restarts."""


def stamp_or_none(t: float):
    """A pose's stamp, or None (a zero stamp) for an episode that saw no pose."""
    return time_msg(t) if math.isfinite(t) else None


class GraphIO:
    """EpisodeIO over the graph, on the reward node.

    The episode runs in a worker thread of its own (RewardNode.run_episode)
    that owns no executor: it polls the futures of the action and the reset,
    which the node's one executor completes, so no callback blocks the
    executor while an episode runs. The poses, tilts, joints and /clock it
    takes itself each time it looks (snapbot_ros.intake): through the
    executor they cost four times the CPU."""

    def __init__(self, node: Node, p: dict, table):
        self.p, self.table, self.node = p, table, node
        self.clock = node.get_clock()
        self.poses, self.tilts = Track(4), Track(2)
        self.has_tilt = bool(p['tilt_topic'])
        self._joints = None
        self._reset_at = None      # when the sim's reset was, in its stamps' clock, since the last joints()
        self.intake = Intake(node)
        # Deep: the fast sim sends a whole episode's path in a burst.
        self.intake.subscribe(PoseStamped, p['pose_topic'], self.on_pose, 1000)
        if self.has_tilt:
            self.intake.subscribe(Imu, p['tilt_topic'], self.on_tilt, 1000)
        self.intake.subscribe(JointState, 'joint_states', self.on_joints, 10)
        self.intake.take_clock()
        self.action = SafeActionClient(node, ExecuteTrajectory, p['action'])
        self.reset_client = node.create_client(ResetSim, p['reset_service'])
        self._answered: set[str] = set()   # servers that have answered us (snapbot_ros.ready)
        self.operator = Operator(node)

    def on_pose(self, msg: PoseStamped):
        self.poses.add(seconds(msg.header.stamp), *floor_pose(msg))

    def on_tilt(self, msg: Imu):
        self.tilts.add(seconds(msg.header.stamp), tilt(msg))

    def on_joints(self, msg: JointState):
        if list(msg.name) == list(self.table.names):
            self._joints = (seconds(msg.header.stamp), np.array(msg.position))

    # --- EpisodeIO ---------------------------------------------------------
    def now(self) -> float:
        self.intake.take()  # under use_sim_time the clock, and whatever else came
        return self.clock.now().nanoseconds * 1e-9

    def ok(self) -> bool:
        return self.node.context.ok()

    def sleep(self, seconds: float) -> None:
        self.until(lambda: False, seconds, None)

    def until(self, condition, timeout: float, what: str | None, min_wall: float = MIN_WAIT_WALL):
        """Poll `condition` until true or `timeout` s of ROS time, and at least
        `min_wall` s of wall time; what=None: just wait the ROS time."""
        last = self.now()
        deadline, moved = last + timeout, time.monotonic()
        wall_floor = moved + min_wall
        while True:
            if not self.ok():
                raise EpisodeFailed(f'shutting down while waiting for {what or "the clock"}')
            now = self.now()  # and what has arrived since the last look
            if condition():
                return
            if now >= deadline and (what is None or time.monotonic() >= wall_floor):
                if what is None:
                    return
                raise EpisodeFailed(f'timed out after {timeout:.1f} s waiting for {what}')
            if now != last:
                last, moved = now, time.monotonic()
            elif time.monotonic() - moved > CLOCK_STALL:
                raise EpisodeFailed(f'the ROS clock stood still for {CLOCK_STALL:.0f} s (is /clock published?)')
            time.sleep(0.002 if now < deadline - 0.01 else 0.0005)

    def wait(self, future, timeout: float, what: str, server: str, watch=None):
        """A reply (goal acceptance, result, reset): a node slow to answer on a
        loaded host is not a dead one, so the wait lasts MIN_REPLY_WALL at least.
        ``watch()`` is called at every look while it waits."""
        def done() -> bool:
            if watch is not None:
                watch()
            return future.done()
        try:
            self.until(done, timeout, what, MIN_REPLY_WALL)
        except EpisodeFailed:
            self._answered.discard(server)
            raise
        return future.result()

    def answered(self, server: str, probe, what: str) -> None:
        """Once a server has answered a probe, its replies to us are not lost
        to discovery (snapbot_ros.ready); asked again after a wait on it failed
        (a restarted server is discovered anew)."""
        if server not in self._answered:
            try:
                self.until(Answered(probe), self.p['pose_timeout'], f'an answer from {what}', MIN_REPLY_WALL)
            except EpisodeFailed as e:
                raise Unanswered(str(e)) from None
            self._answered.add(server)

    def joints(self, timeout: float) -> np.ndarray:
        """The first joint state stamped after now: one from before a reset just
        done would start the lead-in where the last episode ended. After the
        sim's reset, stamped after the time its reply gives (this node's clock
        lags the sim's, so "after now" could take a state from just before the
        reset)."""
        if self._reset_at is not None:
            after = self._reset_at + 1e-6  # the stamps' float rounding; the sim's clock moves in 2 ms steps
        else:
            after = self.now()
        self._reset_at = None
        self.until(lambda: self._joints is not None and self._joints[0] > after, timeout,
                   'fresh /joint_states (is the driver or the sim running?)')
        return self._joints[1]

    def execute(self, times, positions, repeats: int, what: str, guard_tilt: float = math.inf) -> Executed:
        if not self.action.wait_for_server(timeout_sec=self.p['pose_timeout']):
            raise EpisodeFailed(f"action server {self.p['action']} is not available")
        self.answered('action', cancel_unknown_goal(self.action, ExecuteTrajectory),
                      f"action server {self.p['action']}")
        goal = ExecuteTrajectory.Goal(trajectory=trajectory_msg(self.table.names, times, positions),
                                      repeats=int(repeats))
        handle = self.wait(self.action.send_goal_async(goal), self.p['pose_timeout'], f'the {what} goal', 'action')
        if not handle.accepted:
            raise EpisodeFailed(f'{what} goal not accepted')
        duration = repeats * float(times[-1])
        since, caught = self.now(), []

        def tipping() -> None:   # the guard: a tilt past guard_tilt while it plays cancels the goal
            last = self.tilts.latest() if self.has_tilt else None
            if not caught and last is not None and last[0] >= since and last[1] > guard_tilt:
                caught.append(last[1])
                handle.cancel_goal_async()
        res = self.wait(handle.get_result_async(), duration + self.p['action_timeout_margin'],
                        f'the {what} result', 'action', watch=tipping).result
        started = seconds(res.start) if res.start.sec or res.start.nanosec else math.nan
        return Executed(bool(res.success), res.message, float(res.max_tracking_error), float(res.duration),
                        started, int(res.points_executed), caught[0] if caught else math.nan)

    def reset(self) -> None:
        mode = self.p['reset']
        if mode == 'sim':
            if not self.reset_client.wait_for_service(timeout_sec=self.p['pose_timeout']):
                raise EpisodeFailed(f"reset service {self.p['reset_service']} is not available")
            self.answered('reset', get_parameters_of(self.node, self.p['reset_service']),
                          f"the node of reset service {self.p['reset_service']}")
            res = self.wait(self.reset_client.call_async(ResetSim.Request()), self.p['pose_timeout'], 'the reset',
                            'reset')
            if not res.success:
                raise EpisodeFailed(f'reset refused: {res.message}')
            self._reset_at = seconds(res.stamp)
        elif mode == 'workspace':
            self.wait_in_workspace()

    def straighten(self) -> bool:
        """A robot leaning past start_tilt on its legs (held where the tilt guard
        caught it, or left so by a gait's last posture) moves them home, slowly
        (a lead-in's speed), before anyone is asked to right it: held as it
        is it would lean there, and be caught again, for ever."""
        last = self.tilts.latest(since=self.now() - FRESH) if self.has_tilt else None
        if last is None or last[1] <= self.p['start_tilt']:
            return False
        done = legs_home(self, self.table, self.p['lead_in_time'], self.p['settle_time'], self.p['pose_timeout'],
                         'straightening')
        self.node.get_logger().info(f'leaning {math.degrees(last[1]):.0f} deg: legs home '
                                    f'({"done" if done.ok else done.message}), now '
                                    f'{math.degrees((self.tilts.latest() or last)[1]):.0f} deg')
        return True

    def out_of_place(self) -> tuple[str | None, tuple[float, float] | None]:
        """Why no episode can start where the robot is now (an OPERATOR_TASKS
        key), or None and where it stands."""
        # A tilt first: a robot on its back shows the camera no discs (the
        # sim's IMU still says why; the markers' tilt is lost with them).
        tilt = self.tilts.latest(since=self.now() - FRESH) if self.has_tilt else None
        tilt = tilt[1] if tilt is not None else 0.0
        if tilt > self.p['fall_tilt']:
            return 'fallen', None
        if tilt > self.p['start_tilt']:
            return 'leaning', None
        # No pose of the last FRESH s may be one on its way: at 100x those are
        # 5 ms of wall time, and a robot in view was called out of view. Wait
        # for one as every wait does (MIN_WAIT_WALL of wall time at least).
        try:
            self.until(lambda: self.poses.latest(since=self.now() - FRESH) is not None, FRESH, 'a pose')
        except EpisodeFailed:
            return 'out_of_view', None
        _, x, y, _ = self.poses.latest()
        x0, x1, y0, y1 = self.p['workspace']
        return (None, (x, y)) if x0 <= x <= x1 and y0 <= y <= y1 else ('outside_workspace', None)

    def wait_in_workspace(self) -> None:
        """The operator carries the robot back: wait until it is seen inside
        the workspace, at rest (two poses 1 s apart within 5 mm) and upright
        (no tilt past start_tilt: one the guard held leaning needs righting),
        or the operator says it is done. Out of place for operator_after s,
        the operator is called, once, and then waited for however long they
        take: a person on their way is no failed episode. reset_timeout ends
        only a wait without a call (a robot in place never seen at rest).
        A robot leaning (straighten) has its legs moved home first, or, if
        the lean comes later (a tilt late, a posture that settles), when it
        is seen, once: held as it is, a robot carried back leans again."""
        straightened = self.straighten()
        start = self.now()
        deadline, last, call = start + self.p['reset_timeout'], None, None
        self.operator.confirmed.clear()
        while call is not None or self.now() < deadline:
            if self.operator.confirmed.is_set():
                return self.operator.over(call, 'confirmed', self.now() - start)
            why, here = self.out_of_place()
            if why == 'leaning' and not straightened:
                straightened = True
                self.straighten()
                continue
            if here is not None and last is not None and math.hypot(here[0] - last[0], here[1] - last[1]) < 0.005:
                return self.operator.over(call, 'seen back in place', self.now() - start)
            last = here
            if why and call is None and self.now() - start >= self.p['operator_after']:
                call = why
                self.operator.call(why)
            self.sleep(1.0 if here is not None else 0.25)
        raise EpisodeFailed(f"the robot was not seen upright and at rest inside the workspace "
                            f"{self.p['workspace']} within {self.p['reset_timeout']} s")


class Operator:
    """The person at the robot: called on snapbot/operator (latched, once a
    call), answered on snapbot/operator_done."""

    def __init__(self, node: Node):
        self.node, self.confirmed, self.open = node, threading.Event(), False
        self.pub = node.create_publisher(OperatorCall, OPERATOR_TOPIC, OPERATOR_QOS)
        # Its own group: answered while an episode's coroutine waits on its thread.
        node.create_service(Trigger, 'snapbot/operator_done', self.on_done, callback_group=ReentrantCallbackGroup())

    def call(self, reason: str) -> None:
        self.open = True
        task = OPERATOR_TASKS[reason]
        self.node.get_logger().warning(f'operator needed ({reason}): {task}; then wait, or confirm: '
                                       'ros2 service call /snapbot/operator_done std_srvs/srv/Trigger')
        self.pub.publish(OperatorCall(stamp=self.node.get_clock().now().to_msg(), needed=True, reason=reason,
                                      source='reward', what_to_do=task))

    def over(self, reason: str | None, how: str, waited: float) -> None:
        self.open = False
        if reason is None:
            return
        self.node.get_logger().info(f'operator call ({reason}) over after {waited:.0f} s: {how}')
        self.pub.publish(OperatorCall(stamp=self.node.get_clock().now().to_msg(), needed=False, reason=reason,
                                      source='reward', how=how, waited=float(waited)))

    def on_done(self, _request, response):
        response.success = self.open
        response.message = ('going on' if self.open else
                            'no call is open: the reward node is not waiting for the robot')
        if self.open:
            self.confirmed.set()
        return response


class RewardNode(Node):
    def __init__(self):
        super().__init__('reward')
        # Read where used (self.p['name']); the episode's limits are rebuilt on a change.
        self.p = ParameterSettings(self, RewardSettings, self.on_settings)
        self.table = load_joint_table()
        self.profiles = load_reward_profiles()
        self.io = GraphIO(self, self.p, self.table)
        # Under use_sim_time the sim says when each goal started in the poses'
        # clock: the lead-in and the episode go as one goal (EpisodeRunner).
        self.one_goal = bool(self.get_parameter('use_sim_time').value)
        self.runner = EpisodeRunner(self.io, self.table, self.episode_settings(self.p.value))
        self.episodes, self.busy = 0, threading.Lock()
        self.unanswered = 0          # episodes in a row failed by a server that does not answer
        self.exit_code = 0           # node_main's, when this node stops itself
        self.last_timing: dict | None = None   # wall s by stage of the episode just run
        self.reward_pub = self.create_publisher(Float64, 'dlpg/reward', 10)
        self.episode_pub = self.create_publisher(EpisodeResult, 'dlpg/episode', 10)
        # A group of its own: rclpy holds a callback's group until its coroutine
        # returns, and what the episode waits on is served in the default group.
        # Reentrant: a second request waits for the busy lock, as before.
        self.create_service(RunEpisode, 'dlpg/run_episode', self.run_episode,
                            callback_group=ReentrantCallbackGroup())

    def episode_settings(self, p: RewardSettings):
        return replace(p.episode_settings(), one_goal=self.one_goal)

    def on_settings(self, _old: RewardSettings, new: RewardSettings) -> None:
        self.runner.s = self.episode_settings(new)  # from the next episode on

    async def run_episode(self, request, response):
        """A coroutine: the episode runs in a worker thread and this callback
        awaits its future, so the node's one executor goes on serving what the
        episode waits on (poses, joints, /clock, the action, the reset)."""
        return await in_thread(self, lambda: self.serve(request, response), 'episode')

    def serve(self, request, response):
        # Episodes queue up: one robot, one episode at a time (a restarted
        # learner may ask while its predecessor's last episode still runs).
        if not self.busy.acquire(timeout=self.p['reset_timeout']):
            response.success, response.message = False, 'an episode is already running'
            return response
        start = time.perf_counter()
        try:
            response.result = self.episode(request)
            response.success = response.result.valid
            response.message = response.result.message
            self.unanswered = 0
        except EpisodeFailed as e:
            self.unanswered = self.unanswered + 1 if isinstance(e, Unanswered) else 0
            response.success, response.message = False, explain(str(e))
            response.result = EpisodeResult(context=request.context, valid=False, outcome='invalid',
                                            reward_profile=request.reward_profile, message=response.message)
            # On /dlpg/episode too (not /dlpg/reward: nothing was scored), so that
            # whoever watches the episodes, or waits for the one they asked for,
            # sees why it failed instead of nothing.
            if not request.walk_back:
                self.episode_pub.publish(response.result)
            self.get_logger().warning(f'{"walk-back step" if request.walk_back else "episode"} failed: '
                                      f'{response.message}')
            if self.unanswered >= CUT_OFF_EPISODES:
                self.cut_off(e)
        finally:
            self.busy.release()
        if self.last_timing is not None:
            # Where the wall time went (scripts/bench.sh bench_graph reads this line).
            self.get_logger().debug('timing ' + json.dumps(
                {**self.last_timing, 'service': time.perf_counter() - start}))
            self.last_timing = None
        return response

    def cut_off(self, e: EpisodeFailed) -> None:
        """Stop, with the cause: a graph this node cannot reach trains nothing."""
        self.get_logger().error(
            f'cut off: {CUT_OFF_EPISODES} episodes in a row, {e}, though it is on the graph. A process '
            f'that stood still (suspended, stopped) for longer than the DDS lease ({LEASE}, scripts/fastdds.xml) '
            'is not matched again when it comes back: stopping. Restart the graph; a training resumes '
            'with scripts/train_sim.sh --resume RUN_DIR')
        self.exit_code = 3
        self.context.try_shutdown()

    def episode(self, req) -> EpisodeResult:
        """Checks everything before anything moves, then runs and publishes one episode."""
        profile_name = req.reward_profile or self.p['default_profile']
        if profile_name not in self.profiles:
            raise EpisodeFailed(f'unknown reward profile {profile_name!r}; known: {sorted(self.profiles)}')
        profile = self.profiles[profile_name]
        if req.context not in profile.alpha:
            raise EpisodeFailed(f'unknown context {req.context!r}; expected one of {sorted(profile.alpha)}')
        try:
            plan = plan_from_msg(req.trajectory, req.repeats, self.table)
        except TrajectoryError as e:
            raise EpisodeFailed(f'refused: {e}') from None
        first = plan.repeat_index == 0  # one cycle, in joint-table order
        if req.skip_reset:
            # From where it stands (a walk-back step, deploy): a robot a gait left
            # leaning on its legs' last posture stands up first; still leaning, the
            # runner refuses. Without it, walk-backs were refused for a 16-22 deg
            # lean and the operator called for a robot that was standing.
            self.io.straighten()
        run = self.runner.run(profile, req.context, plan.times[first], plan.positions[first],
                              req.repeats, skip_reset=req.skip_reset)
        self.last_timing = run.timing
        s = run.score
        what = f'walk-back step {req.context}'
        if not req.walk_back:   # a walk-back step is no episode: on neither topic, and not counted
            self.episodes += 1
            what = f'episode {self.episodes} {req.context}'
        msg = self.result_msg(req.context, profile_name, run, self.episodes if not req.walk_back else 0)
        if not req.walk_back:
            self.reward_pub.publish(Float64(data=float(s.reward.total)))
            self.episode_pub.publish(msg)
        self.get_logger().info(
            f'{what}: {s.outcome} reward {s.reward.total:.1f} '
            f'(d_fwd {1000 * s.measurement.d_fwd:.0f} mm, turn {math.degrees(s.measurement.heading_change):.0f} deg)'
            + (f': {s.message}' if s.message else ''))
        return msg

    def result_msg(self, context, profile, run, episode_id: int) -> EpisodeResult:
        s = run.score
        r, m = s.reward, s.measurement
        return EpisodeResult(
            episode_id=episode_id, context=context, reward_profile=profile,
            reward=r.total, r_fwd=r.r_fwd, r_rot=r.r_rot, r_mov=r.r_mov, r_track=r.r_track,
            d_fwd=m.d_fwd, d_total=m.d_total, heading_change=m.heading_change,
            tracking_error=m.tracking_error, duration=run.executed.duration,
            start_pose=floor_pose_msg(*s.start, stamp=stamp_or_none(s.stamps[0])),
            end_pose=floor_pose_msg(*s.end, stamp=stamp_or_none(s.stamps[1])),
            outcome=s.outcome, max_tilt=s.max_tilt, truncated=s.truncated,
            valid=s.valid, message=s.message)


def main():
    run_node(RewardNode)


if __name__ == '__main__':
    main()
