"""snapbot_ros.stamps: seconds to builtin_interfaces and back."""
import pytest

from snapbot_ros.stamps import seconds, time_msg


@pytest.mark.parametrize('t', [0.0, 1e-9, 12.345678901, 1_797_367_044.125, 86_400.999999999])
def test_a_time_goes_out_and_back_to_the_nanosecond(t):
    msg = time_msg(t)
    assert 0 <= msg.nanosec < 1_000_000_000
    assert seconds(msg) == pytest.approx(t, abs=1e-9)

