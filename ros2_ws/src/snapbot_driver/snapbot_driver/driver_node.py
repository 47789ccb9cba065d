"""driver_node: the servo player behind /snapbot/execute_trajectory.

Only wiring: parameters (config/driver.yaml, player.DriverSettings) and:

| endpoint | type | role |
| --- | --- | --- |
| snapbot/execute_trajectory | snapbot_interfaces/ExecuteTrajectory | action server: a trajectory, open loop |
| joint_states | sensor_msgs/JointState | published at state_rate |
| ~/set_torque | std_srvs/SetBool | service: torque on or off |
| ~/go_home | std_srvs/Trigger | service: slow move to the joint table's home pose |
| /diagnostics | diagnostic_msgs/DiagnosticArray | each servo's temperature, voltage and load (health_rate) |
"""

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from snapbot_description import load_joint_table
from snapbot_driver.health import STALE
from snapbot_driver.player import DriverSettings, player_from_params
from snapbot_ros.node_main import run_node
from snapbot_ros.node_parameters import ParameterSettings
from snapbot_ros.trajectory_server import TrajectoryActionServer


class DriverNode(Node):
    def __init__(self):
        super().__init__('snapbot_driver')
        self.p = ParameterSettings(self, DriverSettings, self.on_settings)
        params = self.p.value
        self.table = load_joint_table()
        self.servos = player_from_params(params, self.table).start()
        group = ReentrantCallbackGroup()
        self.server = TrajectoryActionServer(self, self.servos, self.table, callback_group=group)
        self.joint_pub = self.create_publisher(JointState, 'joint_states', 10)
        self.create_timer(1.0 / params['state_rate'], self.publish_joint_state)
        self.create_service(SetBool, '~/set_torque', self.on_set_torque, callback_group=group)
        self.create_service(Trigger, '~/go_home', self.on_go_home, callback_group=group)
        self._last_status = None
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, 'diagnostics', 10)  # /diagnostics unless namespaced
        if params['health_rate'] > 0:
            self.create_timer(1.0 / params['health_rate'], self.publish_diagnostics)
        self.get_logger().info(f"servo bus {params['port']} ({params['servo_model']}, "
                               f"ids {list(self.servos.cal.ids)})")

    def on_settings(self, _old: DriverSettings, new: DriverSettings) -> None:
        self.servos.cfg = new  # speeds, fault handling: from the next use on

    def publish_joint_state(self):
        state, message, torque = self.servos.status()
        if (state, message) != self._last_status:
            self._last_status = (state, message)
            self.get_logger().info(f'driver {state.value}: {message} (torque {"on" if torque else "off"})')
        q, dq = self.servos.joint_state()
        if not np.isfinite(q).all():  # nothing known yet: publish nothing
            return
        msg = JointState(name=list(self.table.names), position=q.tolist(), velocity=dq.tolist())
        msg.header.stamp = self.get_clock().now().to_msg()
        self.joint_pub.publish(msg)

    def publish_diagnostics(self):
        """One status a servo: the level and message of its last health read
        (taken between goals: while a trajectory plays, the one before it)."""
        health = self.servos.health()
        limits = self.p.value.health_limits
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        for h in health:
            level, text = h.judge(limits)
            msg.status.append(DiagnosticStatus(
                level=bytes([level]), name=f'snapbot_driver: servo {h.dxl_id} ({h.joint})',
                hardware_id=f'dynamixel {h.dxl_id}', message=text,
                values=[KeyValue(key='temperature_c', value=f'{h.temperature:.0f}'),
                        KeyValue(key='voltage_v', value=f'{h.voltage:.1f}'),
                        KeyValue(key='load', value=f'{h.load:.3f}')]))
        if not health:
            msg.status.append(DiagnosticStatus(level=bytes([STALE]), name='snapbot_driver: servos',
                                               message='no health read yet', hardware_id='dynamixel'))
        self.diagnostics_pub.publish(msg)

    def on_set_torque(self, request, response):
        response.success, response.message = self.servos.set_torque(bool(request.data))
        return response

    def on_go_home(self, _request, response):
        response.success, response.message = self.servos.go_home()
        return response

    def destroy_node(self):
        self.servos.shutdown()
        super().destroy_node()


def main():
    run_node(DriverNode, threads=4)  # a refused setting or calibration: ValueError, exit 2


if __name__ == '__main__':
    main()
