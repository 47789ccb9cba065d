"""builtin_interfaces Time and Duration to and from seconds, in one place
(integer nanoseconds on the way in, so no float rounding leaks into `sec`)."""
from __future__ import annotations

from builtin_interfaces.msg import Duration, Time


def seconds(stamp: Time | Duration) -> float:
    """s of a Time (since its clock's epoch) or a Duration."""
    return stamp.sec + 1e-9 * stamp.nanosec


def _split(t: float) -> tuple[int, int]:
    return divmod(int(round(float(t) * 1e9)), 1_000_000_000)


def time_msg(t: float) -> Time:
    sec, nanosec = _split(t)
    return Time(sec=sec, nanosec=nanosec)


def duration_msg(t: float) -> Duration:
    sec, nanosec = _split(t)
    return Duration(sec=sec, nanosec=nanosec)

