"""sim_node over real DDS, in its own process: the action refuses every kind
of bad goal with its reason and without moving the robot, a good goal walks
it, cancel stops it, reset brings it home, and the camera image shows the
discs where the ground truth says they are."""
import math
import time
from pathlib import Path

import cv2
import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, Imu, JointState
from snapbot_interfaces.action import ExecuteTrajectory
from snapbot_interfaces.srv import ResetSim

from snapbot_description import load_joint_table
from snapbot_ros.stamps import seconds as stamp_s
from snapbot_ros.tilt import tilt
from snapbot_ros.trajectory_server import trajectory_msg
from snapbot_description import gaits
from snapbot_sim.simulator import SnapbotSim

pytestmark = pytest.mark.integration
ROOT = Path(__file__).resolve().parents[2]
TABLE = load_joint_table()
ACTION = '/snapbot/execute_trajectory'
POSE = '/snapbot_sim/ground_truth_pose'
IMU = '/snapbot_sim/imu'


def pose_of(msg: PoseStamped):
    o = msg.pose.orientation
    return np.array([msg.pose.position.x, msg.pose.position.y, 2 * math.atan2(o.z, o.w)])


def latest_pose(ros, after=None):
    """A ground-truth pose published after the call (or after stamp `after`)."""
    start = after or ros.node.get_clock().now()
    msg = ros.wait_for_message(PoseStamped, POSE, timeout=30.0,
                               predicate=lambda m: rclpy_time(m.header.stamp) > start.nanoseconds)
    return pose_of(msg)


