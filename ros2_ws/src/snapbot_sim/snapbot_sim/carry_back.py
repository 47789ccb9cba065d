"""The operator of a training on the robot, played by the sim (ROS-free).

On the robot, the reward node's `workspace` reset waits for a person to carry
the robot back inside the camera's workspace, after a fall too. `CarryBack`
does that in the sim: a robot that has fallen (tilted past `tilt`) or left
`area`, once at rest for `rest_time` s of sim time, is put back on its feet
at `home`, its joints where its servos hold them (what a person carrying a
powered robot does). At rest means the torso still and no new servo goal
for `rest_time`: a robot whose driver plays a lead-in or an episode is never
picked up, so an episode's start and end poses are never a put-back.
With ``on_call`` it comes only while ``called`` (sim_node: while the reward
node's OperatorCall is open), as a person does: between the learner's
walk-back steps, sim time runs on for as long as a reply takes on the wall
clock, and an operator that came by itself took a robot that was walking
itself back (144 carry-backs in 1046 episodes).
Register it as an observer: sim.add_observer(0.25, carry).
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from snapbot_sim.simulator import SnapbotSim


class CarryBack:
    def __init__(self, area: Sequence[float], tilt: float, rest_time: float = 1.0,
                 rest_speed: float = 0.01, home: Sequence[float] = (0.0, 0.0, 0.0), on_call: bool = False):
        x0, x1, y0, y1 = (float(v) for v in area)
        if not (x0 < x1 and y0 < y1 and all(map(math.isfinite, (x0, x1, y0, y1)))):
            raise ValueError(f'operator_area must be [xmin, xmax, ymin, ymax] with min < max, got {list(area)}')
        if not (0 < tilt < math.pi):
            raise ValueError(f'operator_tilt must lie in (0, pi) rad, got {tilt}')
        if not (x0 <= home[0] <= x1 and y0 <= home[1] <= y1):
            raise ValueError('the put-back pose must lie inside operator_area')
        self.area, self.tilt, self.rest_time, self.rest_speed = (x0, x1, y0, y1), float(tilt), rest_time, rest_speed
        self.home = tuple(float(v) for v in home)
        self.carried = 0          # how many times the robot was put back
        self.on_call, self.called = on_call, False
        self._resting_since: float | None = None
        self._goal: np.ndarray | None = None

    def needs_carrying(self, sim: SnapbotSim) -> bool:
        x, y, _ = sim.body_pose()
        x0, x1, y0, y1 = self.area
        return sim.tilt() > self.tilt or not (x0 <= x <= x1 and y0 <= y <= y1)

    def __call__(self, sim: SnapbotSim) -> None:
        if sim.running or (self.on_call and not self.called):  # never under a goal the sim itself plays
            return
        speed, turn = sim.body_speed()
        goal, self._goal = self._goal, sim.goal
        driven = goal is None or not np.array_equal(goal, self._goal)
        if driven or not self.needs_carrying(sim) or speed > self.rest_speed or turn > 10 * self.rest_speed:
            self._resting_since = None
            return
        if self._resting_since is None:
            self._resting_since = sim.clock
        elif sim.clock - self._resting_since >= self.rest_time - 1e-9:
            sim.reset(*self.home, q=sim.goal)
            self.carried += 1
            self._resting_since = None
