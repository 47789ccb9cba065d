"""The servo player without ROS: its safety rules against the emulated bus."""
import time

import numpy as np
import pytest

from snapbot_description import load_joint_table, make_plan
from snapbot_driver import protocol as p
from snapbot_driver.bus import ServoBus
from snapbot_driver.emulator import BusEmulator
from snapbot_driver.player import (
    DriverSettings,
    ServoPlayer,
    State,
    player_from_params,
)
from snapbot_driver.servo_models import ConfigError, get_model, load_calibration

TABLE = load_joint_table()
IDS = list(range(1, 9))


def wait(cond, timeout=10.0, what='condition'):
    end = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < end, f'timed out waiting for {what}'
        time.sleep(0.01)


@pytest.fixture
def make(request):
    made = []

    def factory(model='xl320', speed=6.0, start=None, silent=(), **cfg):
        m = get_model(model)
        emu = BusEmulator(m, IDS, speed_rad_s=speed, initial_ticks=start).start()
        for i in silent:
            emu.set_silent(i)
        cal = load_calibration(TABLE, m)
        ex = ServoPlayer(ServoBus(emu.port, 1_000_000, m, IDS, latency_timer_ms=50), cal, TABLE,
                           DriverSettings.from_values(cfg)).start()
        made.append((ex, emu))
        return ex, emu, cal

    yield factory
    for ex, emu in made:
        ex.shutdown()
        emu.close()


def reads(emu) -> int:
    """Pings and reads seen on the bus (the player pings until every servo answers)."""
    return sum(ins in (p.PING, p.READ, p.SYNC_READ) for _, ins in emu.instructions)


def wait_reads(emu, n=3):
    """The player's state loop has polled the bus n more times: it had its chances to act."""
    n0 = reads(emu)
    wait(lambda: reads(emu) >= n0 + n, what=f'{n} more pings or reads')


def ready(ex):
    wait(lambda: ex.status()[0] is State.READY and ex.status()[2], what='ready with torque on')


def plan_ramp(joint=0, to=0.3, n=11):
    t = np.arange(n) * 0.05
    q = np.zeros((n, 8))
    q[:, joint] = np.linspace(0.0, to, n)
    return make_plan(TABLE.names, t, q, 1, TABLE)


def test_nothing_is_written_before_the_first_good_read(make):
    ex, emu, _ = make(start={i: 600 for i in IDS}, silent=[5])
    wait(lambda: 'servo 5: no reply' in ex.status()[1], what='the silent servo reported')
    wait_reads(emu)
    assert ex.status()[0] is State.UNKNOWN and not ex.status()[2]
    assert 'servo 5: no reply' in ex.status()[1]
    assert not np.isfinite(ex.joint_state()[0]).all()
    assert not any(ins in (p.WRITE, p.SYNC_WRITE) for _, ins in emu.instructions)
    r = ex.execute(plan_ramp(), lambda _: None, lambda: False)
    assert not r.success and 'unknown' in r.message
    emu.set_silent(5, False)
    ready(ex)
    assert [g for _, g in emu.goals()] == [{i: 600 for i in IDS}]   # torque on: stay put
    assert all(abs(emu.state(i).present - 600) < 1 for i in IDS)


def test_no_torque_on_start_when_configured(make):
    ex, emu, _ = make(torque_on_start=False)
    wait(lambda: ex.status()[0] is State.READY)
    wait_reads(emu)
    assert not any(emu.state(i).torque for i in IDS) and emu.goals() == []
    r = ex.execute(plan_ramp(), lambda _: None, lambda: False)
    assert 'torque is off' in r.message


def test_hardware_error_mid_plan_fails_by_id_and_turns_torque_off(make):
    ex, emu, _ = make(model='xm430_w210')
    ready(ex)
    fb = []

    def feedback(prog):
        fb.append(prog)
        if len(fb) == 5:
            emu.set_hardware_error(6, 0x20)
    r = ex.execute(plan_ramp(n=40), feedback, lambda: False)
    assert not r.success and 'servo 6: hardware error 0x20 (overload)' in r.message
    state, message, torque = ex.status()
    assert state is State.FAULT and 'servo 6' in message and not torque
    wait(lambda: not any(emu.state(i).torque for i in IDS), what='torque off')
    assert 'driver in fault' in ex.execute(plan_ramp(), lambda _: None, lambda: False).message
    emu.clear_faults()
    assert ex.set_torque(True)[0]                     # the operator's way out of FAULT
    assert ex.status()[0] is State.READY


def test_repeated_read_failures_become_a_fault(make):
    ex, emu, _ = make(max_read_failures=3)
    ready(ex)
    emu.set_garbled(2)
    wait(lambda: ex.status()[0] is State.FAULT, what='fault')
    assert 'servo 2: corrupt reply' in ex.status()[1] and not ex.status()[2]
    wait(lambda: not any(emu.state(i).torque for i in IDS), what='torque off')  # servo 2 obeys too


def test_driver_refuses_the_calibrated_range_before_any_write(make):
    ex, emu, cal = make()
    ready(ex)
    n = len(emu.goals())
    ex.cal = type(cal)(**{**cal.__dict__, 'upper': np.where(np.arange(8) == 4, 0.2, cal.upper)})
    q = np.zeros((2, 8))
    q[1, 4] = 0.3                                      # inside the joint table, outside this robot's range
    bad = make_plan(TABLE.names, [0.0, 0.05], q, 1, TABLE)
    r = ex.execute(bad, lambda _: None, lambda: False)
    assert not r.success and r.message.startswith('refused') and 'rl_hip (servo 5)' in r.message
    assert len(emu.goals()) == n


