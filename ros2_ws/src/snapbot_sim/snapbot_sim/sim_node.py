"""sim_node: SnapbotSim on ROS, standing in for the driver and the ceiling camera.

Offers what the driver offers (/snapbot/execute_trajectory, /joint_states)
plus /snapbot_sim/ground_truth_pose (only while the camera could see the
markers), /snapbot_sim/imu (the torso's orientation, always), /camera/image_raw (+ camera_info)
and /snapbot_sim/reset (and, with camera_ack_topic under use_sim_time,
takes the localizer's per-frame stamps: frame_gate). Parameters: config/sim.yaml (settings.SimConfig); a
rate, settle_time, reset_noise, marker_view_limit and the
friction and mass ranges (at the next reset) can change while it runs, the rest
is read-only.

Two ways to keep time:
- ``use_sim_time: false`` (default): the physics runs only inside a goal, as
  fast as `real_time_factor` lets it; poses and frames come every 1/rate s of
  sim time while a goal runs (a fast episode still has its path) and of wall
  time otherwise, stamped with the wall clock.
- ``use_sim_time: true``: the sim is the clock. Its physics keeps running
  between goals (servos holding their last goal), at `real_time_factor` for
  `idle_fast_time` after a goal or a reset and at `idle_time_factor` after
  that, it publishes /clock, and everything it publishes comes at its rate in
  sim time and is stamped in sim time, idle or not. A robot at rest between
  goals is held exactly (rest_hold), the reset leaves it held, the
  publishing grid restarts at each goal and the action result says when the
  goal started in sim time, so that a run does not depend on the wall clock
  (docs/speed.md, reproducibility).
With ``servo_bus`` set to a path, the sim stands in for the robot's servos
instead of its driver: the eight servos answer as a Dynamixel Protocol 2.0
bus on a pty linked at that path (servo_bus.SimServoBus), driver_node runs
on it unchanged and offers the action and /joint_states, and the physics
runs in real time on the wall clock. ``operator`` puts a fallen or escaped
robot back (carry_back.CarryBack), as the person at the robot would, when the
reward node calls for one.
Frames are rendered in one thread of their own: the GL context is bound to
the thread that made it.

ROS surface (names relative):

| endpoint | type | when |
| --- | --- | --- |
| snapbot/execute_trajectory | snapbot_interfaces/ExecuteTrajectory | action server; not with servo_bus (driver_node's) |
| joint_states | sensor_msgs/JointState | published; not with servo_bus |
| snapbot_sim/ground_truth_pose | geometry_msgs/PoseStamped | published while the camera sees the markers |
| snapbot_sim/imu | sensor_msgs/Imu | published: the torso's orientation |
| camera/image_raw, camera/camera_info | sensor_msgs/Image, CameraInfo | published at camera_rate (0: none) |
| snapbot_sim/reset | snapbot_interfaces/ResetSim | service |
| clock | rosgraph_msgs/Clock | published under use_sim_time |
| [camera_ack_topic] | std_msgs/Header | subscribed: the localizer's frames (frame gate) |
| snapbot_sim/servo_fault | std_msgs/String | subscribed with servo_bus: a servo to silence (tests) |
| snapbot/operator | snapbot_interfaces/OperatorCall | subscribed with operator (latched): the reward node's call |
"""
import math
import queue
import threading
import time

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rclpy.time import Time as RosTime
from rclpy.timer import Timer
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, Imu, JointState
from snapbot_interfaces.msg import OperatorCall
from snapbot_interfaces.srv import ResetSim
from std_msgs.msg import Header, String

from snapbot_ros.floor_pose import FloorPoseWire
from snapbot_ros.frames import CAMERA_FRAME
from snapbot_ros.intake import drop_clock_subscription
from snapbot_ros.node_main import run_node
from snapbot_ros.node_parameters import ParameterSettings
from snapbot_ros.operator import OPERATOR_QOS, OPERATOR_TOPIC
from snapbot_ros.settings import require
from snapbot_ros.stamps import seconds, time_msg
from snapbot_ros.tilt import ImuWire
from snapbot_ros.trajectory_server import TrajectoryActionServer
from snapbot_ros.wire import Wire
from snapbot_sim.frame_gate import FrameGate
from snapbot_sim.settings import SimConfig
from snapbot_sim.simulator import SnapbotSim


