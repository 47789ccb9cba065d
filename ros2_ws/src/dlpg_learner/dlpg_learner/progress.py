"""What a training says on the terminal while it runs and when it ends:
a progress line (tqdm's meter: valid episodes, rate, elapsed, time left) with
the stage, the updates, the recent rewards and falls, at most every `period`
s of wall time; and a summary at the end. ROS-free: learner_node logs the lines.
"""
from __future__ import annotations

import time
from collections import deque

from tqdm import tqdm

#: Episodes the recent mean reward and fall count are taken over.
RECENT = 50


def clock(seconds: float) -> str:
    return tqdm.format_interval(seconds)


class Progress:
    """Counts since the learner started (a resumed run counts on from its episodes)."""

    def __init__(self, status: dict, period: float = 10.0, now=time.monotonic):
        self.now, self.period = now, period
        self.start, self.last = now(), -float('inf')
        self.done0 = status['episodes_done']   # valid episodes before this start (a resume)
        self.total = status['episodes_total']
        self.recorded = self.failed = self.falls = 0
        self.recent: deque[tuple[float, bool]] = deque(maxlen=RECENT)   # (reward, fell) of valid ones
        # Robot time (s, the trajectories' own), episodes apart from walking back.
        self.episode_time = self.walk_time = 0.0
        self.walks = self.walk_steps = 0
        self.calls, self.call_time = 0, 0.0   # the person at the robot: calls, and s they took

    def add(self, valid: bool, reward: float, outcome: str, duration: float = 0.0) -> None:
        self.recorded += 1
        self.episode_time += duration
        if not valid:
            self.failed += 1
            return
        fell = outcome == 'fall'
        self.falls += fell
        self.recent.append((reward, fell))

    def walked(self, steps: int, duration: float) -> None:
        """A walk-back between episodes: its gait cycles and robot time."""
        self.walks += 1
        self.walk_steps += steps
        self.walk_time += duration

    def operator(self, needed: bool, waited: float) -> None:
        """A call for the person at the robot (needed), or its end after `waited` s."""
        self.calls += needed
        self.call_time += waited

    def robot_time(self) -> str:
        """Where the robot's time went, once it walked back: '' before."""
        if not self.walks:
            return ''
        share = 100 * self.walk_time / max(1e-9, self.walk_time + self.episode_time)
        return (f'robot time {clock(self.episode_time)} in episodes, {clock(self.walk_time)} walking back '
                f'({share:.0f} %, {self.walks} walk-backs, {self.walk_steps} gait cycles)')

    def due(self) -> bool:
        """Whether a progress line is due (and, if so, the next one only after `period`)."""
        if self.now() - self.last < self.period:
            return False
        self.last = self.now()
        return True

    def line(self, status: dict) -> str:
        done = status['episodes_done']
        stage = 'done' if status['stage'] is None else f"stage {status['stage'] + 1} {status['profile']}"
        # The meter counts the valid episodes since this start; a resumed run says where the run is.
        prefix = stage if not self.done0 else f'run {done}/{self.total}, {stage}'
        meter = tqdm.format_meter(done - self.done0, self.total - self.done0, self.now() - self.start,
                                  ncols=0, prefix=prefix, unit='ep')
        text = f"{meter} valid episodes; updates {status['updates']}"
        if self.recent:
            rewards = [r for r, _ in self.recent]
            text += (f'; last {len(rewards)}: mean reward {sum(rewards) / len(rewards):.1f}, '
                     f'falls {sum(f for _, f in self.recent)}')
        if self.failed:
            text += f'; failed {self.failed}'
        if self.walks:
            text += '; ' + self.robot_time()
        if self.calls:
            text += f'; operator called {self.calls} times'
        return text

    def summary(self, status: dict, run_dir: str, complete: bool) -> str:
        """The last word of a start: what was done, and what to do next."""
        head = 'training complete' if complete else 'training stopped'
        done = status['episodes_done']
        rate = f" ({100 * status['falls'] / done:.1f} %)" if done else ''
        text = (f"{head}: {done}/{self.total} valid episodes, {status['falls']} falls{rate}, "
                f"updates {status['updates']}; "
                f'since this start {self.recorded} episodes ({self.failed} failed, {self.falls} falls) '
                f'in {clock(self.now() - self.start)}. ')
        if self.walks:
            walked = self.robot_time()
            text += f'{walked[0].upper()}{walked[1:]}. '
        if self.calls:
            text += f'The operator was called {self.calls} times ({clock(self.call_time)} in all). '
        if complete:
            return text + f'Check the gaits: scripts/run_node.sh snapbot_evaluation evaluate {run_dir}'
        return text + f'Resume: scripts/train_sim.sh --resume {run_dir} (with the same learner parameters)'
