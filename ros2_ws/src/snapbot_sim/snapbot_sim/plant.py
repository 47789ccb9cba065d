"""Snapbot in MuJoCo, the plant: the model, its servos, its reset, its state
and its camera; deterministic and unpaced. ROS-free.

`SnapbotSim` (simulator.py) runs this plant in time: pacing, idle, rest hold,
observers and the execution of a plan. What reads only the physics (a
benchmark, an analysis) can take the plant alone, with `PlantSettings`.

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
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from snapbot_description import JointTable, load_joint_table, share_dir
from snapbot_sim.settings import PlantSettings, SimConfig

MARKERS = ('yellow', 'blue')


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


class SnapbotPlant:
    """MuJoCo Snapbot with servo-like joints and a ceiling camera, stepped by hand.

    >>> plant = SnapbotPlant()        # or SnapbotPlant(SimConfig.from_values({...})) / SnapbotPlant(camera_height=2.0)
    >>> plant.reset(x=0.1, y=0.0, yaw=0.5)
    >>> plant.set_command(q); plant.advance(500)  # 1 s at the default 2 ms step
    >>> img = plant.render_camera()    # (H, W, 3) uint8 RGB
    >>> x, y, yaw = plant.body_pose()
    """

    def __init__(self, config: PlantSettings | None = None, table: JointTable | None = None, **overrides):
        if config is None:
            config = SimConfig.from_values(overrides)
        elif overrides:
            config = config.replace(**overrides)
        self.config = config
        self.table = table or load_joint_table()
        self.model = build_model(self.config)
        self.data = mujoco.MjData(self.model)
        self.lock = threading.RLock()
        self._rng = np.random.default_rng(self.config.seed + self.config.seed_offset)
        self._check_joints()
        m = self.model
        self._qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in self.table.names])
        self._vadr = np.array([m.jnt_dofadr[m.joint(n).id] for n in self.table.names])
        self._act = np.array([m.actuator(n).id for n in self.table.names])
        self._root_q = m.jnt_qposadr[m.joint('root').id]
        self._root_v = m.jnt_dofadr[m.joint('root').id]
        self._torso = m.body('torso').id
        self._markers = {c: m.geom(f'marker_{c}').id for c in MARKERS}
        self._feet = [m.geom(f'{leg}_foot').id for leg in ('fl', 'fr', 'rl', 'rr')]
        self._cam = m.camera('ceiling').id
        self._max_step = self.table.velocity * m.opt.timestep
        self._goal = self.table.home.copy()
        self._target = self.table.home.copy()
        self._differ_from_model()
        # Position-servo gains and torque limits as built (_apply_gains scales them
        # by the supply; a servo with torque off gets no gain: limp).
        self._kp0 = m.actuator_gainprm[self._act, 0].copy()
        self._force0 = m.actuator_forcerange[self._act].copy()
        self.supply = 1.0   # the supply voltage over the servos' rated one (set_supply)
        # Nominal dynamics, which reset() scales from (never compounding).
        self._friction0 = m.geom_friction[:, 0].copy()
        self._mass0 = (m.body_mass.copy(), m.body_inertia.copy())
        self.dynamics = (1.0, 1.0)
        self._patches: dict[tuple, float] = {}   # the floor's squares drawn (friction_patch)
        self._driving = np.ones(len(self.table), dtype=bool)
        self._renderer: mujoco.Renderer | None = None
        self._render_data = mujoco.MjData(m)
        self._render_thread: int | None = None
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

    def _differ_from_model(self) -> None:
        """The robot as the config says it differs from the MJCF, after the
        MJCF was checked against the joint table. A lower supply voltage (or hot
        windings) scales a servo's stall torque and, through its PWM, its torque
        per radian of error alike; the motor's torque-speed slope (the joint
        damping) stays, so the no-load speed falls by the same factor."""
        m, c = self.model, self.config
        m.actuator_forcerange[self._act] *= c.servo_torque_scale
        gain = c.servo_torque_scale * c.servo_gain_scale
        m.actuator_gainprm[self._act, 0] *= gain
        m.actuator_biasprm[self._act, 1] *= gain
        m.dof_frictionloss[self._vadr] *= c.joint_friction_scale
        m.body_ipos[self._torso, :2] += np.asarray(c.com_offset, dtype=float)

    def reset(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0, q: np.ndarray | None = None) -> None:
        """Put the robot on the floor at (x, y, yaw) in joint pose q (default
        home), and let it settle for `settle_time` of physics; the time then
        restarts at 0. The pose may differ from the request by the millimetres
        the feet settle."""
        with self.lock:
            self._place(x, y, yaw, q)
            mujoco.mj_forward(self.model, self.data)
            self.data.time = 0.0

    def _place(self, x: float, y: float, yaw: float, q: np.ndarray | None) -> None:
        """reset() up to the end of the settle: the joints and yaw with their
        reset noise, the dynamics' scales drawn, the feet on the floor, the
        servos holding q, settle_time of physics (under lock)."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        q = self.table.home.copy() if q is None else self.table.clip(q)
        noise = self.config.reset_noise
        if noise > 0:
            q = self.table.clip(q + self._rng.uniform(-noise, noise, len(q)))
            yaw = yaw + self._rng.uniform(-noise, noise)
        # A range [a, a] is a fixed scale and draws nothing, so the RNG stream is unchanged.
        def draw(lo: float, hi: float) -> float:
            return float(lo if lo == hi else self._rng.uniform(lo, hi))
        friction = (self.floor_friction(x, y) if self.config.friction_patch > 0
                    else draw(*self.config.friction_scale))
        scales = (friction, draw(*self.config.mass_scale))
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

    def floor_friction(self, x: float, y: float) -> float:
        """The friction scale of the floor at (x, y) m with friction_patch: its
        square's own draw from friction_scale, the same for the seed whichever
        squares the robot crossed before (without patches: the last reset's,
        everywhere)."""
        size = self.config.friction_patch
        if size <= 0:
            return self.dynamics[0]
        square = (math.floor(x / size), math.floor(y / size))
        lo, hi = self.config.friction_scale   # may change while the sim runs: part of the key
        key = (*square, lo, hi)
        if key not in self._patches:
            rng = np.random.default_rng([self.config.seed + self.config.seed_offset, *(v + 2**20 for v in square)])
            self._patches[key] = float(rng.uniform(lo, hi))
        return self._patches[key]

    def on_floor(self) -> None:
        """With friction_patch: the friction of the square under the torso (under lock)."""
        x, y = self.data.xpos[self._torso, :2]
        friction = self.floor_friction(float(x), float(y))
        if friction != self.dynamics[0]:
            self._scale_dynamics(friction, self.dynamics[1])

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

    def set_supply(self, scale: float) -> None:
        """The servos' supply voltage over their rated one (a battery running
        down): their stall torque and P gain scale with it, from what the
        robot was built with (docs/sim.md), never compounding."""
        scale = float(scale)
        if not 0.0 < scale < 5.0:
            raise ValueError(f'supply scale must be in (0, 5), got {scale}')
        with self.lock:
            if scale == self.supply:
                return
            self.supply = scale
            self.model.actuator_forcerange[self._act] = self._force0 * scale
            self._apply_gains()

    def _apply_gains(self) -> None:
        """Each servo's P gain: as built times the supply, none if it does not drive (under lock)."""
        kp = np.where(self._driving, self._kp0 * self.supply, 0.0)
        self.model.actuator_gainprm[self._act, 0] = kp
        self.model.actuator_biasprm[self._act, 1] = -kp

    def set_servos(self, q: np.ndarray, driving: np.ndarray) -> None:
        """Goals (rad) and which servos drive (torque on, no fault); the others
        go limp (no actuator force, joint damping only) and take their goal up
        where their joint is once torque is back, as a servo does."""
        driving = np.asarray(driving, dtype=bool)
        with self.lock:
            changed = not np.array_equal(driving, self._driving)
            back = driving & ~self._driving
            if back.any():
                self._target[back] = self.data.qpos[self._qadr][back]
            self._driving = driving.copy()
            self._apply_gains()
            goal = self.quantize(np.where(driving, np.asarray(q, dtype=float), self.data.qpos[self._qadr]))
            if changed or not np.array_equal(goal, self._goal):
                self._wake()  # a bus writes its goals again and again: only a change wakes
            self._goal = goal

    @property
    def driving(self) -> np.ndarray:
        """Which servos have torque (joint-table order)."""
        with self.lock:
            return self._driving.copy()

    def _wake(self) -> None:
        """Something moves the robot (a new goal, a servo's torque): for a runtime
        that holds a robot at rest (SnapbotSim); the plant holds nothing (under lock)."""

    def advance(self, n: int = 1) -> None:
        """n physics steps, the servos moving towards their goals; unpaced."""
        with self.lock:
            self._advance(n)

    def _advance(self, k: int) -> None:
        """k physics steps (under lock). While a servo's goal still moves
        (rate_limit), its targets step by step (`_ramp`), then one MuJoCo call
        for the rest; then the positions of the state reached."""
        m, d = self.model, self.data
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

    @property
    def time(self) -> float:
        """Sim time since the last reset, s."""
        return float(self.data.time)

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

    def tip(self, pitch: float, roll: float = 0.0) -> None:
        """Turn the torso about its own origin, keeping its place and yaw: by
        ``pitch`` about its lateral axis (positive: nose down, REP 103), then
        ``roll`` about its forward axis (rad). No physics: a robot caught mid-
        fall, for what the camera and the tilt see of one."""
        with self.lock:
            q = self.data.qpos[self._root_q + 3:self._root_q + 7]
            yaw = math.atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] ** 2 + q[3] ** 2))
            turned = np.zeros(4)
            for axis, angle in ((2, yaw), (1, pitch), (0, roll)):   # z, then y, then x, each in the body frame
                step = np.zeros(4)
                step[0], step[1 + axis] = math.cos(angle / 2), math.sin(angle / 2)
                if axis == 2:
                    turned = step
                else:
                    mujoco.mju_mulQuat(turned, turned.copy(), step)
            self.data.qpos[self._root_q + 3:self._root_q + 7] = turned
            mujoco.mj_forward(self.model, self.data)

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
            v = self.data.qvel[self._root_v:self._root_v + 6]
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
