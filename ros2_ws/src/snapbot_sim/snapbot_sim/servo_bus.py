"""The simulated robot's eight servos as a Dynamixel Protocol 2.0 bus on a pty.

driver_node opens the pty's slave path (``port``) with the unmodified
dynamixel_sdk as it would a U2D2 on the robot. The packets are answered by
snapbot_driver's BusEmulator (its control tables: XL-320 or XM430-W210); only
what moves the servos is the sim's: `SimServos` puts present positions from
the physics into the tables and goals, torque and hardware errors from the
tables into the sim's servos, through the same calibration (servo id, offset,
direction) the driver reads, so joint radians agree on both sides; the
physics' torques are the loads that warm the servos and drain the battery
(the emulator's Heat and Battery). ROS-free.
"""
from __future__ import annotations

import os

import numpy as np

from snapbot_driver.emulator import BusEmulator, EmulatedServo, ServoMotion
from snapbot_driver.servo_models import Calibration, get_model, load_calibration
from snapbot_sim.simulator import SnapbotSim


class SimServos(ServoMotion):
    """The bus's servos are the sim's joints (joint-table order = calibration order)."""

    def __init__(self, sim: SnapbotSim, calibration: Calibration):
        self.sim, self.cal = sim, calibration

    def ticks(self) -> np.ndarray:
        """Present positions now, ticks (float: the tables round them)."""
        q, _ = self.sim.joint_state()
        angle = self.cal.direction * q + self.cal.offset
        return self.cal.model.center + angle / self.cal.model.rad_per_tick

    def advance(self, servos: dict[int, EmulatedServo], now: float) -> None:
        for i, t in zip(self.cal.ids, self.ticks()):
            servos[i].present = float(t)
        # The battery's voltage (the emulator's, as of the last packet) drives the physics' servos.
        volts = servos[self.cal.ids[0]].voltage
        if self.cal.model.rated_voltage and volts > 0:
            self.sim.set_supply(volts / self.cal.model.rated_voltage)

    def loads(self, servos: dict[int, EmulatedServo]) -> dict[int, float]:
        """What heats each servo and draws on the battery: its torque in the
        physics, as a fraction of its stall torque."""
        return dict(zip(self.cal.ids, self.sim.servo_load().tolist()))

    def apply(self, servos: dict[int, EmulatedServo]) -> None:
        ordered = [servos[i] for i in self.cal.ids]
        goal = self.cal.to_rad(np.array([s.goal for s in ordered], dtype=float))
        self.sim.set_servos(goal, np.array([s.driving for s in ordered]))


class SimServoBus:
    """A BusEmulator on the sim, with its pty's path linked at `link` (optional).

    The servos start driving, goals at the joints' present positions: the sim
    stands in for a robot that is powered and placed at home (the driver's
    start-up still writes goal = present and torque on, as on the robot)."""

    def __init__(self, sim: SnapbotSim, model: str = 'xl320', calibration_file: str | None = None,
                 link: str = ''):
        servo_model = get_model(model)
        self.cal = load_calibration(sim.table, servo_model, calibration_file or None)
        self.servos = SimServos(sim, self.cal)
        start = dict(zip(self.cal.ids, self.servos.ticks()))
        self.emulator = BusEmulator(servo_model, list(self.cal.ids), initial_ticks=start,
                                    motion=self.servos, torque_on=True)
        for s in self.emulator.servos.values():
            s.goal = int(round(s.present))
        self.servos.apply(self.emulator.servos)
        self.link = link
        if link:
            if os.path.islink(link):
                os.unlink(link)
            os.symlink(self.emulator.port, link)

    @property
    def port(self) -> str:
        """The path to give driver_node: the link if there is one, else the pty."""
        return self.link or self.emulator.port

    def start(self) -> 'SimServoBus':
        self.emulator.start()
        return self

    def close(self) -> None:
        self.emulator.close()
        if self.link and os.path.islink(self.link) and os.readlink(self.link) == self.emulator.port:
            os.unlink(self.link)
