"""Snapbot in MuJoCo, in time: the plant (plant.py) run as the world goes on,
the stand-in for the servos and the ceiling camera. ROS-free.

`SnapbotSim` plays a validated `Plan` open loop, like the driver does on the
real robot, so it implements `snapbot_description.TrajectoryPlayer`. Around
the plant's physics it adds what a world in time needs (`PacingSettings`):

    * pacing: sim time held to `real_time_factor` x the wall clock;
    * idle: between goals the world goes on, servos holding, at
      `idle_time_factor` once `idle_fast_time` has passed;
    * rest hold: a robot at rest between goals is held exactly, so that how
      long it stood before a goal changes nothing in it;
    * observers: callbacks every period of sim time (poses, joints, frames),
      on a grid that restarts at every goal;
    * `clock`: sim time that never goes back, what /clock publishes.

Threads: as the plant's; pacing waits without holding `self.lock`.
"""
from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from snapbot_description import ExecutionResult, JointTable, Plan, Progress
from snapbot_sim.plant import CameraModel, SnapbotPlant, build_model, scene_xml  # noqa: F401 (re-exported)
from snapbot_sim.settings import SimConfig

#: s of wall time between feedback calls of execute().
FEEDBACK_PERIOD = 0.05
#: s of sim time at most between checks for a cancel while a goal plays (its control period).
CANCEL_PERIOD = 0.05
#: Physics steps between checks of whether the idle robot is at rest (rest_hold).
REST_CHECK = 10
#: s of physics at most that reset() goes on after settle_time for the robot to come to rest.
REST_SETTLE_MAX = 2.0
#: s of sim time between looks at the floor under the torso (friction_patch).
FLOOR_PERIOD = 0.05


@dataclass(frozen=True)
class RunTrack:
    """What the last execute() did, sampled once per command interval.

    Row i is taken just before command i + 1 is sent (the last row one
    interval after the last command): `commanded` is command i as the goal
    asked for it, `measured` the joint positions then.
    """

    times: np.ndarray      # (N,) s from the start of the run
    commanded: np.ndarray  # (N, J) rad
    measured: np.ndarray   # (N, J) rad
    pose: np.ndarray       # (N, 3) x m, y m, yaw rad (unwrapped)
    start_pose: np.ndarray  # (3,) pose when the run began
    tilt: np.ndarray       # (N,) rad, torso up axis from the vertical (SnapbotSim.tilt)
    visible: np.ndarray    # (N,) bool, the camera could see both markers (markers_visible)


class _Pacer:
    """Holds sim time to `factor` x the wall clock (0: no pacing).

    Behind by more than MAX_LAG of wall time (the CPU could not keep up, or
    the physics stood still between goals), it starts afresh from now rather
    than racing to catch up. A new factor starts afresh too. A restart from
    another thread cuts a wait short: the idle world at real time sleeps up
    to a chunk (50 ms) at a time, and a reset or a goal's end, after which
    someone waits on the fast world, must not wait for that sleep."""

    MAX_LAG = 0.05

    def __init__(self, factor: float, name: str = 'real_time_factor'):
        self.name = name
        self.factor = self._checked(factor)
        self._wall = self._sim = None
        self._restarted = threading.Event()

    def _checked(self, factor: float) -> float:
        if not (math.isfinite(factor) and factor >= 0):
            raise ValueError(f'{self.name} must be a finite number >= 0, got {factor}')
        return float(factor)

    def restart(self) -> None:
        self._wall = None
        self._restarted.set()

    def set_factor(self, factor: float) -> None:
        factor = self._checked(factor)
        if factor != self.factor:
            self.factor = factor
            self.restart()

    def wait(self, sim_time: float) -> None:
        self._restarted.clear()  # first: a restart from here on ends the sleep below
        wall, factor = self._wall, self.factor
        if factor <= 0:
            return
        now = time.monotonic()
        if wall is None:
            self._wall, self._sim = now, sim_time
            return
        ahead = wall + (sim_time - self._sim) / factor - now
        if ahead < -self.MAX_LAG:
            self._wall, self._sim = now, sim_time
        elif ahead > 2e-4:
            self._restarted.wait(ahead)


@dataclass
class _Observer:
    period: float
    callback: Callable[['SnapbotSim'], None]
    next_time: float = 0.0


