"""The driver's ROS-free core: control tables, tick/rad conversion, calibration
checks, Protocol 2.0 framing and CRC, bus fault reporting by servo id."""
import math

import numpy as np
import pytest
from dynamixel_sdk import PacketHandler

from snapbot_description import load_joint_table
from snapbot_driver import protocol as p
from snapbot_driver.bus import BusError, ServoBus
from snapbot_driver.emulator import BusEmulator
from snapbot_driver.servo_models import (
    ConfigError,
    calibration_from_dict,
    get_model,
    load_calibration,
    load_models,
)

TABLE = load_joint_table()
XL, XM = get_model('xl320'), get_model('xm430_w210')


def cal_dict(**override):
    joints = {n: {'id': k + 1, 'offset': 0.0, 'direction': 1,
                  'lower': float(TABLE.lower[k]), 'upper': float(TABLE.upper[k])}
              for k, n in enumerate(TABLE.names)}
    for name, fields in override.items():
        joints[name] = {**joints[name], **fields}
    return {'joints': joints}


# -- control tables (ROBOTIS e-Manual) --------------------------------------------
def test_xl320_control_table():
    r = XL.registers
    assert (XL.model_number, XL.protocol, XL.max_tick, XL.center) == (350, 2.0, 1023, 512)
    assert (r['torque_enable'].address, r['torque_enable'].size) == (24, 1)
    assert (r['goal_position'].address, r['goal_position'].size) == (30, 2)
    assert (r['present_position'].address, r['present_position'].size) == (37, 2)
    assert (r['moving'].address, r['hardware_error_status'].address) == (49, 50)
    assert XL.rad_per_tick == pytest.approx(math.radians(300) / 1023)
    # The register scale of the servo whose resolution the description states (the
    # paper's 1024 over 300 deg, which the sim and the reward count in): 0.1 % apart.
    assert XL.rad_per_tick == pytest.approx(load_joint_table().servo_tick, rel=1.1e-3)


def test_xm430_w210_control_table():
    r = XM.registers
    assert (XM.model_number, XM.protocol, XM.max_tick, XM.center) == (1030, 2.0, 4095, 2048)
    assert (r['torque_enable'].address, r['torque_enable'].size) == (64, 1)
    assert (r['hardware_error_status'].address, r['hardware_error_status'].size) == (70, 1)
    assert (r['goal_position'].address, r['goal_position'].size) == (116, 4)
    assert (r['moving'].address, r['moving_status'].address) == (122, 123)
    assert (r['present_position'].address, r['present_position'].size) == (132, 4)
    assert XM.rad_per_tick == pytest.approx(2 * math.pi / 4096)
    assert 'overload' in XM.describe_hardware_error(0x20)


def test_every_model_in_the_file_loads():
    assert {'xl320', 'xm430_w210'} <= set(load_models())


# -- conversion and calibration ---------------------------------------------------
def test_ticks_at_zero_are_the_center_for_both_models():
    for model in (XL, XM):
        cal = load_calibration(TABLE, model)
        assert cal.to_ticks(np.zeros(8)).tolist() == [model.center] * 8


def test_tick_conversion_with_offset_and_direction():
    cal = calibration_from_dict(cal_dict(fl_hip={'offset': 0.1, 'direction': -1},
                                         fl_knee={'offset': -0.2}), TABLE, XL)
    q = np.zeros(8)
    q[0], q[1] = 0.3, 0.25
    t = cal.to_ticks(q)
    assert t[0] == round(512 + (-0.3 + 0.1) / XL.rad_per_tick)   # joint-positive turns tick-negative
    assert t[1] == round(512 + (0.25 - 0.2) / XL.rad_per_tick)
    assert t[2] == 512
    np.testing.assert_allclose(cal.to_rad(t), q, atol=XL.rad_per_tick / 2 + 1e-12)


def test_rad_tick_round_trip_within_half_a_tick():
    cal = load_calibration(TABLE, XM)
    q = np.random.default_rng(0).uniform(TABLE.lower, TABLE.upper, size=(50, 8))
    np.testing.assert_allclose(cal.to_rad(cal.to_ticks(q)), q, atol=XM.rad_per_tick / 2 + 1e-12)


@pytest.mark.parametrize('override, words', [
    ({'fr_hip': {'id': 1}}, 'unique'),
    ({'fr_hip': {'id': 300}}, 'outside 0..252'),
    ({'fr_hip': {'id': 2.5}}, 'whole number'),
    ({'rl_knee': {'offset': float('nan')}}, 'non-finite offset'),
    ({'rl_knee': {'direction': 2}}, 'direction'),
    ({'rr_hip': {'lower': 0.5, 'upper': 0.1}}, 'lower >= upper'),
    ({'rr_hip': {'offset': 2.5}}, 'outside 0..1023'),   # upper limit maps past the last tick
    ({'rr_hip': {'lower': 0.1}}, 'home pose'),
])
def test_calibration_refused_with_reason(override, words):
    with pytest.raises(ConfigError, match=words):
        calibration_from_dict(cal_dict(**override), TABLE, XL)


def test_calibration_needs_every_joint_and_no_other():
    d = cal_dict()
    d['joints']['tail'] = d['joints'].pop('rr_knee')
    with pytest.raises(ConfigError, match=r"unknown joints \['tail'\].*missing joints \['rr_knee'\]"):
        calibration_from_dict(d, TABLE, XL)


