"""The simulation's settings (ROS-free, no MuJoCo): the plant's, the
runtime's and sim_node's, one field a parameter, their defaults and meanings
in config/sim.yaml. Apart from the simulator, so that what reads the sim's
settings (its camera's view, its operator's area) needs no physics."""
from __future__ import annotations

import math
from dataclasses import dataclass

from snapbot_ros.settings import NodeSettings, require


@dataclass(frozen=True)
class PlantSettings:
    """What the plant reads (SnapbotPlant): the camera, the physics, the servos
    and the reset. No defaults here: config/sim.yaml holds them (SimConfig)."""

    # The ceiling camera (a straight-down pinhole) and its images.
    camera_height: float           # m above the floor
    camera_fovy: float             # deg, vertical field of view
    camera_x: float                # m, world position above the floor
    camera_y: float
    image_width: int               # px
    image_height: int
    render_samples: int            # MSAA samples; 4 smooths edges at about twice the render time
    # Physics and servos.
    timestep: float                # s, physics step
    quantize: bool                 # goals in servo ticks (the joint table's servo_tick)
    rate_limit: bool               # goals move at most at the joint velocity limit
    settle_time: float             # s of physics after reset() so the robot rests on its feet
    reset_noise: float             # rad, uniform noise on the joints and yaw at reset, drawn from seed
    friction_scale: tuple[float, ...]  # [lo, hi]: every geom's sliding friction x U(lo, hi), drawn at each reset
    friction_patch: float          # m; > 0: the scale is the floor's by place instead, squares this size each x U(lo, hi)
    mass_scale: tuple[float, ...]  # [lo, hi]: every body's mass and inertia x U(lo, hi), drawn at each reset
    marker_view_limit: float       # deg: a disc turned further from the camera is not seen
    # The robot as it differs from the model (config/variants.yaml names sets of
    # these): fixed for the plant's life, not drawn.
    servo_torque_scale: float      # every servo's stall torque and P gain x this (supply voltage, hot windings)
    servo_gain_scale: float        # every servo's P gain x this (compliance), torque limit unchanged
    joint_friction_scale: float    # every joint's friction loss x this (gears: wear, dry grease, cold)
    com_offset: tuple[float, ...]  # m, [x forward, y left]: the torso's centre of mass moved (a battery off-centre)
    seed: int
    seed_offset: int               # added to seed: rollout worker K draws from seed + K - 1

    def check(self) -> None:
        for name in ('camera_height', 'timestep', 'image_width', 'image_height'):
            require(getattr(self, name) > 0, f'{name} must be positive, got {getattr(self, name)}')
        require(0 < self.camera_fovy < 180, f'camera_fovy must be in (0, 180) deg, got {self.camera_fovy}')
        for name in ('render_samples', 'settle_time', 'reset_noise'):
            require(getattr(self, name) >= 0, f'{name} must be >= 0, got {getattr(self, name)}')
        for name in ('friction_scale', 'mass_scale'):
            r = getattr(self, name)
            require(len(r) == 2 and 0 < r[0] <= r[1],
                    f'{name} must be [lo, hi] with 0 < lo <= hi, got {list(r)}')
        require(len(self.com_offset) == 2 and all(abs(v) <= 0.05 for v in self.com_offset),
                f'com_offset must be [x, y] m, each within 0.05 (the torso is 0.075 in radius), '
                f'got {list(self.com_offset)}')
        require(0 <= self.marker_view_limit <= 90,
                f'marker_view_limit must be in [0, 90] deg, got {self.marker_view_limit}')

    def floor_view(self, height: float) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) m of the plane at `height` that the ceiling
        camera sees (straight down, vertical field of view camera_fovy)."""
        half_y = (self.camera_height - height) * math.tan(math.radians(self.camera_fovy) / 2)
        half_x = half_y * self.image_width / self.image_height
        return (self.camera_x - half_x, self.camera_x + half_x, self.camera_y - half_y, self.camera_y + half_y)


@dataclass(frozen=True)
class PacingSettings:
    """What the runtime reads (SnapbotSim, on top of the plant): the pacing to
    the wall clock, the idle world and the rest hold."""

    real_time_factor: float        # pace to the wall clock: 1 real time, r at most r times, 0 as fast as possible
    idle_time_factor: float        # the same between goals, idle_fast_time after a goal or a reset
    idle_fast_time: float          # s of sim time after a goal or a reset still paced at real_time_factor
    rest_hold: bool                # between goals, hold a robot at rest exactly (no integration, clock on)
    rest_time: float               # s of sim time every speed stays below its limit: at rest
    rest_joint_speed: float        # rad/s: every joint and the torso's turn slower than this
    rest_body_speed: float         # m/s: the torso slower than this

    def check(self) -> None:
        for name in ('real_time_factor', 'idle_time_factor', 'idle_fast_time',
                     'rest_time', 'rest_joint_speed', 'rest_body_speed'):
            require(getattr(self, name) >= 0, f'{name} must be >= 0, got {getattr(self, name)}')


@dataclass(frozen=True)
class SimConfig(NodeSettings, PacingSettings, PlantSettings):
    """Every setting of the simulation, as config/sim.yaml (its comments say
    what each means): the plant's (PlantSettings), the runtime's
    (PacingSettings) and sim_node's own below. No defaults here: the YAML
    holds them (SimConfig.from_values(), or SnapbotSim(**overrides))."""

    CONFIG = ('snapbot_sim', 'sim.yaml')
    # Bounds where a larger value only means a mistake (a rate of 1e9, a
    # 1e308 s settle), checked at start-up and declared to ROS.
    RANGES = {'seed_offset': (0, 1000), 'camera_height': (0.1, 20.0), 'image_width': (16, 8192),
              'image_height': (16, 8192), 'render_samples': (0, 16), 'timestep': (1e-5, 0.05),
              'real_time_factor': (0.0, 10_000.0), 'idle_time_factor': (0.0, 10_000.0),
              'idle_fast_time': (0.0, 600.0), 'settle_time': (0.0, 60.0), 'rest_time': (0.0, 60.0),
              'reset_noise': (0.0, 1.0), 'camera_rate': (0.0, 240.0), 'joint_state_rate': (0.0, 1000.0),
              'pose_rate': (0.0, 1000.0), 'clock_rate': (0.1, 10_000.0), 'camera_ahead': (1, 1000),
              'servo_torque_scale': (0.05, 5.0), 'servo_gain_scale': (0.05, 20.0),
              'joint_friction_scale': (0.0, 100.0), 'friction_patch': (0.0, 10.0)}
    # The compiled model, the pacing, the bus and the operator are made at start-up.
    READ_ONLY = frozenset({
        'camera_height', 'camera_fovy', 'camera_x', 'camera_y', 'image_width', 'image_height',
        'render_samples', 'timestep', 'quantize', 'rate_limit', 'real_time_factor', 'seed', 'seed_offset',
        'friction_patch',
        'servo_torque_scale', 'servo_gain_scale', 'joint_friction_scale', 'com_offset',
        'servo_bus', 'servo_model', 'servo_calibration_file', 'operator', 'operator_area',
        'operator_tilt', 'camera_ack_topic', 'camera_ahead', 'start_pose'})

    # sim_node: rates (Hz; 0 disables, except the clock's).
    camera_rate: float             # /camera/image_raw
    joint_state_rate: float        # /joint_states
    pose_rate: float               # /snapbot_sim/ground_truth_pose and /snapbot_sim/imu
    clock_rate: float              # /clock of sim time, under use_sim_time
    camera_ack_topic: str          # '' or where the localizer stamps each frame it processed (sim time: frames wait)
    camera_ahead: int              # frames sent but not yet processed, at most (with camera_ack_topic)
    # sim_node: the robot's stack against the sim.
    servo_bus: str                 # '' or the path of a pty where the servos answer as a Dynamixel bus
    servo_model: str               # that bus's control table (snapbot_driver: xl320, xm430_w210)
    servo_calibration_file: str    # '' = snapbot_driver's config/calibration.yaml
    operator: bool                 # carry a fallen or escaped robot back, as the person at it would
    operator_area: tuple[float, ...]  # m, xmin xmax ymin ymax: outside it the operator carries it back
    operator_tilt: float           # rad: tilted further, the robot has fallen
    start_pose: tuple[float, ...]  # m, m, rad: x, y, yaw where the robot stands when the node starts

    def check(self) -> None:
        PlantSettings.check(self)
        PacingSettings.check(self)
        require(self.clock_rate > 0, f'clock_rate must be positive, got {self.clock_rate}')
        for name in ('camera_rate', 'joint_state_rate', 'pose_rate'):
            require(getattr(self, name) >= 0, f'{name} must be >= 0, got {getattr(self, name)}')
        require(self.camera_ahead >= 1, f'camera_ahead must be >= 1, got {self.camera_ahead}')
        require(not self.servo_bus or self.real_time_factor == self.idle_time_factor == 1.0,
                'servo_bus: driver_node plays trajectories on the wall clock; run the sim with '
                'real_time_factor and idle_time_factor 1 and without use_sim_time')
        require(len(self.operator_area) == 4 and self.operator_area[0] < self.operator_area[1]
                and self.operator_area[2] < self.operator_area[3],
                f'operator_area must be [xmin, xmax, ymin, ymax] with min < max, got {list(self.operator_area)}')
        require(0 < self.operator_tilt <= math.pi, f'operator_tilt must be in (0, pi] rad, got {self.operator_tilt}')
        require(len(self.start_pose) == 3, f'start_pose must be [x, y, yaw], got {list(self.start_pose)}')
