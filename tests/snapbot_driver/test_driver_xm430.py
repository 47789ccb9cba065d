"""driver_node started fresh per test: on the XM430-W210 control table
(4-byte goals, 4096 ticks a turn) with a hardware error reported by servo
id, and with a configuration it must refuse."""
import pytest
from snapbot_interfaces.action import ExecuteTrajectory

from harness.driver_rig import IDS, NAMES, SERVO_SPEED, TABLE, sine_trajectory, ticks
from snapbot_driver.emulator import BusEmulator
from snapbot_driver.servo_models import get_model, load_calibration
from snapbot_ros.trajectory_server import trajectory_msg

pytestmark = pytest.mark.integration


def test_xm430_bus_end_to_end_and_a_hardware_error_by_id(ros, procs):
    xm = get_model('xm430_w210')
    with BusEmulator(xm, IDS, speed_rad_s=SERVO_SPEED) as emu:
        procs.launch('snapbot_driver', 'driver_node', params={'port': emu.port, 'servo_model': 'xm430_w210'})
        action = ros.wait_for_action(ExecuteTrajectory, '/snapbot/execute_trajectory')
        ros.spin_until(lambda: all(emu.state(i).torque for i in IDS), 30.0, 'torque on')
        t, q = sine_trajectory(duration=0.5)
        n0 = len(emu.goals())
        goal = ExecuteTrajectory.Goal(trajectory=trajectory_msg(NAMES, t, q), repeats=1)
        status, result = ros.execute(action, goal)
        assert result.success, result.message
        cal = load_calibration(TABLE, xm)
        assert [g for _, g in emu.goals()[n0:]] == ticks(cal, q)          # 4-byte goals, 4096 a turn
        emu.set_hardware_error(6, 0x20)
        status, result = ros.execute(action, goal)
        assert not result.success
        assert 'servo 6' in result.message and 'hardware error 0x20 (overload)' in result.message
        ros.spin_until(lambda: not any(emu.state(i).torque for i in IDS), 10.0, 'torque off on fault')


def test_bad_configuration_stops_the_node_before_bus_io(procs, tmp_path):
    with BusEmulator('xl320', IDS) as emu:
        node = procs.launch('snapbot_driver', 'driver_node', params={
            'port': emu.port, 'ids': [1, 2, 3, 3, 5, 6, 7, 8]})
        assert node.proc.wait(30) == 2
        node.expected_codes.add(2)             # an expected exit, not a crash, for the harness
        assert 'servo ids must be unique; repeated: [3]' in node.output()
        assert emu.instructions == []          # the port was never written
