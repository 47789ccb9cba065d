"""Test double: the ExecuteTrajectory action over an ideal, kinematic trajectory player.

It runs the real shared action server and goal validation; only the robot is
replaced, by joints that are exactly where they were commanded. Used to test
the action's contract without MuJoCo or a servo bus.
"""
import time

import numpy as np
from rclpy.node import Node

from snapbot_description import ExecutionResult, Progress, load_joint_table
from snapbot_ros.node_main import run_node
from snapbot_ros.trajectory_server import TrajectoryActionServer


class IdealExecutor:
    def __init__(self, table, time_scale: float):
        self.q = table.home.copy()
        self.n = len(table)
        self.time_scale = time_scale  # 0.1: ten times faster than real time

    def joint_state(self):
        return self.q.copy(), np.zeros(self.n)

    def execute(self, plan, feedback, should_cancel):
        start = time.monotonic()
        for i, (t, q) in enumerate(zip(plan.times, plan.positions)):
            if should_cancel():
                return ExecutionResult(False, 'canceled', 0.0, np.zeros(self.n),
                                       time.monotonic() - start, i, canceled=True)
            time.sleep(max(0.0, start + t * self.time_scale - time.monotonic()))
            self.q = q.copy()
            feedback(Progress((i + 1) / len(plan), int(plan.repeat_index[i]), float(t), 0.0))
        return ExecutionResult(True, '', 0.0, np.zeros(self.n), plan.duration, len(plan))


class IdealTrajectoryNode(Node):
    def __init__(self):
        super().__init__('ideal_trajectory')
        scale = self.declare_parameter('time_scale', 0.1).value
        table = load_joint_table()
        self.server = TrajectoryActionServer(self, IdealExecutor(table, scale), table)


def main():
    run_node(IdealTrajectoryNode, threads=2)


if __name__ == '__main__':
    main()
