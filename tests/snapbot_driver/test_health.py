"""Servo health without ROS: the control tables' temperature, voltage and load
read over the unmodified SDK from the emulator (both models' encodings),
judged against the limits, read only between goals; the emulator's servos
warm under load and its battery runs down."""
import time

import numpy as np
import pytest

from snapbot_description import load_joint_table, make_plan
from snapbot_driver import protocol as p
from snapbot_driver.bus import ServoBus
from snapbot_driver.emulator import Battery, BusEmulator, Heat
from snapbot_driver.health import ERROR, OK, WARN, ServoHealth
from snapbot_driver.player import DriverSettings, ServoPlayer
from snapbot_driver.servo_models import get_model, load_calibration

TABLE = load_joint_table()
IDS = list(range(1, 9))
LIMITS = DriverSettings.from_values().health_limits


@pytest.mark.parametrize('reading, level, words', [
    ((40.0, 7.4, 0.2), OK, ['40 C', '7.4 V', 'load 20 %']),
    ((57.0, 7.4, 0.2), WARN, ['hot: 57 C']),
    ((62.0, 6.3, 0.2), ERROR, ['hot', 'low voltage', '62 C', '6.3 V']),
    ((40.0, 6.6, -0.95), WARN, ['low voltage', 'high load', 'load -95 %']),
])
def test_a_reading_is_judged_against_the_limits(reading, level, words):
    got, message = ServoHealth(3, 'fl_knee', *reading).judge(LIMITS)
    assert got == level and all(w in message for w in words), message


def test_a_servo_that_did_not_answer_is_an_error_saying_why():
    assert ServoHealth(3, 'fl_knee', error='no reply (timeout)').judge(LIMITS) == (ERROR, 'not read: no reply (timeout)')


@pytest.mark.parametrize('model', ['xl320', 'xm430_w210'])
def test_the_bus_reads_what_the_servos_report(model):
    emu = BusEmulator(model, IDS).start()
    bus = ServoBus(emu.port, 1_000_000, emu.model, IDS, latency_timer_ms=50)
    try:
        bus.open()
        emu.set_temperature(3, 61.4)
        with emu.lock:
            emu.servos[5].load = -0.42   # what the table says until the next advance
            emu.servos[5]._sync_table()
            emu.servos[6].silent = True
        health = bus.read_health()
        assert health[3][0] == 61.0 and health[1][0] == pytest.approx(emu.heat.ambient, abs=1)
        assert all(abs(h[1] - emu.state(1).voltage) < 0.06 for i, h in health.items() if i != 6)
        assert health[6] == 'no reply (timeout)'
    finally:
        bus.close()
        emu.close()


def test_load_keeps_its_sign_in_both_encodings():
    for model in ('xl320', 'xm430_w210'):
        m = get_model(model)
        for load in (0.0, 0.42, -0.42, -1.0):
            raw = m.encode_load(load) & 0xFFFF
            assert m.decode_load(raw) == pytest.approx(load, abs=1e-3), (model, load)


def test_a_servo_warms_under_load_and_cools_at_rest_and_the_battery_runs_down():
    heat = Heat()
    hot = heat.ambient
    for _ in range(240):
        hot = heat.step(hot, 1.0, 1.0)            # four minutes at the stall torque
    assert hot > 65.0                             # past the XL-320's limit
    assert heat.step(hot, 0.0, 600.0) < heat.ambient + 0.2 * (hot - heat.ambient)
    battery = Battery()
    fresh = battery.step([0.3] * 8, 0.0)
    assert fresh == pytest.approx(battery.full - battery.resistance * 8 * (0.18 + 0.92 * 0.3))
    later = battery.step([0.3] * 8, 1800.0)       # half an hour of walking
    assert later < fresh - 0.5


def test_health_is_read_between_goals_never_while_a_plan_plays():
    m = get_model('xl320')
    emu = BusEmulator(m, IDS).start()
    player = ServoPlayer(ServoBus(emu.port, 1_000_000, m, IDS, latency_timer_ms=50), load_calibration(TABLE, m),
                         TABLE, DriverSettings.from_values({'health_rate': 10.0})).start()
    try:
        deadline = time.monotonic() + 10
        while not player.health() or not player.status()[2]:
            assert time.monotonic() < deadline, 'no health read'
            time.sleep(0.05)
        health = player.health()
        assert [h.dxl_id for h in health] == IDS and [h.joint for h in health] == list(TABLE.names)
        t = np.arange(40) * 0.05
        q = np.zeros((40, 8))
        q[:, 0] = np.linspace(0.0, 0.3, 40)
        r = player.execute(make_plan(TABLE.names, t, q, 1, TABLE), lambda _: None, lambda: False)
        assert r.success, r.message
        writes = [t for t, ins in emu.instructions if ins == p.SYNC_WRITE]
        plan = [t for t in writes if t >= writes[-40]]
        reads_in_plan = [t for t, ins in emu.instructions if ins == p.READ and plan[0] <= t <= plan[-1]]
        assert reads_in_plan == []                 # position reads are SYNC_READs; READ is health's
        deadline = time.monotonic() + 5                # and again once it is over
        while not any(ins == p.READ and t > plan[-1] for t, ins in emu.instructions):
            assert time.monotonic() < deadline, 'no health read after the plan'
            time.sleep(0.02)
    finally:
        player.shutdown()
        emu.close()


def test_the_battery_has_the_cells_the_servo_is_rated_for():
    assert Battery.for_model(get_model('xl320')).full == pytest.approx(8.4)       # 2S at 7.4 V rated
    assert Battery.for_model(get_model('xm430_w210')).full == pytest.approx(12.6)  # 3S at 12 V
