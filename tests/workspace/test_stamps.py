"""snapbot_ros.stamps: seconds to builtin_interfaces and back, and the sim's reset time."""
import pytest

from snapbot_ros.stamps import RESET_AT, reset_stamp, seconds, time_msg


@pytest.mark.parametrize('t', [0.0, 1e-9, 12.345678901, 1_797_367_044.125, 86_400.999999999])
def test_a_time_goes_out_and_back_to_the_nanosecond(t):
    msg = time_msg(t)
    assert 0 <= msg.nanosec < 1_000_000_000
    assert seconds(msg) == pytest.approx(t, abs=1e-9)


def test_the_reset_reply_gives_its_time_back_and_other_replies_none():
    message = 'home pose at (0, 0, 0), friction x1.000, mass x1.000, ' + RESET_AT.format(1234.5678901234)
    assert reset_stamp(message) == pytest.approx(1234.567890123, abs=1e-9)
    assert reset_stamp('home pose at (0, 0, 0), friction x1.000, mass x1.000') is None
    assert reset_stamp('reset at 12 s') is None  # not the sim's format: the caller falls back
