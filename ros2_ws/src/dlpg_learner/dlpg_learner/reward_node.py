"""reward_node: runs one episode per /dlpg/run_episode call and scores it.

Reset (sim service, or wait for the robot in the workspace), move to the
trajectory's first point, play it through /snapbot/execute_trajectory while
recording poses, then score it with the named profile (config/
reward_profiles.yaml), publish /dlpg/reward and /dlpg/episode, and answer.
Parameters: config/reward_node.yaml. The episode logic is in episode.py.
"""
import math
import threading
import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from snapbot_interfaces.action import ExecuteTrajectory
from snapbot_interfaces.msg import EpisodeResult
from snapbot_interfaces.srv import RunEpisode
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from dlpg_learner.episode import PoseTrack, lead_in, score_episode
from dlpg_learner.rewards import load_reward_profiles
from snapbot_description import TrajectoryError, load_joint_table
from snapbot_description.floor_pose import floor_pose, floor_pose_msg
from snapbot_description.node_main import run_node
from snapbot_description.params import node_defaults
from snapbot_description.trajectory_server import SafeActionClient, plan_from_msg, trajectory_msg


class EpisodeFailed(Exception):
    pass


def stamp_s(stamp) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


class RewardNode(Node):
    def __init__(self):
        super().__init__('reward')
        defaults = node_defaults('dlpg_learner', 'reward_node.yaml')
        self.p = {k: self.declare_parameter(k, v).value for k, v in defaults.items()}
        if self.p['reset'] not in ('sim', 'workspace', 'none'):
            raise ValueError(f"reset must be 'sim', 'workspace' or 'none', got {self.p['reset']!r}")
        self.table = load_joint_table()
        self.profiles = load_reward_profiles()
        if self.p['default_profile'] not in self.profiles:
            raise ValueError(f"unknown default_profile {self.p['default_profile']!r}")
        self.track, self.joints = PoseTrack(), None
        self.episodes, self.busy = 0, threading.Lock()
        # The service callback blocks for a whole episode. What it waits on
        # (poses, joints, the action, the reset) lives on a second node with
        # its own single-threaded executor and thread: a multi-threaded
        # executor spun at a full core beside the blocked callback and
        # delivered fresh poses late.
        self.io = Node('reward_io', context=self.context)
        # Deep: the fast sim sends a whole episode's path in a burst.
        self.io.create_subscription(PoseStamped, self.p['pose_topic'], self.on_pose, 1000)
        self.io.create_subscription(JointState, 'joint_states', self.on_joints, 10)
        self.action = SafeActionClient(self.io, ExecuteTrajectory, self.p['action'])
        self.reset_client = self.io.create_client(Trigger, self.p['reset_service'])
        self.io_executor = SingleThreadedExecutor(context=self.context)
        self.io_executor.add_node(self.io)
        self.io_thread = threading.Thread(target=self.io_executor.spin, name='reward_io', daemon=True)
        self.io_thread.start()
        self.reward_pub = self.create_publisher(Float64, 'dlpg/reward', 10)
        self.episode_pub = self.create_publisher(EpisodeResult, 'dlpg/episode', 10)
        self.create_service(RunEpisode, 'dlpg/run_episode', self.run_episode)

    def shutdown(self):
        self.io_executor.shutdown(timeout_sec=2.0)
        self.io.destroy_node()

    def on_pose(self, msg: PoseStamped):
        self.track.add(stamp_s(msg.header.stamp), *floor_pose(msg))

    def on_joints(self, msg: JointState):
        if list(msg.name) == list(self.table.names):
            self.joints = np.array(msg.position)

    # --- the service ------------------------------------------------------
    def run_episode(self, request, response):
        # Episodes queue up: one robot, one episode at a time (a restarted
        # learner may ask while its predecessor's last episode still runs).
        if not self.busy.acquire(timeout=self.p['reset_timeout']):
            response.success, response.message = False, 'an episode is already running'
            return response
        try:
            response.result = self.episode(request)
            response.success = response.result.valid
            response.message = response.result.message
        except EpisodeFailed as e:
            response.success, response.message = False, str(e)
            response.result = EpisodeResult(context=request.context, valid=False, message=str(e))
            self.get_logger().warning(f'episode failed: {e}')
        finally:
            self.busy.release()
        return response

    def episode(self, req) -> EpisodeResult:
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
        self.reset()
        self.execute(self.lead_in_goal(plan.positions[0]), 'lead-in')
        start = self.fresh_pose(time.time())
        self.track.clear()
        self.track.add(*start)
        ok, result = self.execute(ExecuteTrajectory.Goal(trajectory=req.trajectory, repeats=req.repeats),
                                  'episode', raise_on_failure=False)
        time.sleep(self.p['settle_time'])
        try:
            self.fresh_pose(time.time())
        except EpisodeFailed:
            pass  # scored below as invalid (too few poses / gap)
        score = score_episode(profile, req.context, self.track.array(), result.max_tracking_error,
                              ok, result.message, self.p['min_poses'], self.p['max_pose_gap'])
        self.episodes += 1
        msg = self.result_msg(req.context, profile_name, score, result)
        self.reward_pub.publish(Float64(data=float(score.reward.total)))
        self.episode_pub.publish(msg)
        self.get_logger().info(
            f'episode {self.episodes} {req.context}: reward {score.reward.total:.1f} '
            f'(d_fwd {1000 * score.measurement.d_fwd:.0f} mm, '
            f'turn {math.degrees(score.measurement.heading_change):.0f} deg)'
            + ('' if score.valid else f' INVALID: {score.message}'))
        return msg

    # --- steps ------------------------------------------------------------
    def reset(self):
        mode = self.p['reset']
        if mode == 'sim':
            if not self.reset_client.wait_for_service(timeout_sec=self.p['pose_timeout']):
                raise EpisodeFailed(f"reset service {self.p['reset_service']} is not available")
            res = self.wait(self.reset_client.call_async(Trigger.Request()), self.p['pose_timeout'], 'reset')
            if not res.success:
                raise EpisodeFailed(f'reset refused: {res.message}')
        elif mode == 'workspace':
            # The operator carries the robot back: wait until it is seen inside
            # the workspace and at rest (two poses 1 s apart within 5 mm).
            x0, x1, y0, y1 = self.p['workspace']
            deadline, last = time.time() + self.p['reset_timeout'], None
            self.get_logger().info('waiting for the robot inside the workspace')
            while time.time() < deadline:
                try:
                    _, x, y, _ = self.fresh_pose(time.time(), max(0.1, deadline - time.time()))
                except EpisodeFailed:
                    break
                inside = x0 <= x <= x1 and y0 <= y <= y1
                if inside and last is not None and math.hypot(x - last[0], y - last[1]) < 0.005:
                    return
                last = (x, y) if inside else None
                time.sleep(1.0)
            raise EpisodeFailed(f"the robot was not seen at rest inside the workspace "
                                f"{self.p['workspace']} within {self.p['reset_timeout']} s")

    def lead_in_goal(self, first) -> ExecuteTrajectory.Goal:
        deadline = time.time() + self.p['pose_timeout']
        while self.joints is None and time.time() < deadline:
            time.sleep(0.02)
        if self.joints is None:
            raise EpisodeFailed('no /joint_states: is the driver or the sim running?')
        # From where the joints are, clipped: a joint pressed a hair past its
        # limit must not make the executor refuse the whole lead-in.
        t, q = lead_in(self.table.clip(self.joints), first, self.table.velocity, self.p['lead_in_time'])
        return ExecuteTrajectory.Goal(trajectory=trajectory_msg(self.table.names, t, q), repeats=1)

    def execute(self, goal, what: str, raise_on_failure: bool = True):
        if not self.action.wait_for_server(timeout_sec=self.p['pose_timeout']):
            raise EpisodeFailed(f"action server {self.p['action']} is not available")
        points = goal.trajectory.points
        duration = goal.repeats * (stamp_s(points[-1].time_from_start) if points else 0.0)
        handle = self.wait(self.action.send_goal_async(goal), self.p['pose_timeout'], f'{what} goal')
        if not handle.accepted:
            raise EpisodeFailed(f'{what} goal not accepted')
        res = self.wait(handle.get_result_async(), duration + self.p['action_timeout_margin'],
                        f'{what} result')
        ok = bool(res.result.success)
        if not ok and raise_on_failure:
            raise EpisodeFailed(f'{what} failed: {res.result.message}')
        return ok, res.result

    def fresh_pose(self, after: float, timeout: float | None = None):
        """The first pose stamped after `after` (wall-clock s)."""
        start = time.time()
        deadline = start + (self.p['pose_timeout'] if timeout is None else timeout)
        while time.time() < deadline and self.context.ok():
            latest = self.track.latest()
            if latest is not None and latest[0] > after:
                return latest
            time.sleep(0.01)
        raise EpisodeFailed(f"no pose on {self.p['pose_topic']} for {deadline - start:.1f} s")

    def wait(self, future, timeout: float, what: str):
        done = threading.Event()
        future.add_done_callback(lambda _f: done.set())
        deadline = time.time() + timeout
        while not done.wait(0.1):  # in steps: a shutdown must not wait out an episode
            if not self.context.ok():
                raise EpisodeFailed(f'shutting down while waiting for the {what}')
            if time.time() > deadline:
                raise EpisodeFailed(f'timed out after {timeout:.0f} s waiting for the {what}')
        return future.result()

    def result_msg(self, context, profile, score, result) -> EpisodeResult:
        r, m = score.reward, score.measurement
        return EpisodeResult(
            episode_id=self.episodes, context=context, reward_profile=profile,
            reward=r.total, r_fwd=r.r_fwd, r_rot=r.r_rot, r_mov=r.r_mov, r_track=r.r_track,
            d_fwd=m.d_fwd, d_total=m.d_total, heading_change=m.heading_change,
            tracking_error=m.tracking_error, duration=float(result.duration),
            start_pose=floor_pose_msg(*score.start), end_pose=floor_pose_msg(*score.end),
            valid=score.valid, message=score.message)


def main():
    run_node(RewardNode)


if __name__ == '__main__':
    main()