class SimNode(Node):
    def __init__(self):
        super().__init__('sim')
        self.p = ParameterSettings(self, SimConfig, self.on_settings, self.check_settings)
        p = self.p.value
        self.sim_time = bool(self.get_parameter('use_sim_time').value)
        bus = p.servo_bus
        if bus and self.sim_time:
            raise ValueError('servo_bus: driver_node plays trajectories on the wall clock; '
                             'run the sim without use_sim_time')
        if not self.sim_time and p.real_time_factor != 1.0:
            self.get_logger().warning(
                f'real_time_factor {p.real_time_factor:g} on the wall clock: poses are stamped '
                'in wall time while the physics runs at another pace, so pose gaps (markers lost, '
                'a walk out of view) are not what they seem. Score episodes under use_sim_time '
                '(scripts/start_graph.sh sim) or at real_time_factor 1.')
        self.sim = SnapbotSim(p)
        if any(p.start_pose):
            self.sim.reset(*p.start_pose, rest=True)
        self.cam = self.sim.camera_model()
        # Physics between goals: the world goes on (sim time, a bus), or stands still.
        self.free_running = self.sim_time or bool(bus)
        timers = MutuallyExclusiveCallbackGroup()
        self.bus = None
        if bus:
            from snapbot_sim.servo_bus import SimServoBus
            self.bus = SimServoBus(self.sim, p.servo_model, p.servo_calibration_file, bus).start()
            self.create_subscription(String, 'snapbot_sim/servo_fault', self.on_servo_fault, 10)
            self.get_logger().info(f'servo bus ({p.servo_model}) on {self.bus.emulator.port}, linked at {bus}')
        self.carry = None
        if p.operator:
            from snapbot_sim.carry_back import CarryBack
            self.carry = CarryBack(p.operator_area, p.operator_tilt, on_call=True)
            self.sim.add_observer(0.25, self.carry_back)
            self.create_subscription(OperatorCall, OPERATOR_TOPIC, self.on_operator_call, OPERATOR_QOS)
        self.joint_pub = self.create_publisher(JointState, 'joint_states', 10) if not bus else None
        # The high-rate messages go out as bytes written in place (snapbot_ros.wire):
        # a message object's conversion cost twice its publishing.
        n = len(self.sim.table.names)
        self.joint_wire = Wire(JointState(name=list(self.sim.table.names), position=[0.0] * n, velocity=[0.0] * n),
                               'header.stamp.sec', 'header.stamp.nanosec', 'position', 'velocity')
        # Deep: a fast run sends its whole path (6 s at pose_rate) in a burst.
        self.pose_pub = self.create_publisher(PoseStamped, 'snapbot_sim/ground_truth_pose', 1000)
        self.imu_pub = self.create_publisher(Imu, 'snapbot_sim/imu', 1000)
        self.pose_wire, self.imu_wire = FloorPoseWire(), ImuWire()
        self.image_pub = self.create_publisher(Image, 'camera/image_raw', 2)
        self.info_pub = self.create_publisher(CameraInfo, 'camera/camera_info', 2)
        self.create_service(ResetSim, 'snapbot_sim/reset', self.on_reset, callback_group=timers)
        # With a servo bus, driver_node offers the action and the joint states.
        # Its goals' start in sim time is the stamps' clock only under use_sim_time.
        self.server = (TrajectoryActionServer(self, self.sim, self.sim.table, player_clock=self.sim_time,
                                              own_thread=True) if not bus else None)
        # What each rate paces (sim-time observers, wall-clock timers): changed with it.
        self.paced: dict[str, list] = {k: [] for k in RATES}

        def every(rate: str, callback, timer: bool = False):
            period = 1.0 / getattr(p, rate)
            self.paced[rate].append(self.create_timer(period, callback, timers) if timer
                                    else self.sim.add_observer(period, callback))
        if self.sim_time:
            self.clock_pub = self.create_publisher(Clock, 'clock', 10)
            self.clock_wire = Wire(Clock(), 'clock.sec', 'clock.nanosec')
            self.next_clock = Capped('clock_rate')
            self.sim.after_steps(self.publish_clock)
            self.own_clock()
        if p.joint_state_rate > 0 and not bus:
            if self.free_running:
                self.next_joints = Capped('joint_state_rate')
                self.sim.after_steps(self.fast_joints)
            else:
                every('joint_state_rate', self.publish_joints, timer=True)
        if p.pose_rate > 0:
            # Sim time while running, so a fast episode still has a full path.
            every('pose_rate', lambda _sim: self.publish_pose())
            if not self.free_running:
                every('pose_rate', self.idle_pose, timer=True)
        self.frames: queue.Queue = queue.Queue(maxsize=1)
        self.renderer = None
        self.gate = None
        if p.camera_rate > 0 and self.sim_time and p.camera_ack_topic:
            acks = self.create_subscription(Header, p.camera_ack_topic,
                                            lambda m: self.gate.answered(seconds(m.stamp)), 10)
            self.gate = FrameGate(p.camera_ahead, GATE_TIMEOUT, connected=lambda: acks.get_publisher_count() > 0)
        if p.camera_rate > 0:
            every('camera_rate', self.sim_frame)
            if not self.free_running:
                every('camera_rate', self.idle_frame, timer=True)
            self.renderer = threading.Thread(target=self.render_loop, name='render', daemon=True)
            self.renderer.start()
        self.stopping = threading.Event()
        self.physics = None
        if self.free_running:
            self.physics = threading.Thread(target=self.physics_loop, name='physics', daemon=True)
            self.physics.start()

    def check_settings(self, old: SimConfig, new: SimConfig) -> None:
        """A rate can change while running, not start or stop what it paces."""
        for rate in RATES:
            was, now = getattr(old, rate), getattr(new, rate)
            require((was > 0) == (now > 0), f'{rate}: {was} -> {now} would start or stop its publisher, '
                    'which is set up at start-up; restart the sim for that')

    def on_settings(self, old: SimConfig, new: SimConfig) -> None:
        with self.sim.lock:
            self.sim.config = new  # settle_time, reset_noise, marker_view_limit: read where used
            for rate in RATES:
                if getattr(new, rate) != getattr(old, rate):
                    for paced in self.paced[rate]:
                        if isinstance(paced, Timer):
                            paced.timer_period_ns = int(round(1e9 / getattr(new, rate)))
                        else:
                            paced.period = 1.0 / getattr(new, rate)

    def own_clock(self):
        """The sim is the clock: its node's ROS time (the action server's
        stamps and timers) is set where /clock is published, not taken from
        its own /clock topic. That subscription woke this node's executor
        for every /clock message, and its Python took the GIL from the
        physics: a 6 s goal took 4 times as long as the physics alone."""
        drop_clock_subscription(self)
        self.get_clock().set_ros_time_override(RosTime.from_msg(time_msg(self.sim.clock)))

    def physics_loop(self):
        """Between goals the world goes on: servos hold their last goal, a robot
        left tipping falls. A goal's execute() steps the physics itself."""
        while not self.stopping.is_set():
            try:
                if not self.sim.idle(IDLE_CHUNK):
                    time.sleep(0.002)  # a goal is executing
            except Exception:  # rclpy's RCLError once the context is shut down
                if self.context.ok():
                    raise
                return  # Ctrl-C shut the context down before shutdown() stopped this thread

    def stamp(self) -> Time:
        """Now: the sim's clock (use_sim_time) or the wall clock."""
        if not self.sim_time:
            return self.get_clock().now().to_msg()
        return time_msg(self.sim.clock)

    def on_operator_call(self, msg: OperatorCall):
        """The reward node asks for the person at the robot: the operator comes."""
        if msg.source == 'reward':
            self.carry.called = msg.needed

    def carry_back(self, sim):
        carried = self.carry.carried
        self.carry(sim)
        if self.carry.carried > carried:
            self.get_logger().info(f'operator: robot carried back to {self.carry.home} '
                                   f'({self.carry.carried} times so far)')

    def on_servo_fault(self, msg: String):
        """Faults on request, as the emulator's stdin takes them: silent ID,
        error ID [BITS], garble ID, clear."""
        answer = self.bus.emulator.command(msg.data)
        log = self.get_logger().info if answer == 'ok' else self.get_logger().warning
        log(f'servo fault {msg.data!r}: {answer}')

    def publish_clock(self, sim):
        now = sim.clock
        if self.next_clock.due(now, self.p.value):
            stamp = time_msg(now)
            self.get_clock().set_ros_time_override(RosTime.from_msg(stamp))
            self.clock_pub.publish(self.clock_wire.pack(stamp.sec, stamp.nanosec))

    def fast_joints(self, sim):
        if self.next_joints.due(sim.clock, self.p.value):
            self.publish_joints()

    def publish_joints(self):
        with self.sim.lock:  # guards the wire's bytes written over
            q, dq = self.sim.joint_state()
            stamp = self.stamp()
            self.joint_pub.publish(self.joint_wire.pack(stamp.sec, stamp.nanosec, q, dq))

    def publish_pose(self):
        """The ground truth only while the camera could see both discs (a fallen
        robot's face away, a robot off the floor's view is not there); the
        physics' orientation of the torso always, stamped alike, so that a fall
        is named by its cause and put in the episode it belongs to."""
        with self.sim.lock:  # an observer holds it anyway; here it guards the wires' bytes written over
            stamp = self.stamp()
            if self.sim.markers_visible():
                self.pose_pub.publish(self.pose_wire(*self.sim.body_pose(), stamp))
            self.imu_pub.publish(self.imu_wire(self.sim.orientation(), stamp))

    def sim_frame(self, sim):
        frame = self.frame()
        if self.bus is not None:
            # The real-time world of the robot's stack waits for no camera: a
            # frame the renderer cannot take now is dropped, as a camera's would be.
            try:
                self.frames.put_nowait(frame)
            except queue.Full:
                pass
            return
        sim.defer(lambda: self.queue_frame(frame))  # wait outside the sim's lock

    def queue_frame(self, frame):
        if self.gate is not None:
            self.gate.send(seconds(frame[0]))  # and for the localizer (frame_gate)
        try:  # waits for the renderer: frames in sim time are not dropped
            self.frames.put(frame, timeout=2.0)
        except queue.Full:
            self.get_logger().warning('renderer stalled: camera frame dropped')

    def idle_pose(self):
        if not self.sim.running:
            self.publish_pose()

    def idle_frame(self):
        if not self.sim.running:
            try:
                self.frames.put_nowait(self.frame())
            except queue.Full:  # the renderer is behind: skip a wall-clock frame
                pass

    def frame(self):
        """(stamp, qpos): the image is stamped with when its state was, not when it was drawn."""
        with self.sim.lock:
            return self.stamp(), self.sim.snapshot()[1]

    def render_loop(self):
        from snapbot_sim.render_process import RenderProcess
        renderer = RenderProcess(self.sim.config)  # drawing holds the GIL: not in this process
        h, w, c = self.sim.config.image_height, self.sim.config.image_width, self.cam
        while (item := self.frames.get()) is not None:
            stamp, qpos = item
            data = renderer.render(qpos)
            header = Header(stamp=stamp, frame_id=CAMERA_FRAME)
            try:
                self.image_pub.publish(Image(header=header, height=h, width=w, encoding='rgb8',
                                             step=3 * w, data=data))
                self.info_pub.publish(CameraInfo(
                    header=header, height=h, width=w, distortion_model='plumb_bob', d=[0.0] * 5,
                    k=c.K.ravel().tolist(), r=[1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0],
                    p=[c.fx, 0.0, c.cx, 0.0, 0.0, c.fy, c.cy, 0.0, 0.0, 0.0, 1.0, 0.0]))
            except Exception:  # rclpy's RCLError once the context is shut down
                if self.context.ok():
                    raise
                break  # shut down while this frame was drawn
        renderer.close()

    def on_reset(self, _request, response):
        if self.sim.running:
            response.success, response.message = False, 'a trajectory is executing; cancel it first'
            return response
        with self.sim.lock:  # when it was, before the physics goes on
            self.sim.reset(rest=True)
            at = seconds(self.stamp())
        friction, mass = self.sim.dynamics
        response.success = True
        # The reset takes no sim time, so a joint state from just before it can
        # carry the same stamp as one after: the caller waits for a later one.
        response.stamp, response.friction_scale, response.mass_scale = time_msg(at), friction, mass
        response.message = f'home pose at (0, 0, 0), friction x{friction:.3f}, mass x{mass:.3f}'
        self.publish_pose()
        return response

    def shutdown(self):
        self.stopping.set()
        if self.physics is not None:
            self.physics.join(timeout=5.0)
        if self.bus is not None:
            self.bus.close()
        if self.renderer is not None:
            while True:  # make room for the sentinel
                try:
                    self.frames.put_nowait(None)
                    break
                except queue.Full:
                    self.frames.get_nowait()
            self.renderer.join(timeout=5.0)


