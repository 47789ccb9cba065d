"""Why the learner must not start an episode now: the robot's own reports
(a servo too hot, the battery low, a servo that does not answer), gathered
from each source and waited out. ROS-free; learner_node feeds it from
/diagnostics and its workers wait on it before each episode.

A source's report replaces its last one. A source silent for `stale` s no
longer holds anything back: a node that died is the supervisor's business
(it stops the training), and a hold that outlived its reporter would pause
the training for good.
"""
from __future__ import annotations

import threading
import time

#: What the operator can do about a hold, by the words of its reason.
WHAT_TO_DO = (('hot', 'letting it cool; training goes on by itself below the limit'),
              ('low voltage', 'change the battery: Ctrl-C, swap it, then train_sim.sh --resume RUN '
                              '(or start_graph.sh ... --learner with resume:=true)'),
              ('not read', "check the servo's cable and power"))


def advice(reason: str) -> str:
    return next((what for words, what in WHAT_TO_DO if words in reason), 'waiting for it to clear')


def needs_person(reason: str) -> bool:
    """Whether a hold waits for a person (a battery, a cable), not for time (heat)."""
    return 'hot' not in reason


class Holds:
    def __init__(self, stale: float = 10.0, now=time.monotonic):
        self.stale, self.now = stale, now
        self._reports: dict[str, tuple[float, tuple[str, ...]]] = {}
        self._changed = threading.Condition()

    def report(self, source: str, reasons: list[str]) -> None:
        with self._changed:
            self._reports[source] = (self.now(), tuple(reasons))
            self._changed.notify_all()

    def reasons(self) -> list[str]:
        """What holds the next episode back now (empty: nothing)."""
        with self._changed:
            return self._current()

    def _current(self) -> list[str]:
        now = self.now()
        return [r for t, reasons in self._reports.values() if now - t <= self.stale for r in reasons]

    def wait_clear(self, timeout: float) -> bool:
        """Block until nothing holds, at most `timeout` s; True if clear."""
        with self._changed:
            return self._changed.wait_for(lambda: not self._current(), timeout)
