"""localizer_node: camera images in, /snapbot/pose out (geometry_msgs/PoseStamped).

Only wiring: parameters -> snapbot_localizer.localizer.Localizer, images from
/camera/image_raw (or a camera device the node opens itself when
``camera_device`` is set), the pose stamped with the image's time in frame
``floor``; a frame without a trustworthy pose publishes nothing but a
diagnostic on /diagnostics. Every frame processed is stamped on
snapbot_localizer/frame (std_msgs/Header, the image's stamp).

ROS surface (names relative but /diagnostics):

| endpoint | type | role |
| --- | --- | --- |
| camera/image_raw | sensor_msgs/Image | subscribed (not with camera_device) |
| snapbot/pose | geometry_msgs/PoseStamped | published: a trustworthy pose of a frame |
| snapbot_localizer/tilt | sensor_msgs/Imu | published with each pose: the markers' tilt (its lower bound) |
| /diagnostics | diagnostic_msgs/DiagnosticArray | published: why a frame has none |
| snapbot_localizer/frame | std_msgs/Header | published: each frame processed |
| snapbot_localizer/debug_image | sensor_msgs/Image | published with publish_debug_image |
| /clock | rosgraph_msgs/Clock | subscribed (*) under use_sim_time |

(*) On /localizer_intake, a second node of this process (snapbot_ros.intake),
taken as each image comes.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Image, Imu
from std_msgs.msg import Header

from snapbot_localizer.detector import MarkerDetector, draw_markers
from snapbot_localizer.localizer import Localizer, LocalizerSettings
from snapbot_ros.floor_pose import floor_pose_msg
from snapbot_ros.frames import CAMERA_FRAME
from snapbot_ros.intake import Intake
from snapbot_ros.node_main import run_node
from snapbot_ros.node_parameters import ParameterSettings
from snapbot_ros.stamps import seconds
from snapbot_ros.tilt import marker_tilt_msg

_ORDER = {'rgb8': ('rgb', 3), 'bgr8': ('bgr', 3), 'rgba8': ('rgb', 4), 'bgra8': ('bgr', 4)}


def image_to_array(msg: Image) -> tuple[np.ndarray, str]:
    order, ch = _ORDER[msg.encoding]
    rows = np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.step)
    return rows[:, :msg.width * ch].reshape(msg.height, msg.width, ch)[:, :, :3], order


class LocalizerNode(Node):
    def __init__(self):
        super().__init__('localizer')
        self.p = ParameterSettings(self, LocalizerSettings, self.on_settings)
        p = self.p.value
        self.localizer = Localizer(p.calibration(), p)
        self.pose_pub = self.create_publisher(PoseStamped, 'snapbot/pose', 10)
        self.tilt_pub = self.create_publisher(Imu, 'snapbot_localizer/tilt', 10)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        # Every frame processed, pose or not, by its image's stamp: the sim's camera
        # in sim time waits for these (snapbot_sim.frame_gate).
        self.frame_pub = self.create_publisher(Header, 'snapbot_localizer/frame', 10)
        self.debug_pub = (self.create_publisher(Image, 'snapbot_localizer/debug_image', 1)
                          if p.publish_debug_image else None)
        self.counts = {'frames': 0, 'poses': 0}
        self.last_reason = ''
        # Under use_sim_time the ROS time (the diagnostics' timer and stamps;
        # poses carry their images' stamps) from the latest /clock as each
        # image comes: through the executor, the fast sim's 400 /clock a wall
        # second were a tenth of a core (snapbot_ros.intake).
        self.intake = Intake(self)
        self.intake.take_clock()
        self.create_timer(1.0, self.publish_diagnostics)
        device = p.camera_device
        if device:
            self.cap = cv2.VideoCapture(int(device) if device.isdigit() else device)
            if not self.cap.isOpened():
                raise RuntimeError(f'cannot open camera device {device!r}')
            self.create_timer(1.0 / p.camera_rate, self.on_device)
        else:
            self.cap = None
            self.create_subscription(Image, 'camera/image_raw', self.on_image, self.image_qos())
        calibration = p.calibration_file or "the sim camera's (calibration_sim.yaml)"
        self.get_logger().info(f'calibration {calibration}; images from {device or "/camera/image_raw"}')

    def on_settings(self, _old: LocalizerSettings, new: LocalizerSettings) -> None:
        """Detector thresholds and plausibility limits apply from the next frame
        (images and parameters are served by one thread)."""
        self.localizer.settings = new
        self.localizer.detector = MarkerDetector(new.detector_config())

    def image_qos(self) -> QoSProfile:
        """Reliable by default: a best-effort 640x480 frame travels as many UDP
        fragments, and on a loaded host about a third of the sim's frames were
        lost that way. 'best_effort' for a camera driver that only offers it."""
        if self.p['image_reliability'] == 'best_effort':
            return qos_profile_sensor_data
        return QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE)

    def on_image(self, msg: Image) -> None:
        self.intake.take()
        try:
            img, order = image_to_array(msg)
        except (KeyError, ValueError) as e:
            self.report(f'unusable image ({msg.encoding}, {msg.width}x{msg.height}): {e}')
            return
        self.process_frame(img, order, msg.header.stamp, msg.header)

    def on_device(self) -> None:
        ok, frame = self.cap.read()
        if not ok:
            self.report('camera device gave no frame')
            return
        self.process_frame(frame, 'bgr', self.get_clock().now().to_msg(), None)

    def process_frame(self, img, order, stamp, header) -> None:
        est = self.localizer.process(img, seconds(stamp), order)
        self.counts['frames'] += 1
        self.frame_pub.publish(Header(stamp=stamp, frame_id=header.frame_id if header else CAMERA_FRAME))
        if est.ok:
            self.counts['poses'] += 1
            self.pose_pub.publish(floor_pose_msg(est.x, est.y, est.yaw, stamp=stamp))
            if math.isfinite(est.tilt):
                self.tilt_pub.publish(marker_tilt_msg(est.yaw, est.tilt, stamp))
        if est.reason != self.last_reason:
            self.report(est.reason, ok=est.ok)
        if self.debug_pub is not None:
            text = f'x {est.x:.3f} y {est.y:.3f} yaw {math.degrees(est.yaw):.1f}' if est.ok else est.reason
            dbg = draw_markers(np.ascontiguousarray(img), est.markers, text)
            out = Image(height=dbg.shape[0], width=dbg.shape[1], encoding=f'{order}8',
                        step=dbg.shape[1] * 3, data=dbg.tobytes())
            out.header.stamp, out.header.frame_id = stamp, header.frame_id if header else CAMERA_FRAME
            self.debug_pub.publish(out)

    def shutdown(self) -> None:
        if self.cap is not None:
            self.cap.release()

    def report(self, reason: str, ok: bool = False) -> None:
        if not ok:
            self.get_logger().warn(f'no pose: {reason}', throttle_duration_sec=2.0)
        self.last_reason = reason
        self.publish_diagnostics()

    def publish_diagnostics(self) -> None:
        ok = self.last_reason.startswith(('ok', 'reacquired'))
        st = DiagnosticStatus(level=DiagnosticStatus.OK if ok else DiagnosticStatus.WARN,
                              name='snapbot_localizer: marker pose', hardware_id='ceiling camera',
                              message=self.last_reason or 'no image yet')
        st.values = [KeyValue(key=k, value=str(v)) for k, v in self.counts.items()]
        msg = DiagnosticArray(status=[st])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(msg)


def main():
    run_node(LocalizerNode)


if __name__ == '__main__':
    main()