def test_a_far_first_point_is_approached_at_bounded_speed(make):
    ex, emu, cal = make(approach_speed=0.5)
    ready(ex)
    t = np.array([0.0, 0.05, 0.10])
    q = np.full((3, 8), 0.4)
    n = len(emu.goals())
    r = ex.execute(make_plan(TABLE.names, t, q, 1, TABLE), lambda _: None, lambda: False)
    assert r.success, r.message
    ticks = np.array([[g[i] for i in IDS] for _, g in emu.goals()[n - 1:]])
    step = 0.5 * 0.05 / cal.model.rad_per_tick
    assert np.abs(np.diff(ticks, axis=0)).max() <= step + 1
    assert len(ticks) - 1 > 3 + 0.4 / (0.5 * 0.05) - 2          # the approach took its time
    assert r.points_executed == 3


def test_cancel_holds_where_the_servos_are(make):
    ex, emu, _ = make(speed=1.0)
    ready(ex)
    fb = []
    r = ex.execute(plan_ramp(to=0.7, n=40), fb.append, lambda: len(fb) >= 10)
    assert r.canceled and not r.success and 0 < r.points_executed < 40
    # The hold is on the wire: the emulator takes it and the servos settle there.
    wait(lambda: all(abs(emu.state(i).present - emu.goals()[-1][1][i]) <= 1 for i in IDS),
         what='the servos settled at the hold')
    hold = emu.goals()[-1][1]
    assert all(abs(emu.state(i).present - hold[i]) <= 1 for i in IDS)
    assert hold[1] > 512 + 5          # stopped on the way, not sent back


def test_torque_off_on_shutdown(make):
    ex, emu, _ = make()
    ready(ex)
    ex.shutdown()
    assert not any(emu.state(i).torque for i in IDS)


def test_configuration_is_refused_before_bus_io():
    with pytest.raises(ConfigError, match='unknown servo model'):
        player_from_params({'servo_model': 'ax12', 'port': '/nonexistent'}, TABLE)
    with pytest.raises(ConfigError, match='unique'):
        player_from_params({'ids': [1, 1, 2, 3, 4, 5, 6, 7], 'port': '/nonexistent'}, TABLE)
    with pytest.raises(ConfigError, match='state_rate'):
        player_from_params({'state_rate': 5.0, 'port': '/nonexistent'}, TABLE)


def test_torque_off_request_stops_a_running_plan(make):
    import threading
    ex, emu, _ = make(speed=1.0)
    ready(ex)
    box, fb = {}, []
    t = threading.Thread(target=lambda: box.update(r=ex.execute(plan_ramp(to=0.7, n=60),
                                                                 fb.append, lambda: False)))
    t.start()
    wait(lambda: len(fb) >= 10, what='the plan under way')
    ok, msg = ex.set_torque(False)
    t.join(5)
    assert ok, msg
    r = box['r']
    assert not r.success and not r.canceled and 'torque off requested' in r.message
    assert 0 < r.points_executed < 60
    wait(lambda: not any(emu.state(i).torque for i in IDS), what='torque off')


def test_a_missing_port_leaves_the_driver_waiting_not_dead():
    ex = player_from_params({'port': '/dev/snapbot-no-such-port'}, TABLE).start()
    try:
        wait(lambda: 'cannot open /dev/snapbot-no-such-port' in ex.status()[1], what='open failure')
        assert ex.status()[0] is State.UNKNOWN and ex._thread.is_alive()
        assert ex.set_torque(True) == (False, 'bus not open')
    finally:
        ex.shutdown()


def goal_writes(emu) -> int:
    return sum(ins == p.SYNC_WRITE for _, ins in emu.instructions)


def stall_at_write(ex, n: int, seconds: float) -> None:
    """The player's thread held up for `seconds` in its n-th goal write of the
    next plan (what a stopped process or a blocked USB adapter does to it)."""
    write, count = ex.bus.write_goals, [0]

    def held(ticks):
        count[0] += 1
        write(ticks)
        if count[0] == n:
            time.sleep(seconds)
    ex.bus.write_goals = held


def test_a_short_stall_skips_the_missed_commands_never_a_burst_of_them(make):
    """Behind the plan by less than max_lateness: the latest due command is
    written, the missed ones are not sent all at once."""
    ex, emu, _ = make(max_lateness=1.0)
    ready(ex)
    n0 = goal_writes(emu)
    stall_at_write(ex, 5, 0.4)   # 8 commands' worth
    r = ex.execute(plan_ramp(n=40), lambda _: None, lambda: False)
    assert r.success, r.message
    assert goal_writes(emu) - n0 <= 40 - 6


def test_a_stall_past_max_lateness_stops_the_plan_and_holds(make):
    """The process stopped or the host suspended mid-plan: what would be played
    afterwards is not the plan, so it is not played."""
    ex, emu, _ = make(max_lateness=0.3)
    ready(ex)
    n0 = goal_writes(emu)
    stall_at_write(ex, 5, 0.8)
    r = ex.execute(plan_ramp(n=40), lambda _: None, lambda: False)
    assert not r.success and 'behind the plan at command 5' in r.message, r.message
    assert r.points_executed == 5
    wait_reads(emu)
    assert goal_writes(emu) - n0 <= 6            # the five, and at most the hold
    state, _, torque = ex.status()
    assert state is State.READY and torque       # a stall is not a servo fault