def test_ids_parameter_overrides_file_and_is_checked():
    cal = calibration_from_dict(cal_dict(), TABLE, XL, ids=[11, 12, 13, 14, 15, 16, 17, 18])
    assert cal.ids == (11, 12, 13, 14, 15, 16, 17, 18)
    with pytest.raises(ConfigError, match='7 servo ids for 8 joints'):
        calibration_from_dict(cal_dict(), TABLE, XL, ids=[1, 2, 3, 4, 5, 6, 7])


def test_positions_outside_the_calibrated_range_are_refused():
    cal = calibration_from_dict(cal_dict(fl_knee={'upper': 0.3}), TABLE, XL)
    q = np.zeros((3, 8))
    assert cal.check_positions(q) == ''
    q[2, 1] = 0.4
    why = cal.check_positions(q)
    assert 'point 2' in why and 'fl_knee' in why and 'servo 2' in why and 'calibrated range' in why
    q[2, 1] = float('nan')
    assert 'nan' in cal.check_positions(q)


# -- Protocol 2.0 framing ------------------------------------------------------------
def test_crc_matches_the_emanual_ping_example_and_the_sdk():
    # e-Manual, Protocol 2.0 PING example: FF FF FD 00 01 03 00 01 19 4E
    assert p.encode(1, p.PING) == bytes.fromhex('FFFFFD0001030001194E')
    data = bytes(np.random.default_rng(1).integers(0, 256, 200, dtype=np.uint8))
    assert p.crc16(data) == PacketHandler(2.0).updateCRC(0, list(data), len(data))


def test_byte_stuffing_round_trip():
    params = bytes([0xFF, 0xFF, 0xFD, 0x01, 0xFF, 0xFF, 0xFD, 0xFD])
    pkt = p.encode(7, p.WRITE, params)
    assert b'\xff\xff\xfd\xfd' in pkt[7:]
    [got] = p.Parser().feed(b'\x00\x13' + pkt)  # noise before the header is skipped
    assert (got.dxl_id, got.instruction, got.params, got.crc_ok) == (7, p.WRITE, params, True)
    bad = pkt[:-1] + bytes([pkt[-1] ^ 1])
    assert not p.Parser().feed(bad)[0].crc_ok


# -- the bus on the unmodified SDK against the emulator --------------------------------
@pytest.fixture(params=['xl320', 'xm430_w210'])
def bus_and_emu(request):
    model = get_model(request.param)
    emu = BusEmulator(model, range(1, 9)).start()
    bus = ServoBus(emu.port, 1_000_000, model, list(range(1, 9)), latency_timer_ms=50)
    bus.open()
    yield bus, emu
    bus.close()
    emu.close()


def test_sync_read_reports_each_silent_servo_by_id(bus_and_emu):
    bus, emu = bus_and_emu
    assert bus.read_positions().ok
    emu.set_silent(3)
    emu.set_silent(6)
    r = bus.read_positions()
    assert set(r.faults) == {3, 6} and 'no reply' in r.faults[3]
    assert set(r.ticks) == {1, 2, 4, 5, 7, 8}   # the others are still read


def test_garbled_reply_and_hardware_error_are_named_by_id(bus_and_emu):
    bus, emu = bus_and_emu
    emu.set_garbled(4)
    emu.set_hardware_error(7, 0x20)
    r = bus.read_positions()
    assert 'corrupt' in r.faults[4]
    assert 'hardware error 0x20' in r.faults[7]
    assert set(r.ticks) == {1, 2, 3, 5, 6, 8}
    assert bus.read_hardware_error(7) == (0x20, '')


def test_goals_go_out_in_one_sync_write_and_torque_is_checked(bus_and_emu):
    bus, emu = bus_and_emu
    c = bus.model.center
    bus.write_goals({i: c + i for i in range(1, 9)})
    assert bus.set_torque(True) == {}
    assert emu.goals()[-1][1] == {i: c + i for i in range(1, 9)}
    assert all(emu.state(i).torque for i in range(1, 9))
    emu.set_silent(5)
    assert set(bus.set_torque(False)) == {5}
    with pytest.raises(BusError, match='servo 2: tick'):
        bus.write_goals({**{i: c for i in range(1, 9)}, 2: bus.model.max_tick + 1})


def test_single_reads_when_the_model_has_no_sync_read():
    model = get_model('xl320')
    model = type(model)(**{**model.__dict__, 'sync_read': False})
    with BusEmulator(model, range(1, 9), sync_read=False) as emu:
        bus = ServoBus(emu.port, 1_000_000, model, list(range(1, 9)), latency_timer_ms=50)
        bus.open()
        emu.set_silent(2)
        r = bus.read_positions()
        bus.close()
    assert set(r.faults) == {2} and len(r.ticks) == 7
    assert p.SYNC_READ not in {ins for _, ins in emu.instructions}


def test_open_names_missing_servos_and_wrong_models():
    with BusEmulator('xl320', [1, 2, 3, 4, 5, 6, 8]) as emu:
        bus = ServoBus(emu.port, 1_000_000, XM, list(range(1, 9)), latency_timer_ms=50)
        with pytest.raises(BusError) as e:
            bus.open()
        bus.close()
    assert 'servo 7: no reply' in str(e.value)
    assert 'servo 1: model number 350, expected 1030' in str(e.value)


def test_the_bus_refuses_a_second_thread():
    import threading
    with BusEmulator('xl320', range(1, 9)) as emu:
        bus = ServoBus(emu.port, 1_000_000, XL, list(range(1, 9)))
        bus.open()
        errors = []
        t = threading.Thread(target=lambda: errors.append(pytest.raises(RuntimeError, bus.read_positions)))
        t.start()
        t.join()
        bus.close()
    assert errors
