"""The camera's flow control in sim time (snapbot_sim.frame_gate), without ROS."""
import threading
import time

import pytest

from snapbot_sim.frame_gate import FrameGate


def test_frames_go_out_while_fewer_than_ahead_are_unanswered():
    gate = FrameGate(ahead=2, timeout=5.0)
    gate.send(0.1)
    gate.send(0.2)
    assert gate.in_flight == 2
    gate.answered(0.1)
    t0 = time.monotonic()
    gate.send(0.3)
    assert time.monotonic() - t0 < 0.5 and gate.in_flight == 2


def test_a_frame_waits_for_the_consumer_and_goes_out_once_answered():
    gate = FrameGate(ahead=1, timeout=5.0)
    gate.send(0.1)
    sent = threading.Event()
    sender = threading.Thread(target=lambda: (gate.send(0.2), sent.set()))
    sender.start()
    assert not sent.wait(0.3), 'sent before the consumer answered the frame in flight'
    gate.answered(0.1)
    assert sent.wait(2.0)
    sender.join()
    assert gate.given_up == 0


def test_an_answer_covers_every_earlier_frame():
    gate = FrameGate(ahead=3, timeout=5.0)
    for stamp in (0.1, 0.2, 0.3):
        gate.send(stamp)
    gate.answered(0.2)   # the localizer answers in order; 0.1's answer was lost
    assert gate.in_flight == 1


def test_a_frame_never_answered_holds_the_camera_back_only_the_timeout():
    gate = FrameGate(ahead=1, timeout=0.2)
    gate.send(0.1)
    t0 = time.monotonic()
    gate.send(0.2)
    waited = time.monotonic() - t0
    assert 0.15 < waited < 1.5 and gate.given_up == 1 and gate.in_flight == 1


def test_without_a_consumer_nothing_waits():
    connected = [False]
    gate = FrameGate(ahead=1, timeout=5.0, connected=lambda: connected[0])
    t0 = time.monotonic()
    for i in range(5):
        gate.send(0.1 * i)
    assert time.monotonic() - t0 < 0.5 and gate.in_flight == 0
    connected[0] = True
    gate.send(1.0)
    assert gate.in_flight == 1


def test_ahead_must_be_at_least_one():
    with pytest.raises(ValueError, match='ahead must be >= 1'):
        FrameGate(ahead=0, timeout=1.0)
