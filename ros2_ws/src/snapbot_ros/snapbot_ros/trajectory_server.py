"""The /snapbot/execute_trajectory action server, one for the driver and the sim.

The node that owns a trajectory player (servo bus or MuJoCo) only constructs this. It
accepts every goal and then refuses a bad one by aborting it with the reason in
the result message, because a rejected goal tells the client nothing but
"rejected". One goal runs at a time; a second one is refused, not queued, and
never preempts a motion in progress.
"""
from __future__ import annotations

import math
import threading
from dataclasses import replace

from builtin_interfaces.msg import Time
from rclpy.action import ActionClient, ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from snapbot_interfaces.action import ExecuteTrajectory
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from snapbot_description.joints import JointTable
from snapbot_description.trajectory import (
    ExecutionResult,
    Plan,
    Progress,
    TrajectoryError,
    TrajectoryPlayer,
    make_plan,
)
from snapbot_ros.node_main import in_thread
from snapbot_ros.stamps import duration_msg, seconds, time_msg


def trajectory_msg(joint_names, times, positions) -> JointTrajectory:
    """A JointTrajectory from names, times (s) and positions (points x joints, rad)."""
    msg = JointTrajectory(joint_names=list(joint_names))
    for t, q in zip(times, positions):
        msg.points.append(JointTrajectoryPoint(positions=[float(v) for v in q], time_from_start=duration_msg(t)))
    return msg


def plan_from_msg(trajectory: JointTrajectory, repeats: int, table: JointTable) -> Plan:
    """Validate a JointTrajectory message into a Plan (raises TrajectoryError)."""
    times = [seconds(p.time_from_start) for p in trajectory.points]
    positions = [list(p.positions) for p in trajectory.points]
    return make_plan(list(trajectory.joint_names), times, positions, repeats, table)


def result_msg(result: ExecutionResult, table: JointTable, called: float = math.nan) -> ExecuteTrajectory.Result:
    """The action's result; its start is the player's, else `called` (s, when execute() was called)."""
    start = result.started if math.isfinite(result.started) else called
    return ExecuteTrajectory.Result(
        success=bool(result.success),
        message=result.message,
        max_tracking_error=float(result.max_tracking_error),
        joint_names=list(table.names),
        joint_tracking_errors=[float(e) for e in result.joint_tracking_errors],
        duration=float(result.duration),
        points_executed=int(result.points_executed),
        start=time_msg(start) if math.isfinite(start) else Time(),
    )


class TrajectoryActionServer:
    """ExecuteTrajectory on top of any TrajectoryPlayer."""

    def __init__(self, node: Node, player: TrajectoryPlayer, table: JointTable,
                 action_name: str = 'snapbot/execute_trajectory', callback_group=None,
                 player_clock: bool = True, own_thread: bool = False):
        """player_clock: whether the player's ExecutionResult.started is in
        this node's ROS time; if not (or it is not known), the result's start is
        when execute() was called. own_thread: each goal runs in a thread of its
        own, awaited by the execute callback, so that a node on a
        single-threaded executor goes on serving everything else meanwhile."""
        self._player_clock = player_clock
        self._node = node
        self._player = player
        self._table = table
        self._busy = threading.Lock()
        self._server = ActionServer(
            node, ExecuteTrajectory, action_name,
            execute_callback=self._execute_in_thread if own_thread else self._execute,
            goal_callback=lambda _goal: GoalResponse.ACCEPT,
            cancel_callback=lambda _handle: CancelResponse.ACCEPT,
            callback_group=callback_group or ReentrantCallbackGroup())

    def destroy(self) -> None:
        self._server.destroy()

    def _refuse(self, goal_handle, reason: str) -> ExecuteTrajectory.Result:
        self._node.get_logger().warning(f'goal refused: {reason}')
        goal_handle.abort()
        return ExecuteTrajectory.Result(success=False, message=f'refused: {reason}',
                                        joint_names=list(self._table.names))

    async def _execute_in_thread(self, goal_handle) -> ExecuteTrajectory.Result:
        return await in_thread(self._node, lambda: self._execute(goal_handle), 'goal')

    def _execute(self, goal_handle) -> ExecuteTrajectory.Result:
        goal = goal_handle.request
        try:
            plan = plan_from_msg(goal.trajectory, goal.repeats, self._table)
        except TrajectoryError as e:
            return self._refuse(goal_handle, str(e))
        if not self._busy.acquire(blocking=False):
            return self._refuse(goal_handle, 'another trajectory is executing')
        try:
            self._node.get_logger().info(
                f'executing {len(plan)} commands over {plan.duration:.2f} s ({plan.repeats} repeats)')

            def feedback(p: Progress) -> None:
                goal_handle.publish_feedback(ExecuteTrajectory.Feedback(
                    progress=float(p.progress), repeat_index=int(p.repeat_index),
                    elapsed=float(p.elapsed), max_tracking_error=float(p.max_tracking_error)))

            called = self._node.get_clock().now().nanoseconds * 1e-9
            result = self._player.execute(plan, feedback, lambda: goal_handle.is_cancel_requested)
            if not self._player_clock:
                result = replace(result, started=math.nan)
        except Exception as e:  # a player's fault must end the goal, not hang it
            self._node.get_logger().error(f'trajectory player fault: {e!r}')
            goal_handle.abort()
            return ExecuteTrajectory.Result(success=False, message=f'trajectory player fault: {e}',
                                            joint_names=list(self._table.names))
        finally:
            self._busy.release()
        if result.canceled and goal_handle.is_cancel_requested:
            goal_handle.canceled()
        elif result.success:
            goal_handle.succeed()
        else:
            self._node.get_logger().error(f'trajectory failed: {result.message}')
            goal_handle.abort()
        return result_msg(result, self._table, called)


class SafeActionClient(ActionClient):
    """ActionClient without rclpy's lost-response race (ros2/rclpy#1123).

    Sending from a thread other than the executor's can let the server's
    response be taken before the request's sequence number is registered;
    the client then logs "Ignoring unexpected goal response" and the future
    never completes (the goal may still run). Registering and taking under
    one lock closes the window, as the upstream fix does.
    """

    def __init__(self, *args, **kwargs):
        self._race_lock = threading.RLock()
        super().__init__(*args, **kwargs)

    def take_data(self):
        with self._race_lock:
            return super().take_data()

    def send_goal_async(self, *args, **kwargs):
        with self._race_lock:
            return super().send_goal_async(*args, **kwargs)

    def _cancel_goal_async(self, *args, **kwargs):
        with self._race_lock:
            return super()._cancel_goal_async(*args, **kwargs)

    def _get_result_async(self, *args, **kwargs):
        with self._race_lock:
            return super()._get_result_async(*args, **kwargs)
