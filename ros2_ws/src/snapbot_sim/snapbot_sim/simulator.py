"""Snapbot in MuJoCo, ROS-free: the stand-in for the servos and the ceiling camera.

The simulator plays a validated `Plan` open loop, like the driver does on the
real robot, so it implements `snapbot_description.TrajectoryExecutor`.

Joints (index = joint-table order, `load_joint_table()`):

    index  name                          range (rad)      unit
    0..7   fl_hip fl_knee fr_hip fr_knee  table limits     rad
           rl_hip rl_knee rr_hip rr_knee

Servo model (why: the real servos, not ideal joints, limit a gait):
    * the goal is quantised to the servo resolution of the joint table
      (`table.servo_tick` rad a tick: the paper's 0..1024 over 300 degrees)
      and clipped to the joint limits;
    * the goal the position loop sees moves towards it at most at the
      table's joint velocity (rate limit every physics step);
    * MJCF position actuators with torque clipped at the table's effort
      (stall torque), joint damping for the motor's torque-speed line.

Pose (REP 103, world frame 'floor'): x forward, y left, yaw counter-clockwise
from +x, metres and radians; the body pose is the torso centre projected on
the floor.

Camera: a pinhole looking straight down from `camera_height`, image right =
world +x, image down = world -y. `camera_model()` gives intrinsics and pose
in OpenCV conventions so tests can project world points to pixels.

Threads: every public method takes `self.lock`; MuJoCo data is not
thread-safe. The renderer (an EGL/OSMesa context) is bound to the thread
that first renders: render from one thread only.
"""
from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from snapbot_description import (
    ExecutionResult,
    JointTable,
    Plan,
    Progress,
    load_joint_table,
    share_dir,
)
from snapbot_sim.settings import SimConfig

MARKERS = ('yellow', 'blue')

#: s of wall time between feedback calls of execute().
FEEDBACK_PERIOD = 0.05
#: Physics steps between checks of whether the idle robot is at rest (rest_hold).
REST_CHECK = 10
#: s of physics at most that reset() goes on after settle_time for the robot to come to rest.
REST_SETTLE_MAX = 2.0


