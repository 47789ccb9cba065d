"""What holds the learner's next episode back: each reporter's latest errors,
until they clear or the reporter falls silent."""
import threading
import time

from dlpg_learner.holds import Holds, advice
from harness.clocks import ManualClock as Clock


def test_a_reporters_latest_report_replaces_its_last_and_others_add_up():
    clock = Clock()
    holds = Holds(stale=10.0, now=clock)
    assert holds.reasons() == []
    holds.report('snapbot_driver', ['servo 3 (fl_knee): hot: 63 C'])
    holds.report('battery_monitor', ['battery: low voltage: 6.2 V'])
    assert len(holds.reasons()) == 2
    holds.report('snapbot_driver', [])
    assert holds.reasons() == ['battery: low voltage: 6.2 V']


def test_a_silent_reporter_holds_nothing_back():
    clock = Clock()
    holds = Holds(stale=10.0, now=clock)
    holds.report('snapbot_driver', ['servo 3 (fl_knee): hot: 63 C'])
    clock.t = 9.0
    assert holds.reasons()
    clock.t = 10.5
    assert holds.reasons() == [] and holds.wait_clear(0.0)


def test_a_waiting_worker_goes_on_when_the_error_clears():
    holds = Holds()
    holds.report('snapbot_driver', ['servo 3 (fl_knee): hot: 63 C'])
    assert not holds.wait_clear(0.05)
    threading.Timer(0.2, holds.report, args=('snapbot_driver', [])).start()
    t0 = time.monotonic()
    assert holds.wait_clear(5.0) and time.monotonic() - t0 < 2.0


def test_each_hold_says_what_to_do():
    assert 'cool' in advice('servo 3 (fl_knee): hot: 63 C, 7.3 V, load 1 %')
    assert '--resume' in advice('servo 3 (fl_knee): low voltage: 40 C, 6.2 V, load 1 %')
    assert 'cable' in advice('servo 3 (fl_knee): not read: no reply (timeout)')