#: s of sim time the physics thread steps between looks at whether a goal started
#: (a goal waits for the chunk in progress: under a millisecond of wall time).
IDLE_CHUNK = 0.05
#: s of wall time a camera frame waits at most for the localizer's answer to an earlier one.
GATE_TIMEOUT = 0.5
#: s of wall time at least between /clock (and, under use_sim_time, /joint_states) messages.
WALL_PERIOD = 0.0025
#: The settings that pace a publisher.
RATES = ('camera_rate', 'joint_state_rate', 'pose_rate', 'clock_rate')


class Capped:
    """When a message kept to its rate in sim time but to at most one every
    WALL_PERIOD of wall time is due: each node's TimeSource takes every /clock
    message in Python, and far faster than real time 100 Hz of sim time would
    be thousands a second for every node; the reward node needs only the
    latest joint state. Asked after each run of physics steps
    (SnapbotSim.after_steps), not on a grid of sim time: what the clock reads
    between poses changes no result, and a grid would cut the physics into a
    MuJoCo call every 1/rate s."""

    def __init__(self, rate: str):
        self.rate, self.sim_next, self.wall_last = rate, -math.inf, -math.inf

    def due(self, sim_time: float, settings) -> bool:
        now = time.monotonic()
        if sim_time < self.sim_next - 1e-9 or now - self.wall_last < WALL_PERIOD:
            return False
        self.sim_next, self.wall_last = sim_time + 1.0 / getattr(settings, self.rate), now
        return True


def main():
    # One thread: goals run in threads of their own (TrajectoryActionServer
    # own_thread). rclpy's multi-threaded executor spun a core re-dispatching
    # work that waited for a pool thread (docs/speed.md).
    run_node(SimNode)


if __name__ == '__main__':
    main()
