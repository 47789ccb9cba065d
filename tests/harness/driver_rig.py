"""driver_node in its own process against the emulated servo bus (in this
process, so that a test reads the wire): shared by the driver-node tests.

Each rig runs its driver in a namespace of its own, so that rigs of several
tests (or a module-scoped one beside a fresh one) never answer each other's
goals, whatever order the tests run in.
"""
from __future__ import annotations

import contextlib
import itertools

import numpy as np
import yaml
from snapbot_interfaces.action import ExecuteTrajectory

from harness.processes import ProcessGroup
from harness.ros_client import RosClient
from snapbot_description import load_joint_table
from snapbot_driver import protocol as p
from snapbot_driver.emulator import BusEmulator
from snapbot_driver.servo_models import calibration_path, get_model, load_calibration
from snapbot_ros.trajectory_server import trajectory_msg

TABLE = load_joint_table()
NAMES = list(TABLE.names)
XL = get_model('xl320')
IDS = list(range(1, 9))
SERVO_SPEED = 2.0  # rad/s: slower than the test trajectories, so tracking lags
START_TICKS = {i: 512 + 15 * i for i in IDS}  # not the home pose: start-up must not move there
_count = itertools.count(1)


def ticks(cal, q):
    return [dict(zip(cal.ids, row)) for row in cal.to_ticks(np.atleast_2d(q)).tolist()]


def sine_trajectory(duration=1.0, rate=20.0, amp=0.4):
    t = np.arange(0, int(duration * rate) + 1) / rate
    q = np.zeros((len(t), 8))
    q[:, 0] = amp * np.sin(2 * np.pi * t / duration)      # fl_hip, direction -1
    q[:, 3] = 0.5 * amp * np.sin(2 * np.pi * t / duration)  # fr_knee, offset 0.1
    return t, q


class Rig:
    def __init__(self, emu, client, action, cal, node, ns):
        self.emu, self.client, self.action, self.cal, self.node, self.ns = emu, client, action, cal, node, ns

    def name(self, relative: str) -> str:
        """The absolute name of one of the driver's topics or services."""
        return f'{self.ns}/{relative}'

    def send(self, times, positions, repeats=1, names=NAMES):
        goal = ExecuteTrajectory.Goal(trajectory=trajectory_msg(names, times, positions),
                                      repeats=repeats)
        return self.client.send_goal(self.action, goal)

    def run(self, times, positions, repeats=1, names=NAMES, timeout=30.0):
        handle = self.send(times, positions, repeats, names)
        assert handle.accepted
        return self.client.get_result(handle, timeout)

    def polls(self) -> int:
        return sum(ins in (p.PING, p.READ, p.SYNC_READ) for _, ins in self.emu.instructions)

    def wait_polls(self, n: int = 5) -> None:
        """The driver has polled the bus n more times: it has had its chances to write, and
        every write it sent before them is in the emulator's log (one serial line, in order)."""
        n0 = self.polls()
        self.client.spin_until(lambda: self.polls() >= n0 + n, 10.0, f'{n} more polls of the bus')

    def writes_since(self, t):
        return [ins for when, ins in self.emu.instructions if when > t and ins in (p.WRITE, p.SYNC_WRITE)]


@contextlib.contextmanager
def driver_rig(ros_context, tmp):
    """An emulated XL-320 bus at START_TICKS and a driver on it, torque on."""
    # A calibration that exercises offset, direction and a narrowed range.
    with open(calibration_path()) as f:
        data = yaml.safe_load(f)
    data['joints']['fl_hip'].update(direction=-1)
    data['joints']['fr_knee'].update(offset=0.1)
    data['joints']['rr_knee'].update(upper=0.5)
    cal_file = tmp / 'calibration.yaml'
    cal_file.write_text(yaml.safe_dump(data))
    cal = load_calibration(TABLE, XL, cal_file)

    ns = f'/rig{next(_count)}'
    emu = BusEmulator(XL, IDS, speed_rad_s=SERVO_SPEED, initial_ticks=START_TICKS).start()
    group = ProcessGroup(tmp)
    node = group.launch('snapbot_driver', 'driver_node', remap={'__ns': ns}, params={
        'port': emu.port, 'servo_model': 'xl320', 'calibration_file': str(cal_file),
        'max_read_failures': 100000})
    client = RosClient(ros_context, group, name='driver_test')
    try:
        action = client.wait_for_action(ExecuteTrajectory, f'{ns}/snapbot/execute_trajectory')
        client.spin_until(lambda: all(emu.state(i).torque for i in IDS), 30.0, 'torque on at start-up')
        yield Rig(emu, client, action, cal, node, ns)
    finally:
        client.destroy()
        group.stop_all()
        emu.close()
    bad = group.bad_exits()
    assert not bad, bad
