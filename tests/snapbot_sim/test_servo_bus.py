"""The sim's servos as a Dynamixel bus, through snapbot_driver's real ServoBus
(the unmodified dynamixel_sdk on a pty): ping and model number, present
positions from the physics, goals into the sim's servos, torque off goes
limp, a hardware error on request; and the operator who carries a fallen
robot back. No ROS."""
import math

import numpy as np
import pytest

from snapbot_description import load_joint_table, make_plan
from snapbot_driver.bus import ServoBus
from snapbot_description import gaits
from snapbot_sim.carry_back import CarryBack
from snapbot_sim.servo_bus import SimServoBus
from snapbot_sim.simulator import SnapbotSim

TABLE = load_joint_table()


@pytest.fixture(params=['xl320', 'xm430_w210'])
def rig(request):
    sim = SnapbotSim()
    bus = SimServoBus(sim, request.param).start()
    driver = ServoBus(bus.port, 1_000_000, bus.cal.model, list(bus.cal.ids), latency_timer_ms=200)  # loaded hosts: replies can be late
    driver.open()  # pings every id and checks the model number
    yield sim, bus, driver
    driver.close()
    bus.close()


def joints_from(bus, ticks):
    return bus.cal.to_rad(np.array([ticks[i] for i in bus.cal.ids]))


def test_present_positions_are_the_sims_joints(rig):
    sim, bus, driver = rig
    res = driver.read_positions()
    assert res.ok, res.faults
    rad_per_tick = bus.cal.model.rad_per_tick
    np.testing.assert_allclose(joints_from(bus, res.ticks), sim.joint_state()[0], atol=rad_per_tick)


def test_goals_move_the_sims_servos_and_torque_off_goes_limp(rig):
    sim, bus, driver = rig
    goal = TABLE.home.copy()
    goal[1] += 0.3  # fl_knee swings; the robot stays on its feet
    driver.write_goals(dict(zip(bus.cal.ids, bus.cal.to_ticks(goal).tolist())))
    driver.read_positions()  # a round trip: the bus has taken the write (packets in order)
    sim.idle(1.0)
    res = driver.read_positions()
    np.testing.assert_allclose(joints_from(bus, res.ticks)[1], goal[1], atol=0.03)
    np.testing.assert_allclose(sim.goal[1], goal[1], atol=0.01)
    height = sim.marker_positions_3d()['yellow'][2]
    assert driver.set_torque(False) == {}
    assert not sim.driving.any()
    sim.idle(1.0)
    assert sim.marker_positions_3d()['yellow'][2] < height - 0.005, 'a limp robot sinks'
    # Torque back on where the joints are (the driver writes goal = present first).
    res = driver.read_positions()
    driver.write_goals(res.ticks)
    assert driver.set_torque(True) == {}  # (answered: the goals before it are in)
    assert sim.driving.all()
    np.testing.assert_allclose(sim.goal, joints_from(bus, res.ticks), atol=0.01)


def test_a_hardware_error_on_request_names_the_servo_and_drops_its_torque(rig):
    sim, bus, driver = rig
    assert bus.emulator.command('error 3 0x20') == 'ok'
    res = driver.read_positions()
    assert 3 in res.faults and 'hardware error' in res.faults[3]
    assert not sim.driving[TABLE.index('fr_hip')] and sim.driving.sum() == 7
    assert bus.emulator.command('clear') == 'ok'
    assert driver.read_positions().ok
    assert bus.emulator.command('error 9') .startswith('no servo 9')
    assert bus.emulator.command('jump 3').startswith('unknown')


def test_the_operator_carries_a_fallen_robot_back_once_it_rests():
    sim = SnapbotSim()
    carry = CarryBack([-0.3, 0.3, -0.2, 0.2], math.radians(60))
    sim.add_observer(0.25, carry)
    sim.execute(make_plan(TABLE.names, *gaits.flip(), 3, TABLE))
    assert sim.tilt() > math.radians(150) and carry.carried == 0  # never under a goal it plays
    sim.idle(0.5)
    assert carry.carried == 0  # not before it has rested a second
    sim.idle(3.0)
    assert carry.carried == 1
    assert sim.tilt() < math.radians(10) and sim.markers_visible()
    np.testing.assert_allclose(sim.body_pose()[:2], [0.0, 0.0], atol=0.02)
    sim.idle(3.0)
    assert carry.carried == 1  # standing inside the area: left alone


def test_the_operator_brings_back_a_robot_that_left_the_area():
    sim = SnapbotSim()
    carry = CarryBack([-0.3, 0.3, -0.2, 0.2], math.radians(60))
    sim.reset(0.5, 0.0, 1.0)
    sim.add_observer(0.25, carry)
    sim.idle(2.0)
    assert carry.carried == 1
    np.testing.assert_allclose(sim.body_pose(), [0.0, 0.0, 0.0], atol=0.02)


def test_a_bad_operator_area_is_refused():
    with pytest.raises(ValueError, match='operator_area'):
        CarryBack([0.3, -0.3, -0.2, 0.2], 1.0)
    with pytest.raises(ValueError, match='operator_tilt'):
        CarryBack([-0.3, 0.3, -0.2, 0.2], 4.0)


def test_the_operator_leaves_a_driven_robot_alone():
    """New servo goals (a lead-in, an episode) mean someone is driving: no put-back
    then, so an episode's poses are never a teleport."""
    sim = SnapbotSim()
    carry = CarryBack([-0.3, 0.3, -0.2, 0.2], math.radians(60))
    sim.reset(0.5, 0.0, 0.0)
    sim.add_observer(0.25, carry)
    for k in range(12):
        q = TABLE.home.copy()
        q[1] += 0.006 * (k % 2)  # a goal that changes by a tick or so, barely moving the robot
        sim.set_command(q)
        sim.idle(0.25)
    assert carry.carried == 0
    sim.idle(2.0)
    assert carry.carried == 1


def test_the_battery_running_down_weakens_the_sims_servos(rig):
    sim, bus, _ = rig
    rated = bus.cal.model.rated_voltage
    bus.emulator.set_battery(0.9 * rated)   # within the LiPo's range (full to empty)
    volts = bus.emulator.state(bus.cal.ids[0]).voltage
    assert volts < 0.9 * rated                                   # resting voltage, less the sag
    assert sim.supply == pytest.approx(volts / rated)
    np.testing.assert_allclose(sim.model.actuator_forcerange[sim._act, 1], sim.supply * sim.table.effort)


def test_an_operator_on_call_comes_only_while_called():
    """sim_node's operator waits for the reward node's call, as a person does:
    a robot walking itself back between requests is not snatched away."""
    sim = SnapbotSim()
    carry = CarryBack([-0.3, 0.3, -0.2, 0.2], math.radians(60), on_call=True)
    sim.reset(0.5, 0.0, 1.0)
    sim.add_observer(0.25, carry)
    sim.idle(3.0)
    assert carry.carried == 0
    carry.called = True
    sim.idle(2.0)
    assert carry.carried == 1
    np.testing.assert_allclose(sim.body_pose()[:2], [0.0, 0.0], atol=0.02)
