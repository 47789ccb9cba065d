"""Flow control of the simulated camera in sim time: frames wait for the localizer.

A real camera never waits for whoever reads its images. A simulated one in
sim time can, and must if the world is to run as fast as rendering and
localization allow without dropping frames: faster than the localizer takes
them, its subscription queue overwrites frames it never saw, and a pose
missing there is an episode scored differently (or invalid: "no pose while
upright"), depending on the load. With the gate, the sim sends frame k only
once the localizer has said it processed every frame but the last `ahead`
(its per-frame stamp on snapbot_localizer/frame), so the physics, the
renderer and the localizer work as a pipeline at the speed of its slowest
stage, and no frame is lost to a queue.
"""
from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable


class FrameGate:
    """Frames in flight to a consumer, at most `ahead` unanswered.

    A frame the consumer never answers (lost, or the consumer gone) holds
    the camera back `timeout` s of wall time at most, and then counts as
    answered. Without a consumer (`connected()` false) nothing waits.
    """

    def __init__(self, ahead: int, timeout: float, connected: Callable[[], bool] = lambda: True):
        if ahead < 1:
            raise ValueError(f'ahead must be >= 1, got {ahead}')
        self.ahead, self.timeout, self.connected = int(ahead), float(timeout), connected
        self._cond = threading.Condition()
        self._in_flight: deque[float] = deque()
        self.given_up = 0   # frames counted as answered after the timeout

    def answered(self, stamp: float) -> None:
        """The consumer processed the frame stamped `stamp` (and so every earlier one)."""
        with self._cond:
            while self._in_flight and self._in_flight[0] <= stamp + 1e-9:
                self._in_flight.popleft()
            self._cond.notify_all()

    def send(self, stamp: float) -> None:
        """Block until the frame stamped `stamp` may go out, then count it in flight."""
        with self._cond:
            if not self.connected():
                self._in_flight.clear()
                return
            deadline = time.monotonic() + self.timeout
            while len(self._in_flight) >= self.ahead:
                left = deadline - time.monotonic()
                if left <= 0:
                    self._in_flight.popleft()
                    self.given_up += 1
                    deadline = time.monotonic() + self.timeout
                    continue
                self._cond.wait(left)
            self._in_flight.append(stamp)

    @property
    def in_flight(self) -> int:
        with self._cond:
            return len(self._in_flight)