@dataclass(frozen=True)
class CameraModel:
    """Pinhole model of the ceiling camera in OpenCV conventions.

    Pixel (u, v) = (column, row), (0, 0) the centre of the top-left pixel.
    `rotation` maps camera axes (x right, y down, z along the view) to world
    axes; `position` is the optical centre in world coordinates (m).
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    position: np.ndarray
    rotation: np.ndarray

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def project(self, points: np.ndarray) -> np.ndarray:
        """World points (..., 3) to pixels (..., 2)."""
        p = (np.asarray(points, dtype=float) - self.position) @ self.rotation  # world -> camera
        return np.stack([self.fx * p[..., 0] / p[..., 2] + self.cx,
                         self.fy * p[..., 1] / p[..., 2] + self.cy], axis=-1)

    def floor_point(self, pixels: np.ndarray, z: float = 0.0) -> np.ndarray:
        """Pixels (..., 2) to the world points (..., 3) on the plane at height z."""
        uv = np.asarray(pixels, dtype=float)
        ray = np.stack([(uv[..., 0] - self.cx) / self.fx, (uv[..., 1] - self.cy) / self.fy,
                        np.ones(uv.shape[:-1])], axis=-1) @ self.rotation.T
        s = (z - self.position[2]) / ray[..., 2]
        return self.position + s[..., None] * ray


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


def scene_xml() -> str:
    """The scene MJCF with the robot's include resolved to the description's file."""
    robot = share_dir('snapbot_description') / 'mjcf' / 'snapbot.xml'
    scene = Path(__file__).resolve().parent.parent / 'mjcf' / 'scene.xml'
    if not scene.exists():  # installed: data lives in the share directory
        scene = share_dir('snapbot_sim') / 'mjcf' / 'scene.xml'
    return scene.read_text().replace('file="snapbot.xml"', f'file="{robot}"')


def build_model(config: SimConfig) -> mujoco.MjModel:
    """Compile the scene with the camera and image size from config."""
    spec = mujoco.MjSpec.from_string(scene_xml())
    cam = spec.camera('ceiling')
    cam.pos = [config.camera_x, config.camera_y, config.camera_height]
    cam.fovy = config.camera_fovy
    spec.visual.global_.offwidth = max(int(config.image_width), 1)
    spec.visual.global_.offheight = max(int(config.image_height), 1)
    spec.visual.quality.offsamples = int(config.render_samples)
    spec.option.timestep = config.timestep
    return spec.compile()


class SnapbotSim:
    """MuJoCo Snapbot with servo-like joints and a ceiling camera.

    >>> sim = SnapbotSim()            # or SnapbotSim(SimConfig.from_values({...})) / SnapbotSim(camera_height=2.0)
    >>> sim.reset(x=0.1, y=0.0, yaw=0.5)
    >>> img = sim.render_camera()      # (H, W, 3) uint8 RGB
    >>> x, y, yaw = sim.body_pose()
    >>> sim.marker_positions()['yellow']  # world (x, y) of the disc centre
    """

    def __init__(self, config: SimConfig | None = None, table: JointTable | None = None, **overrides):
        self.config = config.replace(**overrides) if config else SimConfig.from_values(overrides)
        self.table = table or load_joint_table()
        self.model = build_model(self.config)
        self.data = mujoco.MjData(self.model)
        self.lock = threading.RLock()
        self.last_run: RunTrack | None = None
        self._rng = np.random.default_rng(self.config.seed + self.config.seed_offset)
        self._check_joints()
        m = self.model
        self._qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in self.table.names])
        self._vadr = np.array([m.jnt_dofadr[m.joint(n).id] for n in self.table.names])
        self._act = np.array([m.actuator(n).id for n in self.table.names])
        self._root_q = m.jnt_qposadr[m.joint('root').id]
        self._torso = m.body('torso').id
        self._markers = {c: m.geom(f'marker_{c}').id for c in MARKERS}
        self._feet = [m.geom(f'{leg}_foot').id for leg in ('fl', 'fr', 'rl', 'rr')]
        self._cam = m.camera('ceiling').id
        self._max_step = self.table.velocity * m.opt.timestep
        self._goal = self.table.home.copy()
        self._target = self.table.home.copy()
        # Position-servo gains as compiled; a servo with torque off gets none (limp).
        self._kp = m.actuator_gainprm[self._act, 0].copy()
        # Nominal dynamics, which reset() scales from (never compounding).
        self._friction0 = m.geom_friction[:, 0].copy()
        self._mass0 = (m.body_mass.copy(), m.body_inertia.copy())
        self.dynamics = (1.0, 1.0)
        self._driving = np.ones(len(self.table), dtype=bool)
        self._observers: list[_Observer] = []
        self._after_steps: list[Callable[['SnapbotSim'], None]] = []
        self._deferred: list[Callable[[], None]] = []
        self._renderer: mujoco.Renderer | None = None
        self._render_data = mujoco.MjData(m)
        self._render_thread: int | None = None
        self._running = False
        self._clock_base = 0.0
        self._pacer = _Pacer(self.config.real_time_factor)
        # idle(): real_time_factor until _fast_until on `clock`, then idle_time_factor.
        self._idle_pacer = _Pacer(self.config.idle_time_factor, 'idle_time_factor')
        self._fast_until = 0.0
        # Rest hold (idle()): steps since the last wake, of them the last ones at rest, held.
        self._awake_steps = self._rest_steps = 0
        self._held = False
        self.reset()
        self._camera = self.camera_model()  # fixed in the world: computed once

    # -- set-up ---------------------------------------------------------
    def _check_joints(self) -> None:
        """The MJCF must agree with the joint table: one place for each fact."""
        m = self.model
        for j, name in enumerate(self.table.names):
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise ValueError(f'MJCF has no joint {name!r} of the joint table')
            lo, hi = m.jnt_range[jid]
            if not (np.isclose(lo, self.table.lower[j], atol=1e-4) and np.isclose(hi, self.table.upper[j], atol=1e-4)):
                raise ValueError(f'MJCF range of {name} [{lo}, {hi}] differs from the joint table')
            aid = m.actuator(name).id
            if not np.isclose(m.actuator_forcerange[aid, 1], self.table.effort[j], rtol=1e-3):
                raise ValueError(f'MJCF forcerange of {name} differs from the joint table effort')

    def reset(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0, q: np.ndarray | None = None,
              rest: bool = False) -> None:
        """Put the robot on the floor at (x, y, yaw) in joint pose q (default home), at rest.

        After `settle_time` of physics the sim time restarts at 0; the pose
        may differ from the request by the millimetres the feet settle. The
        reset takes no time on `clock` (the settling happens off the books,
        like an operator placing the robot). ``rest`` (with rest_hold): the
        physics goes on until the robot is at rest (REST_SETTLE_MAX at most),
        and idle() holds it from the start, so that how long it stands before
        the next goal changes nothing (the sim node's reset; in-process runs,
        which never idle, keep the plain settle and their results).
        """
        with self.lock:
            m, d = self.model, self.data
            self._clock_base += float(d.time)
            mujoco.mj_resetData(m, d)
            q = self.table.home.copy() if q is None else self.table.clip(q)
            noise = self.config.reset_noise
            if noise > 0:
                q = self.table.clip(q + self._rng.uniform(-noise, noise, len(q)))
                yaw = yaw + self._rng.uniform(-noise, noise)
            # A range [a, a] is a fixed scale and draws nothing, so the RNG stream is unchanged.
            scales = tuple(float(lo if lo == hi else self._rng.uniform(lo, hi))
                           for lo, hi in (self.config.friction_scale, self.config.mass_scale))
            if scales != self.dynamics:
                self._scale_dynamics(*scales)
            d.qpos[self._qadr] = q
            d.qpos[self._root_q:self._root_q + 7] = [x, y, 1.0, math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)]
            mujoco.mj_kinematics(m, d)
            lowest = min(d.geom_xpos[g, 2] - m.geom_size[g, 0] for g in self._feet)
            d.qpos[self._root_q + 2] = 1.0 - lowest + 1e-4
            mujoco.mj_forward(m, d)
            self._goal = self.quantize(q)
            self._target = self._goal.copy()
            d.ctrl[self._act] = self._target
            settle = int(round(self.config.settle_time / m.opt.timestep))
            if settle > 0:
                mujoco.mj_step(m, d, settle)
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

    def _scale_dynamics(self, friction: float, mass: float) -> None:
        """Every geom's sliding friction and every body's mass and inertia, scaled
        from their nominal values (positive scales: SimConfig.check); under lock."""
        m = self.model
        m.geom_friction[:, 0] = self._friction0 * friction
        m.body_mass[:] = self._mass0[0] * mass
        m.body_inertia[:] = self._mass0[1] * mass
        self.dynamics = (friction, mass)

    # -- servos and physics ----------------------------------------------
    def quantize(self, q: np.ndarray) -> np.ndarray:
        """Clip to the limits and round to servo ticks (if configured)."""
        q = self.table.clip(q)
        if self.config.quantize:
            q = self.table.clip(np.round(q / self.table.servo_tick) * self.table.servo_tick)
        return q

    def set_command(self, q: np.ndarray) -> None:
        """Write a goal position to all eight servos (joint-table order, rad)."""
        with self.lock:
            goal = self.quantize(np.asarray(q, dtype=float))
            if not np.array_equal(goal, self._goal):
                self._wake()
            self._goal = goal

    def set_servos(self, q: np.ndarray, driving: np.ndarray) -> None:
        """Goals (rad) and which servos drive (torque on, no fault); the others
        go limp (no actuator force, joint damping only) and take their goal up
        where their joint is once torque is back, as a servo does."""
        driving = np.asarray(driving, dtype=bool)
        with self.lock:
            m = self.model
            changed = not np.array_equal(driving, self._driving)
            back = driving & ~self._driving
            if back.any():
                self._target[back] = self.data.qpos[self._qadr][back]
            self._driving = driving.copy()
            kp = np.where(driving, self._kp, 0.0)
            m.actuator_gainprm[self._act, 0] = kp
            m.actuator_biasprm[self._act, 1] = -kp
            goal = self.quantize(np.where(driving, np.asarray(q, dtype=float), self.data.qpos[self._qadr]))
            if changed or not np.array_equal(goal, self._goal):
                self._wake()  # a bus writes its goals again and again: only a change wakes
            self._goal = goal

    @property
    def driving(self) -> np.ndarray:
        """Which servos have torque (joint-table order)."""
        with self.lock:
            return self._driving.copy()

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
        root = d.qvel[self.model.jnt_dofadr[self.model.joint('root').id]:][:6]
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
        """Up to n steps in one go, up to the next observer (idle, up to the
        next rest check too); the observers due then; returns the steps.
        While a servo's goal still moves (rate_limit), its targets step by
        step (`_ramp`), then one MuJoCo call for the rest. Idle and held
        (rest_hold), the clock moves on and the state stays."""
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
            done = 0
            if self.config.rate_limit and not np.array_equal(self._target, self._goal):
                ctrl, act = d.ctrl, self._act
                for target in self._ramp(k):  # Python per step: only while a goal moves
                    ctrl[act] = target
                    mujoco.mj_step(m, d)
                    done += 1
                self._target = target
            else:
                self._target[:] = self._goal
            if done < k:
                d.ctrl[self._act] = self._target
                mujoco.mj_step(m, d, k - done)
            # Positions of the state reached, not of the one stepped from.
            mujoco.mj_kinematics(m, d)
            if hold:
                self._awake_steps += k
                if self._awake_steps % REST_CHECK == 0:
                    self._rest_check(REST_CHECK)
            self._observe()
            return k

    def _ramp(self, k: int) -> np.ndarray:
        """The servo targets of the next steps, at most k, up to the one that
        reaches the goal: each moves at most `_max_step` towards its goal and
        takes it once within that (under lock). The same floating-point sums
        as one step at a time (accumulate adds in order), in one numpy call."""
        goal, ms = self._goal, self._max_step
        step = np.where(goal > self._target, ms, -ms)
        path = np.add.accumulate(np.vstack([self._target, np.broadcast_to(step, (k, len(ms)))]))
        # Row i is reached from row i - 1 of path; from the first within a step of its goal, the goal.
        at_goal = np.logical_or.accumulate(np.abs(goal - path[:-1]) <= ms, axis=0)
        targets = np.where(at_goal, goal, path[1:])
        reached = np.flatnonzero(at_goal.all(axis=1))
        return targets[:reached[0] + 1] if reached.size else targets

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
    def time(self) -> float:
        """Sim time since the last reset, s."""
        return float(self.data.time)

    @property
    def clock(self) -> float:
        """Sim time since the simulator was made, s: never goes back (a reset
        takes none), the time /clock publishes."""
        with self.lock:
            return self._clock_base + float(self.data.time)

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised since the last reset, by name (empty if none)."""
        with self.lock:
            return {mujoco.mjtWarning(i).name: int(w.number)
                    for i, w in enumerate(self.data.warning) if w.number > 0}

    # -- state ----------------------------------------------------------
    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Measured (positions rad, velocities rad/s) in joint-table order."""
        with self.lock:
            return self.data.qpos[self._qadr].copy(), self.data.qvel[self._vadr].copy()

    def body_pose(self) -> tuple[float, float, float]:
        """(x m, y m, yaw rad in (-pi, pi]) of the torso on the floor."""
        with self.lock:
            x, y = self.data.xpos[self._torso, :2]
            r = self.data.xmat[self._torso].reshape(3, 3)
            return float(x), float(y), float(math.atan2(r[1, 0], r[0, 0]))

    def marker_positions(self) -> dict[str, np.ndarray]:
        """World (x, y) of the yellow (front) and blue (back) disc centres, m."""
        return {c: p[:2] for c, p in self.marker_positions_3d().items()}

    def marker_positions_3d(self) -> dict[str, np.ndarray]:
        """World (x, y, z) of the top face centre of each disc, m (for projection)."""
        with self.lock:
            out = {}
            for c, g in self._markers.items():
                axis = self.data.geom_xmat[g].reshape(3, 3)[:, 2]
                out[c] = self.data.geom_xpos[g] + axis * self.model.geom_size[g, 1]
            return out

    def body_speed(self) -> tuple[float, float]:
        """(m/s, rad/s): how fast the torso moves and turns, to tell a robot at rest."""
        with self.lock:
            v = self.data.qvel[self.model.jnt_dofadr[self.model.joint('root').id]:][:6]
            return float(np.linalg.norm(v[:3])), float(np.linalg.norm(v[3:]))

    @property
    def goal(self) -> np.ndarray:
        """The servos' goals (joint-table order, rad, quantised)."""
        with self.lock:
            return self._goal.copy()

    def servo_load(self) -> np.ndarray:
        """Each servo's torque as a share of its effort limit (joint-table
        order; 1 = at the limit): how much margin a gait leaves the servos."""
        with self.lock:
            return np.abs(self.data.actuator_force[self._act]) / self.table.effort

    def orientation(self) -> np.ndarray:
        """The torso's orientation in the world frame, a unit quaternion (w, x, y, z)."""
        with self.lock:
            return self.data.xquat[self._torso].copy()

    def tilt(self) -> float:
        """Angle between the torso's up axis and the world's, rad: 0 upright, pi on its back."""
        with self.lock:
            return float(math.acos(max(-1.0, min(1.0, self.data.xmat[self._torso, 8]))))

    def markers_visible(self) -> bool:
        """Whether the ceiling camera could see both discs now: each centre inside
        the image by a disc radius, each face turned towards the camera within
        ``marker_view_limit``. The truth the localizer can at best report.
        In floats, not numpy: numpy's call costs dwarf 3-vector arithmetic, and
        the sim node asks this at every pose."""
        cam = self._camera
        (px, py, pz), rot = cam.position.tolist(), cam.rotation.tolist()
        limit = math.cos(math.radians(self.config.marker_view_limit))
        with self.lock:
            for g in self._markers.values():
                x, y, z = self.data.geom_xpos[g].tolist()
                mat = self.data.geom_xmat[g].tolist()  # row-major 3x3: the face's normal is column 2
                tx, ty, tz = px - x, py - y, pz - z
                if mat[2] * tx + mat[5] * ty + mat[8] * tz < limit * math.sqrt(tx * tx + ty * ty + tz * tz):
                    return False
                # CameraModel.project: (centre - position) @ rotation, then the pinhole.
                cx_, cy_, cz_ = (-tx * rot[0][i] - ty * rot[1][i] - tz * rot[2][i] for i in range(3))
                u, v = cam.fx * cx_ / cz_ + cam.cx, cam.fy * cy_ / cz_ + cam.cy
                r = cam.fx * float(self.model.geom_size[g, 0]) / max(1e-6, pz - z)
                if not (r <= u <= cam.width - 1 - r and r <= v <= cam.height - 1 - r):
                    return False
        return True

    @property
    def marker_radius(self) -> float:
        return float(self.model.geom_size[self._markers['yellow'], 0])

    # -- camera ---------------------------------------------------------
    def camera_model(self) -> CameraModel:
        """Intrinsics and world pose of the ceiling camera (OpenCV conventions)."""
        with self.lock:
            w, h = self.config.image_width, self.config.image_height
            f = 0.5 * h / math.tan(math.radians(self.model.cam_fovy[self._cam]) / 2)
            # MuJoCo camera axes: x right, y up, looking along -z; OpenCV: y down, z forward.
            r_mj = self.data.cam_xmat[self._cam].reshape(3, 3)
            rot = r_mj @ np.diag([1.0, -1.0, -1.0])
            pos = self.data.cam_xpos[self._cam].copy()
            return CameraModel(w, h, f, f, (w - 1) / 2, (h - 1) / 2, pos, rot)

    def snapshot(self) -> tuple[float, np.ndarray]:
        """(sim time, qpos copy): enough to render the scene later, elsewhere."""
        with self.lock:
            return float(self.data.time), self.data.qpos.copy()

    def render_camera(self, qpos: np.ndarray | None = None) -> np.ndarray:
        """The ceiling camera's image (H, W, 3) uint8 RGB, now or of a snapshot's qpos."""
        ident = threading.get_ident()
        if self._render_thread not in (None, ident):
            raise RuntimeError('SnapbotSim.render_camera: render from the thread that rendered first')
        if qpos is None:
            qpos = self.snapshot()[1]
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, self.config.image_height, self.config.image_width)
            self._render_thread = ident
        rd = self._render_data
        rd.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, rd)
        mujoco.mj_camlight(self.model, rd)
        self._renderer.update_scene(rd, camera=self._cam)
        return self._renderer.render().copy()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
            self._render_thread = None

    # -- trajectories ---------------------------------------------------
    def execute(self, plan: Plan, feedback: Callable[[Progress], None] | None = None,
                should_cancel: Callable[[], bool] | None = None) -> ExecutionResult:
        """Play the plan open loop at its timestamps; see RunTrack for what is sampled.

        Command i goes to the servos at plan.times[i] (from now); the tracking
        error of command i is |command - measured| just before command i + 1,
        the last one an interval after it. Cancel is polled at every command
        and leaves the servos holding where they are.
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
            self.step(steps)  # paced, without holding the lock while it waits
            stepped += steps
            with self.lock:
                measured[i] = self.data.qpos[self._qadr]
                pose[i] = self.body_pose()
                tilt[i], visible[i] = self.tilt(), self.markers_visible()
                bad = int(self.data.warning.number.sum()) > warn0
            err = np.maximum(err, np.abs(plan.positions[i] - measured[i]))
            done = i + 1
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
