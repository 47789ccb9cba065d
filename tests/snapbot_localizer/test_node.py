"""localizer_node as a separate process over real DDS: sim renders in on
/camera/image_raw, /snapbot/pose out with the image's stamp; covered markers
give no pose but a diagnostic; a camera device (a video file) as the source."""
import math
from pathlib import Path

import cv2
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import Image

from snapbot_ros.stamps import seconds, time_msg

pytestmark = pytest.mark.integration
sim_mod = pytest.importorskip('snapbot_sim.simulator')
CONFIG = Path(__file__).resolve().parents[2] / 'ros2_ws/src/snapbot_localizer/config/localizer.yaml'


@pytest.fixture(scope='module')
def sim():
    s = sim_mod.SnapbotSim()
    yield s
    s.close()


def image_msg(img, t):
    msg = Image(height=img.shape[0], width=img.shape[1], encoding='rgb8', step=img.shape[1] * 3,
                data=img.tobytes())
    msg.header.stamp = time_msg(t)
    msg.header.frame_id = 'ceiling_camera'
    return msg


def stamp_s(msg):
    return seconds(msg.header.stamp)


def yaw_of(pose):
    q = pose.orientation
    return 2 * math.atan2(q.z, q.w)


class Feed:
    """Publishes frames until the node has answered them (frames are sent best effort)."""

    def __init__(self, ros):
        self.ros = ros
        self.pub = ros.publisher(Image, '/camera/image_raw')
        self.poses = ros.collect(PoseStamped, '/snapbot/pose')
        self.diags = ros.collect(DiagnosticArray, '/diagnostics')
        ros.wait_for_subscribers(self.pub)
        self.t = 100.0
        self.sent = []   # stamps (sec, nanosec) of the frames published

    def send_until(self, img, condition, what, timeout=20.0):
        box = {'next': 0.0}

        def step():
            if condition():
                return True
            import time
            if time.monotonic() >= box['next']:
                self.t += 0.1
                msg = image_msg(img, self.t)
                self.sent.append((msg.header.stamp.sec, msg.header.stamp.nanosec))
                self.pub.publish(msg)
                box['next'] = time.monotonic() + 0.3
            return False
        self.ros.spin_until(step, timeout, what)

    def reasons(self):
        return [s.message for d in self.diags for s in d.status if s.name.startswith('snapbot_localizer')]


def render(sim, pose, hidden=()):
    m = sim.model
    saved = m.mat_rgba.copy()
    try:
        for c in hidden:
            m.mat_rgba[m.material(f'marker_{c}').id] = m.mat_rgba[m.material('plastic').id]
        sim.reset(*pose)
        return sim.render_camera()
    finally:
        m.mat_rgba[:] = saved


def test_pose_from_images_and_none_without_both_markers(ros, procs, sim):
    procs.launch('snapbot_localizer', 'localizer_node')
    feed = Feed(ros)
    truth = (0.31, -0.22, 2.4)
    good = render(sim, truth)
    feed.send_until(good, lambda: feed.poses, 'a pose')
    p = feed.poses[0]
    assert p.header.frame_id == 'floor'
    assert (p.header.stamp.sec, p.header.stamp.nanosec) in feed.sent   # the image's own time
    x, y, yaw = sim.body_pose()
    assert math.hypot(p.pose.position.x - x, p.pose.position.y - y) < 0.005
    assert abs(math.remainder(yaw_of(p.pose) - yaw, 2 * math.pi)) < math.radians(2)
    assert p.pose.position.z == 0.0 and p.pose.orientation.x == 0.0 and p.pose.orientation.y == 0.0

    for hidden, reason in ((('blue',), 'only yellow marker'), (('yellow', 'blue'), 'no marker')):
        first_t = feed.t + 0.1
        feed.send_until(render(sim, truth, hidden), lambda r=reason: r in feed.reasons(), f'diagnostic {reason!r}')
        # Frames already in flight may still be answered; give them time, then check.
        ros.spin_for(0.5)
        assert not [q for q in feed.poses if stamp_s(q) >= first_t - 1e-6], f'pose published with {hidden} covered'

    n = len(feed.poses)
    feed.send_until(good, lambda: len(feed.poses) > n and feed.reasons()[-1] == 'ok',
                    'a pose and an ok diagnostic once both markers are back')


def test_camera_device_source(ros, procs, sim, tmp_path):
    """The node opens the camera itself (here a video file through cv2.VideoCapture)."""
    path = str(tmp_path / 'cam.avi')
    out = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*'MJPG'), 10, (640, 480))
    assert out.isOpened()
    truth = (-0.25, 0.15, -0.8)
    frame = cv2.cvtColor(render(sim, truth), cv2.COLOR_RGB2BGR)
    for _ in range(200):
        out.write(frame)
    out.release()
    # Parameters from a YAML file, as on the robot: the shipped one with the source changed.
    params = yaml.safe_load(CONFIG.read_text())
    params['/**']['ros__parameters'].update(camera_device=path, camera_rate=10.0,
                                            publish_debug_image=True)
    (tmp_path / 'params.yaml').write_text(yaml.safe_dump(params))
    poses = ros.collect(PoseStamped, '/snapbot/pose')
    debug = ros.collect(Image, '/snapbot_localizer/debug_image')
    procs.launch('snapbot_localizer', 'localizer_node',
                 args=['--ros-args', '--params-file', str(tmp_path / 'params.yaml')])
    ros.spin_until(lambda: poses and debug, 30.0, 'a pose and a debug image from the camera device')
    assert poses[0].header.frame_id == 'floor'
    x, y, yaw = sim.body_pose()
    # JPEG compression moves the marker edges a little; still well within the 5 mm budget.
    assert math.hypot(poses[0].pose.position.x - x, poses[0].pose.position.y - y) < 0.005
    assert abs(math.remainder(yaw_of(poses[0].pose) - yaw, 2 * math.pi)) < math.radians(2)
    assert (debug[0].height, debug[0].width, debug[0].encoding) == (480, 640, 'bgr8')


def test_against_the_sim_node(ros, procs):
    """The graph: sim_node's camera feeds the localizer, whose pose matches the sim's ground truth."""
    try:
        procs.launch('snapbot_sim', 'sim_node')
    except FileNotFoundError as e:
        pytest.skip(str(e))
    procs.launch('snapbot_localizer', 'localizer_node')
    truth = ros.collect(PoseStamped, '/snapbot_sim/ground_truth_pose')
    poses = ros.collect(PoseStamped, '/snapbot/pose')
    ros.spin_until(lambda: len(poses) >= 3 and truth, 60.0, 'localizer poses while the sim runs')
    g = truth[-1].pose
    for p in poses[-3:]:
        assert p.header.frame_id == 'floor'
        assert math.hypot(p.pose.position.x - g.position.x, p.pose.position.y - g.position.y) < 0.005
        assert abs(math.remainder(yaw_of(p.pose) - yaw_of(g), 2 * math.pi)) < math.radians(2)