class SnapbotSim(SnapbotPlant):
    """The plant in time: paced, idling, holding at rest, observed; executes plans.

    >>> sim = SnapbotSim()            # or SnapbotSim(SimConfig.from_values({...})) / SnapbotSim(camera_height=2.0)
    >>> sim.reset(x=0.1, y=0.0, yaw=0.5)
    >>> sim.add_observer(0.05, lambda s: print(s.body_pose()))
    >>> result = sim.execute(plan)     # a snapbot_description.Plan, open loop
    >>> sim.idle(1.0)                  # the world goes on, servos holding
    """

    def __init__(self, config: SimConfig | None = None, table: JointTable | None = None, **overrides):
        config = config.replace(**overrides) if config else SimConfig.from_values(overrides)
        self.last_run: RunTrack | None = None
        self._observers: list[_Observer] = []
        self._after_steps: list[Callable[['SnapbotSim'], None]] = []
        self._deferred: list[Callable[[], None]] = []
        self._running = False
        self._clock_base = 0.0
        self._pacer = _Pacer(config.real_time_factor)
        # idle(): real_time_factor until _fast_until on `clock`, then idle_time_factor.
        self._idle_pacer = _Pacer(config.idle_time_factor, 'idle_time_factor')
        self._fast_until = 0.0
        # Rest hold (idle()): steps since the last wake, of them the last ones at rest, held.
        self._awake_steps = self._rest_steps = 0
        self._held = False
        super().__init__(config, table)  # resets: everything above is in place first
        if self.config.friction_patch > 0:   # the floor under the torso, looked up as it walks
            self.add_observer(FLOOR_PERIOD, SnapbotPlant.on_floor)

    def reset(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0, q: np.ndarray | None = None,
              rest: bool = False) -> None:
        """The plant's reset (SnapbotPlant.reset), off the books: it takes no
        time on `clock`, like an operator placing the robot. ``rest`` (with
        rest_hold): the physics goes on until the robot is at rest
        (REST_SETTLE_MAX at most), and idle() holds it from the start, so that
        how long it stands before the next goal changes nothing (the sim
        node's reset; in-process runs, which never idle, keep the plain settle
        and their results).
        """
        with self.lock:
            m, d = self.model, self.data
            self._clock_base += float(d.time)
            self._place(x, y, yaw, q)
            self._wake()
            if rest and self.config.rest_hold:
                # On until at rest, so that the robot is held from the start: the
                # idle time before the next goal then changes nothing.
                for _ in range(int(round(REST_SETTLE_MAX / m.opt.timestep)) // REST_CHECK):
                    mujoco.mj_step(m, d, REST_CHECK)
                    if self._rest_check(REST_CHECK):
                        break
            mujoco.mj_forward(m, d)
            d.time = 0.0
            for o in self._observers:
                o.next_time = 0.0
            self._pacer.restart()
            self._woken()

    def step(self, n: int = 1) -> None:
        """Advance n physics steps, the servos moving towards their goals, paced
        to `real_time_factor` (the lock is not held while pacing)."""
        while n > 0:
            n -= self._chunk(n, idle=False)
            self._run_deferred()
            self._pacer.wait(self.clock)

    def defer(self, fn: Callable[[], None]) -> None:
        """From an observer: run fn in the stepping thread once the lock is
        released (a wait there, e.g. for a renderer, must not block readers)."""
        self._deferred.append(fn)

    def _run_deferred(self) -> None:
        while self._deferred:
            self._deferred.pop(0)()

    def idle(self, duration: float) -> bool:
        """Advance `duration` s with the servos holding their goals, as the
        world goes on between goals; stops early (False) once a plan executes.

        Paced at `real_time_factor` for `idle_fast_time` s of sim time after a
        goal or a reset (what an episode waits for then: the settle, the end
        pose, the joints after a reset), then at `idle_time_factor`: a world
        that nobody waits on need not run fast, and what it publishes at its
        rates in sim time costs every subscriber by the message.

        With ``rest_hold``, a robot at rest (every speed below its limit for
        ``rest_time``, checked every REST_CHECK steps from the last wake) is
        held: the clock and the observers go on, the state does not change
        until a goal, a new servo goal or a reset wakes it. The idle time
        before a goal then does not change the state the goal starts from."""
        n = max(1, int(round(duration / self.model.opt.timestep)))
        while n > 0:
            with self.lock:
                if self._running:
                    return False
                n -= self._chunk(n, idle=True)
                self._idle_pacer.set_factor(self.idle_factor)
            self._run_deferred()
            self._idle_pacer.wait(self.clock)
        return True

    @property
    def idle_factor(self) -> float:
        """The real-time factor idle() paces to now (see idle())."""
        with self.lock:
            fast = self._clock_base + float(self.data.time) < self._fast_until - 1e-9
            return self.config.real_time_factor if fast else self.config.idle_time_factor

    @property
    def held(self) -> bool:
        """Whether idle() holds the robot at rest now (rest_hold)."""
        with self.lock:
            return self._held

    def _wake(self) -> None:
        """Something moves the robot: no longer held; rest is counted from now (under lock)."""
        self._held = False
        self._awake_steps = self._rest_steps = 0

    def _rest_check(self, steps: int) -> bool:
        """After `steps` steps: at rest now? Held once at rest for rest_time (under lock)."""
        c, d = self.config, self.data
        root = d.qvel[self._root_v:self._root_v + 6]
        still = (np.array_equal(self._target, self._goal)
                 and float(np.max(np.abs(d.qvel[self._vadr]))) < c.rest_joint_speed
                 and float(np.linalg.norm(root[3:])) < c.rest_joint_speed
                 and float(np.linalg.norm(root[:3])) < c.rest_body_speed)
        self._rest_steps = self._rest_steps + steps if still else 0
        self._held = self._rest_steps * self.model.opt.timestep >= c.rest_time - 1e-9
        return self._held

    def _woken(self) -> None:
        """A goal ended or a reset: idle fast for idle_fast_time, from now."""
        with self.lock:
            self._fast_until = self._clock_base + float(self.data.time) + self.config.idle_fast_time
            self._idle_pacer.restart()

    def _chunk(self, n: int, idle: bool) -> int:
        """Up to n steps of the plant in one go, up to the next observer (idle,
        up to the next rest check too); the observers due then; returns the
        steps. Idle and held (rest_hold), the clock moves on and the state stays."""
        m, d = self.model, self.data
        with self.lock:
            hold = idle and self.config.rest_hold
            if not hold:
                self._wake()
            k = self._steps_to_observer(n)
            if hold and self._held:
                d.time += k * m.opt.timestep
                self._observe()
                return k
            if hold:  # rest checks every REST_CHECK steps from the wake, whatever the observers
                k = min(k, REST_CHECK - self._awake_steps % REST_CHECK)
            self._advance(k)
            if hold:
                self._awake_steps += k
                if self._awake_steps % REST_CHECK == 0:
                    self._rest_check(REST_CHECK)
            self._observe()
            return k

    def _steps_to_observer(self, n: int) -> int:
        """Steps, up to n and at least 1, until the next observer is due (under lock)."""
        if not self._observers:
            return n
        due = min(o.next_time for o in self._observers)
        return min(n, max(1, math.ceil((due - self.data.time) / self.model.opt.timestep - 1e-6)))

    def _observe(self) -> None:
        """The observers due now, then every after_steps callback (under lock)."""
        for o in self._observers:
            if self.data.time >= o.next_time - 1e-9:
                o.next_time += o.period
                o.callback(self)
        for callback in self._after_steps:
            callback(self)

    def add_observer(self, period: float, callback: Callable[['SnapbotSim'], None]) -> '_Observer':
        """Call callback(sim) every `period` s of sim time while stepping (e.g. camera
        frames); the returned observer's `period` may be changed under `lock`."""
        if period <= 0:
            raise ValueError('observer period must be positive')
        with self.lock:
            observer = _Observer(period, callback, self.data.time)
            self._observers.append(observer)
            return observer

    def after_steps(self, callback: Callable[['SnapbotSim'], None]) -> None:
        """Call callback(sim) after each run of steps (under lock), idle or
        not: for what keeps to the wall clock rather than to a grid of sim
        time. An observer cuts the physics into one MuJoCo call per period,
        and each call costs Python; this adds none."""
        with self.lock:
            self._after_steps.append(callback)
    @property
    def clock(self) -> float:
        """Sim time since the simulator was made, s: never goes back (a reset
        takes none), the time /clock publishes."""
        with self.lock:
            return self._clock_base + float(self.data.time)
    # -- trajectories ---------------------------------------------------
    def execute(self, plan: Plan, feedback: Callable[[Progress], None] | None = None,
                should_cancel: Callable[[], bool] | None = None) -> ExecutionResult:
        """Play the plan open loop at its timestamps; see RunTrack for what is sampled.

        Command i goes to the servos at plan.times[i] (from now); the tracking
        error of command i is |command - measured| just before command i + 1,
        the last one an interval after it. Cancel is polled at every command,
        and every CANCEL_PERIOD of sim time between two commands however far
        apart, and leaves the servos holding where they are.
        """
        if plan.joint_names != self.table.names:
            raise ValueError('plan joint order differs from the joint table')
        with self.lock:  # no idle() chunk starts after this
            self._running = True
            self._wake()
            # What observers sample (poses, joints, frames) falls at the same
            # points along every goal: their grid restarts at its start.
            for o in self._observers:
                o.next_time = float(self.data.time)
        try:
            return self._execute(plan, feedback, should_cancel)
        finally:
            with self.lock:
                self._running = False
                self._wake()
                self._woken()

    @property
    def running(self) -> bool:
        """True while execute() plays a plan (no idle() then; no wall-clock camera frames)."""
        return self._running

    def _execute(self, plan, feedback, should_cancel) -> ExecutionResult:
        dt = self.model.opt.timestep
        n = len(plan)
        hold = float(plan.times[-1] - plan.times[-2]) if n > 1 else 0.05
        sample_t = np.append(plan.times[1:], plan.times[-1] + hold)
        # Each command's step, counted from the goal's start in whole steps: the
        # nearest, a tie to the earlier. Counted on the sim's clock, a point
        # half way between steps (20 Hz on a 4 ms step) went to one or the
        # other by the float error of the start time, so the same goal played
        # differently after a different idle time (--fast runs did not repeat).
        due = np.ceil(sample_t / dt - 0.5 - 1e-9).astype(int)
        stepped = 0
        measured = np.zeros((n, len(self.table)))
        pose = np.zeros((n, 3))
        tilt, visible = np.zeros(n), np.zeros(n, dtype=bool)
        err = np.zeros(len(self.table))
        with self.lock:
            t0 = self.data.time
            started = self._clock_base + float(t0)
            start = np.array(self.body_pose())
            warn0 = int(self.data.warning.number.sum())
        done, canceled, message = 0, False, ''
        last_feedback = time.monotonic()
        for i in range(n):
            if should_cancel is not None and should_cancel():
                canceled, message = True, f'canceled after {i} of {n} commands'
                with self.lock:
                    self._goal = self.quantize(self.joint_state()[0])
                break
            with self.lock:
                self.set_command(plan.positions[i])
            steps = max(int(due[i]) - stepped, 0)
            poll, cut = max(1, int(round(CANCEL_PERIOD / dt))), False
            while steps > 0:  # paced, without holding the lock while it waits
                k = min(steps, poll)
                self.step(k)
                stepped, steps = stepped + k, steps - k
                if steps and should_cancel is not None and should_cancel():
                    cut = True  # canceled between two commands: this one's row, then stop
                    break
            with self.lock:
                measured[i] = self.data.qpos[self._qadr]
                pose[i] = self.body_pose()
                tilt[i], visible[i] = self.tilt(), self.markers_visible()
                bad = int(self.data.warning.number.sum()) > warn0
            err = np.maximum(err, np.abs(plan.positions[i] - measured[i]))
            done = i + 1
            if cut:
                canceled, message = True, f'canceled after {done} of {n} commands'
                with self.lock:
                    self._goal = self.quantize(self.joint_state()[0])
                break
            if bad:
                message = f'physics became unstable at t = {sample_t[i]:.3f} s: {self.warnings()}'
                break
            # Feedback at most every FEEDBACK_PERIOD of wall time (and for the
            # first and last command): publishing it for every command would
            # cost more than the physics when running faster than real time.
            now = time.monotonic()
            if feedback is not None and (i == 0 or i == n - 1 or now - last_feedback >= FEEDBACK_PERIOD):
                last_feedback = now
                feedback(Progress(done / n, int(plan.repeat_index[i]), float(sample_t[i]), float(err.max())))
        track_pose = pose[:done].copy()
        if done:
            track_pose[:, 2] = np.unwrap(np.concatenate([[start[2]], track_pose[:, 2]]))[1:]
        self.last_run = RunTrack(sample_t[:done].copy(), np.array(plan.positions[:done]),
                                 measured[:done], track_pose, start, tilt[:done].copy(),
                                 visible[:done].copy())
        return ExecutionResult(success=not canceled and not message, message=message,
                               max_tracking_error=float(err.max()), joint_tracking_errors=err,
                               duration=float(self.data.time - t0), points_executed=done,
                               canceled=canceled, started=started)