def rclpy_time(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def goal_of(trajectory, repeats=3):
    t, q = trajectory
    return ExecuteTrajectory.Goal(trajectory=trajectory_msg(TABLE.names, t, q), repeats=repeats)


@pytest.fixture
def sim_node(procs):
    return procs.launch('snapbot_sim', 'sim_node', params={'camera_rate': 0.0})


def bad_goals():
    """(what is wrong, goal, words the refusal must contain)."""
    t, q = gaits.trot()
    names = list(TABLE.names)
    cases = []
    g = goal_of((t, q))
    g.trajectory.joint_names[0] = 'fl_ankle'
    cases.append(('unknown joint', g, "unknown joints ['fl_ankle']"))
    g = ExecuteTrajectory.Goal(trajectory=trajectory_msg(names[:-1], t, q[:, :-1]), repeats=3)
    cases.append(('missing joint', g, "missing joints ['rr_knee']"))
    bad = q.copy()
    bad[3, 2] = np.nan
    cases.append(('NaN', goal_of((t, bad)), 'point 3, joint fr_hip: position is nan'))
    tt = t.copy()
    tt[5] = tt[4]
    cases.append(('time not increasing', goal_of((tt, q)), 'must increase strictly: point 5'))
    bad = q.copy()
    bad[2, 0] = 1.0
    cases.append(('outside limits', goal_of((t, bad)), 'point 2, joint fl_hip: 1.0000 rad is outside the limits'))
    cases.append(('repeats 0', goal_of((t, q), repeats=0), 'repeats must be a whole number'))
    cases.append(('no points', ExecuteTrajectory.Goal(trajectory=trajectory_msg(names, [], []), repeats=1),
                  'no points'))
    home = np.tile(TABLE.home, (2, 1))
    cases.append(('1e5 s long', goal_of(([0.0, 1e5], home), repeats=1), 'longer than the'))
    return cases


def test_every_bad_goal_is_refused_with_its_reason_and_nothing_moves(ros, sim_node):
    client = ros.wait_for_action(ExecuteTrajectory, ACTION)
    joints = ros.collect(JointState, '/joint_states')
    before = latest_pose(ros)
    for what, goal, reason in bad_goals():
        status, result = ros.execute(client, goal)
        assert status == GoalStatus.STATUS_ABORTED, what
        assert not result.success, what
        assert result.message.startswith('refused:') and reason in result.message, (what, result.message)
        assert result.points_executed == 0, what
    after = latest_pose(ros)
    np.testing.assert_allclose(after, before, atol=1e-9)
    ros.spin_until(lambda: joints, 10.0, '/joint_states')
    assert list(joints[-1].name) == list(TABLE.names)
    np.testing.assert_allclose(joints[-1].position, TABLE.home, atol=0.03)


def test_good_goal_walks_forward_and_reset_brings_it_home(ros, sim_node):
    client = ros.wait_for_action(ExecuteTrajectory, ACTION)
    start = latest_pose(ros)
    poses = ros.collect(PoseStamped, POSE, 500, publishers=1)
    feedback = []
    status, result = ros.execute(client, goal_of(gaits.trot()), feedback=feedback)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    assert result.success and result.points_executed == 121
    assert list(result.joint_names) == list(TABLE.names)
    assert 0 < result.max_tracking_error == pytest.approx(max(result.joint_tracking_errors))
    # Feedback and result travel separately, and the client drops feedback that
    # comes after the result: the last one may be missing.
    assert feedback and [f.progress for f in feedback] == sorted(f.progress for f in feedback)
    end = latest_pose(ros)
    assert end[0] - start[0] > 0.05
    # The path came in sim time: 6 s at pose_rate 30 Hz, not a few wall-clock samples.
    path = np.array([pose_of(m) for m in poses])
    assert np.sum((path[:, 0] > start[0] + 0.01) & (path[:, 0] < end[0] - 0.01)) > 60
    reset = ros.wait_for_service(ResetSim, '/snapbot_sim/reset')
    response = ros.call(reset, ResetSim.Request())
    assert response.success, response.message
    home = latest_pose(ros)
    np.testing.assert_allclose(home, [0.0, 0.0, 0.0], atol=2e-3)


def test_cancel_stops_the_robot(ros, sim_node):
    client = ros.wait_for_action(ExecuteTrajectory, ACTION)
    feedback = []
    handle = ros.send_goal(client, goal_of(gaits.trot(), repeats=25), feedback)   # 50 s
    assert handle.accepted
    ros.spin_until(lambda: feedback, 30.0, 'first feedback')
    ros.wait_future(handle.cancel_goal_async(), 30.0, 'cancel response')
    status, result = ros.get_result(handle)
    assert status == GoalStatus.STATUS_CANCELED
    assert 0 < result.points_executed < 25 * 40
    stopped = latest_pose(ros)
    ros.spin_for(0.5)
    np.testing.assert_allclose(latest_pose(ros), stopped, atol=1e-9)


def marker_centroid(img, colour):
    hsv = cv2.cvtColor(img, cv2.COLOR_RGB2HSV)
    lo, hi = {'yellow': ((20, 150, 150), (35, 255, 255)), 'blue': ((100, 150, 150), (130, 255, 255))}[colour]
    m = cv2.moments(cv2.inRange(hsv, np.array(lo), np.array(hi)), binaryImage=True)
    return np.array([m['m10'] / m['m00'], m['m01'] / m['m00']])


def test_camera_image_shows_both_discs_where_the_ground_truth_says(ros, procs):
    camera = {'camera_height': 1.0, 'image_width': 320, 'image_height': 240}
    procs.launch('snapbot_sim', 'sim_node', params={'camera_rate': 5.0, **camera})
    client = ros.wait_for_action(ExecuteTrajectory, ACTION)
    frames = ros.collect(Image, '/camera/image_raw', 2, publishers=1)
    status, _ = ros.execute(client, goal_of(gaits.turn('left'), repeats=1))
    assert status == GoalStatus.STATUS_SUCCEEDED
    assert frames, 'no camera frames while the trajectory ran'
    done = ros.node.get_clock().now()
    x, y, yaw = latest_pose(ros, after=done)
    assert abs(yaw) > 0.2  # it turned: the check below is not of the start pose
    msg = ros.wait_for_message(Image, '/camera/image_raw', 30.0, qos=2,
                               predicate=lambda m: rclpy_time(m.header.stamp) > done.nanoseconds)
    assert (msg.encoding, msg.height, msg.width) == ('rgb8', 240, 320)
    img = np.frombuffer(bytes(msg.data), np.uint8).reshape(240, 320, 3)
    # Where the discs are at that pose: the same model and camera, in this process.
    model = SnapbotSim(**camera)
    model.reset(x, y, yaw)
    cam = model.camera_model()
    for colour, p in model.marker_positions_3d().items():
        np.testing.assert_allclose(marker_centroid(img, colour), cam.project(p), atol=1.0, err_msg=colour)


def test_fallen_robot_has_no_ground_truth_pose_but_its_tilt(ros, sim_node):
    from snapbot_description import make_plan
    model = SnapbotSim()
    model.execute(make_plan(TABLE.names, *gaits.flip(), 3, TABLE))
    assert model.last_run.tilt[-1] > math.radians(150) and not model.last_run.visible[-1], \
        'gaits.flip no longer flips this model: pick another seed'
    client = ros.wait_for_action(ExecuteTrajectory, ACTION)
    tilts = ros.collect(Imu, IMU, 1000, publishers=1)
    ros.spin_until(lambda: len(tilts) > 3, 10.0, 'tilt of the standing robot')
    assert all(tilt(m) < math.radians(5) for m in tilts)
    status, _ = ros.execute(client, goal_of(gaits.flip()))
    assert status == GoalStatus.STATUS_SUCCEEDED
    ros.spin_until(lambda: tilt(tilts[-1]) > math.radians(150), 10.0, 'the tilt of a robot on its back')
    poses = ros.collect(PoseStamped, POSE, 1000, publishers=1)
    count = len(tilts)
    ros.spin_for(1.0)
    assert len(tilts) > count + 5, 'tilt goes on at the pose rate'
    assert not poses, 'a ground-truth pose of a robot whose markers face the floor'
    reset = ros.wait_for_service(ResetSim, '/snapbot_sim/reset')
    assert ros.call(reset, ResetSim.Request()).success
    np.testing.assert_allclose(latest_pose(ros), [0.0, 0.0, 0.0], atol=2e-3)
    ros.spin_until(lambda: tilt(tilts[-1]) < math.radians(5), 10.0, 'upright again after the reset')


def test_robot_out_of_the_camera_view_has_no_pose_until_it_walks_in(ros, procs):
    # The view's left edge right of the origin: the blue (back) disc of a
    # robot at home is outside the image, a trot carries it in.
    procs.launch('snapbot_sim', 'sim_node', params={'camera_rate': 0.0, 'camera_x': 0.8})
    model = SnapbotSim(camera_x=0.8)
    assert not model.markers_visible()
    client = ros.wait_for_action(ExecuteTrajectory, ACTION)
    tilts = ros.collect(Imu, IMU, 1000, publishers=1)
    poses = ros.collect(PoseStamped, POSE, 1000, publishers=1)
    ros.spin_until(lambda: len(tilts) > 10, 10.0, 'tilt while out of view')
    assert not poses
    assert all(tilt(m) < math.radians(5) for m in tilts)
    status, _ = ros.execute(client, goal_of(gaits.trot()))
    assert status == GoalStatus.STATUS_SUCCEEDED
    ros.spin_until(lambda: len(poses) > 30, 10.0, 'poses once the robot walked into view')
    path = np.array([pose_of(m) for m in poses])
    # The back disc enters the view with the torso about 8.6 cm right of the origin.
    assert path[0, 0] > 0.07 and path[-1, 0] > path[0, 0] + 0.02



def test_run_node_graph_starts_a_sim_as_a_piece_of_that_graph(ros, procs):
    """`run_node.sh --graph sim` gives the sim train_sim.sh's settings: it is
    the clock. The same node on its own defaults is a wall-clock piece, no /clock."""
    clocks = ros.collect(Clock, '/clock', 100)
    alone = procs.run(['bash', str(ROOT / 'scripts' / 'run_node.sh'), 'snapbot_sim', 'sim_node'], 'alone')
    ros.wait_for_action(ExecuteTrajectory, ACTION)
    until = time.monotonic() + 1.5
    ros.spin_until(lambda: time.monotonic() > until, 5.0, 'a second and a half of the sim publishing')
    assert not clocks
    alone.stop()
    procs.run(['bash', str(ROOT / 'scripts' / 'run_node.sh'), '--graph', 'sim', 'snapbot_sim', 'sim_node',
               '--ros-args', '-p', 'real_time_factor:=5.0'], 'sim')
    ros.spin_until(lambda: len(clocks) > 5, 30.0, '/clock from the sim started with --graph sim')
    c = [stamp_s(m.clock) for m in clocks]
    assert c == sorted(c) and abs(time.time() - c[-1]) > 1e6  # sim time, not the wall clock


def test_use_sim_time_the_sim_is_the_clock_and_the_world_goes_on_between_goals(ros, procs):
    procs.launch('snapbot_sim', 'sim_node',
                 params={'use_sim_time': True, 'real_time_factor': 5.0, 'camera_rate': 0.0})
    client = ros.wait_for_action(ExecuteTrajectory, ACTION)
    clocks = ros.collect(Clock, '/clock', 1000, publishers=1)
    poses = ros.collect(PoseStamped, POSE, 1000, publishers=1)
    tilts = ros.collect(Imu, IMU, 1000, publishers=1)
    joints = ros.collect(JointState, '/joint_states', 1000, publishers=1)
    # Idle: the clock runs, poses come at the pose rate in sim time, stamped in sim time.
    ros.spin_until(lambda: len(poses) > 20 and len(joints) > 20, 30.0, 'idle poses and joint states')
    # The sim is the clock: its node sets its own ROS time and does not listen to /clock.
    assert [i.node_name for i in ros.node.get_subscriptions_info_by_topic('/clock')] == [ros.node.get_name()]
    c = [stamp_s(m.clock) for m in clocks]
    assert c == sorted(c) and c[-1] > c[0]
    assert abs(time.time() - c[-1]) > 1e6  # not the wall clock
    stamps = np.array([stamp_s(m.header.stamp) for m in poses])
    np.testing.assert_allclose(np.diff(stamps), 1 / 30.0, atol=0.0021)  # 2 ms physics steps
    assert c[0] - 0.1 < stamps[0] and stamps[-1] < c[-1] + 0.1
    # A tilt with every pose (each subscription has its own first message: compare where both ran).
    tilt_stamps = {rclpy_time(m.header.stamp) for m in tilts}
    both = [t for t in (rclpy_time(m.header.stamp) for m in poses) if min(tilt_stamps) <= t <= max(tilt_stamps)]
    assert len(both) > 10 and set(both) <= tilt_stamps
    # A goal that ends before the servos get there: they still get there after it.
    home, last = TABLE.home.copy(), TABLE.home.copy()
    last[0] = TABLE.lower[0] * 0.8
    status, result = ros.execute(client, goal_of(([0.0, 0.1], [home, last]), repeats=1))
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    ros.spin_until(lambda: joints and stamp_s(joints[-1].header.stamp) > c[-1] + 2.0, 30.0,
                   'two more seconds of sim time')
    assert abs(joints[-1].position[0] - last[0]) < 0.02, 'the servo did not go on to its last goal'
    # A reset puts the robot home and the clock does not go back.
    before = stamp_s(clocks[-1].clock)
    reset = ros.wait_for_service(ResetSim, '/snapbot_sim/reset')
    response = ros.call(reset, ResetSim.Request())
    assert response.success, response.message
    n = len(clocks)
    ros.spin_until(lambda: len(clocks) > n + 5, 30.0, '/clock after the reset')
    c = [stamp_s(m.clock) for m in clocks]
    assert c == sorted(c) and c[-1] > before
    # The reply says when the reset was: every joint state stamped later is the
    # robot at home, the last one stamped no later the robot where the goal left it.
    at = stamp_s(response.stamp)
    assert at >= before - 1e-9, response.message  # a reset takes no time
    ros.spin_until(lambda: stamp_s(joints[-1].header.stamp) > at + 0.1, 30.0, 'joint states after the reset')
    later = [m.position[0] for m in joints if stamp_s(m.header.stamp) > at + 1e-6]
    earlier = [m.position[0] for m in joints if stamp_s(m.header.stamp) <= at + 1e-6]
    assert later and max(abs(q - home[0]) for q in later) < 0.02
    assert earlier and abs(earlier[-1] - last[0]) < 0.02
