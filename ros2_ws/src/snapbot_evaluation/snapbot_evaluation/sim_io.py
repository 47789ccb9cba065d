"""EpisodeIO on an in-process SnapbotSim, ROS-free: the evaluator's robot.

The same EpisodeRunner as the reward node's, on the simulator directly:
sim time as the clock, the ground-truth pose only where the ceiling camera
could see the markers (as the sim node publishes it), the physics tilt.
Episodes are deterministic for a given sim and seed.
"""
from __future__ import annotations

import math

import numpy as np

from snapbot_description import TrajectoryError, make_plan
from snapbot_episode.episode import EpisodeFailed, Executed, Track


class SimIO:
    has_tilt = True

    def __init__(self, sim, pose_rate: float = 30.0, reset_pose=(0.0, 0.0, 0.0)):
        self.sim, self.period, self.reset_pose = sim, 1.0 / pose_rate, tuple(reset_pose)
        self.poses, self.tilts = Track(4), Track(2)
        self._offset = 0.0  # sim time restarts at every reset; this clock does not

    def now(self) -> float:
        return self._offset + self.sim.time

    def ok(self) -> bool:
        return True

    def _sample(self, stamp: float, pose, tilt: float, visible: bool) -> None:
        self.tilts.add(stamp, tilt)
        if visible:
            self.poses.add(stamp, *pose)

    def _sample_now(self) -> None:
        self._sample(self.now(), self.sim.body_pose(), self.sim.tilt(), self.sim.markers_visible())

    def sleep(self, seconds: float) -> None:
        """Physics runs on, servos holding their goals, sampled at the pose rate."""
        end = self.now() + max(0.0, seconds)
        dt = self.sim.model.opt.timestep
        while self.now() < end - 1e-9:
            step = min(self.period, end - self.now())
            self.sim.step(max(1, int(round(step / dt))))
            self._sample_now()

    def until(self, condition, timeout: float, what: str) -> None:
        end = self.now() + timeout
        while not condition():
            if self.now() >= end:
                raise EpisodeFailed(f'timed out after {timeout:.1f} s waiting for {what}')
            self.sleep(min(self.period, max(1e-3, end - self.now())))

    def reset(self) -> None:
        self._offset = self.now()
        self.sim.reset(*self.reset_pose)
        self._sample_now()

    def joints(self, timeout: float) -> np.ndarray:
        return self.sim.joint_state()[0]

    def execute(self, times, positions, repeats: int, what: str, guard_tilt: float = math.inf) -> Executed:
        try:
            plan = make_plan(self.sim.table.names, times, positions, repeats, self.sim.table)
        except TrajectoryError as e:
            raise EpisodeFailed(f'{what} refused: {e}') from None
        t0 = self.now()
        caught = []

        def tipping() -> bool:   # polled each control period; the sim then holds where it is
            tilt = self.sim.tilt()
            if tilt > guard_tilt:
                caught.append(tilt)
            return bool(caught)
        res = self.sim.execute(plan, should_cancel=tipping if math.isfinite(guard_tilt) else None)
        run = self.sim.last_run
        for t, pose, tilt, seen in zip(run.times, run.pose, run.tilt, run.visible):
            self._sample(t0 + t, (pose[0], pose[1], np.angle(np.exp(1j * pose[2]))), tilt, seen)
        return Executed(res.success, res.message, res.max_tracking_error, res.duration, t0, res.points_executed,
                        caught[0] if caught else math.nan)
