"""Walking the robot back between episodes, ROS-free: where it must stand so
that the next episode stays in the camera's view, and the step that takes it
there.

On the robot every episode that ends where the next one could walk out of
the view costs a person carrying it back. A robot that still stands in view
can walk back itself: ``WalkBack.step`` looks at its pose and answers with a
context to play for one gait cycle (``turn_left``, ``turn_right``,
``go_straight``), or None once it stands ready. Closed loop: the learner plays
one cycle, reads the pose the reward node measured at its end, and asks
again. Ready means inside the reward node's workspace (where its reset
starts an episode) with room in view (less its margin) for the next
episode: the point ``reach`` ahead, which any gait may walk to; for a turn,
which turns about where it stands, a disc of ``turn_reach`` around the
robot will also do, whichever way it faces. With the room a context
needs known, the learner can choose the next context from where the robot
stands instead of walking it back (dlpg_learner.run.TrainingRun.next_episode).

The steps, cheapest first: inside the workspace, turn in place to the
nearest heading that is ready with room to spare (a turn cycle must not
step across it); otherwise turn towards the workspace's middle
and walk there. Each step assumes only what the hand-written gaits do on
every robot variant (snapbot_description.gaits.walk_back; the tests check
it): a turn turns the robot by 39 degrees or more (the first after a turn the
other way; 45-62 after that) moving it 4 cm at most, a trot moves it 11 cm
or more forward turning 12 degrees at most. A run's own turn may turn further a
cycle (``turn_step``): the headings turned to and the heading tolerance
then widen with it, so that no step can cross them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from snapbot_episode.rewards import meets

#: Headings tried when looking for the nearest ready one, rad.
_HEADINGS = [math.radians(d) for d in range(-180, 180, 5)]
#: rad a hand-written turn cycle turns at most (tests/snapbot_evaluation/test_walk_back_sim.py).
TURN_STEP = math.radians(62)
#: m a hand-written turn cycle moves the robot at most (the same test).
TURN_MOVE = 0.04
#: Contexts that turn about where they stand.
TURNS = frozenset({'turn_left', 'turn_right'})


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


@dataclass(frozen=True)
class WalkBack:
    view: tuple[float, float, float, float]
    """xmin, xmax, ymin, ymax (m) of the floor the camera sees (the reward node's view)."""
    view_margin: float
    """m kept from the view's edge (the reward node's view_margin)."""
    workspace: tuple[float, float, float, float]
    """xmin, xmax, ymin, ymax (m) where the reward node's reset starts an episode."""
    reach: float
    """m ahead of the robot that must lie in view: about what the longest gait walks."""
    heading_tolerance: float
    """rad: facing the workspace's middle within this, walk; else turn first."""
    turn_reach: float = 0.25
    """m around the robot that must lie in view before a turn (``turns``)."""
    turns: frozenset = TURNS
    """Contexts that turn about where they stand."""
    turn_step: float = TURN_STEP
    """rad a turn cycle turns at most. Half of it either side of a heading turned
    to must be ready too, and the heading tolerance is at least half of it:
    a narrower window a turn would step across for ever."""

    def __post_init__(self):
        for name in ('view', 'workspace'):
            x0, x1, y0, y1 = getattr(self, name)
            if not (x0 < x1 and y0 < y1):
                raise ValueError(f'{name} must be [xmin, xmax, ymin, ymax] with min < max')
        if self.reach < 0 or self.turn_reach < 0 or self.view_margin < 0 or not 0 < self.heading_tolerance < math.pi:
            raise ValueError('reach, turn_reach and view_margin must be >= 0, heading_tolerance in (0, pi)')
        if not 0 < self.turn_step < math.pi:
            raise ValueError('turn_step must be in (0, pi)')

    def _inside(self, x: float, y: float, box, margin: float = 0.0) -> bool:
        x0, x1, y0, y1 = box
        return x0 + margin <= x <= x1 - margin and y0 + margin <= y <= y1 - margin

    def ready(self, x: float, y: float, yaw: float, context: str | None = None) -> bool:
        """Whether an episode of this context (None: any) may start here: in the
        workspace, with ``reach`` ahead in view, or for a turn ``turn_reach`` around."""
        if not self._inside(x, y, self.workspace):
            return False
        if context in self.turns and self._inside(x, y, self.view, self.view_margin + self.turn_reach):
            return True
        ahead = (x + self.reach * math.cos(yaw), y + self.reach * math.sin(yaw))
        return self._inside(*ahead, self.view, self.view_margin)

    def step(self, x: float, y: float, yaw: float, context: str | None = None) -> str | None:
        """The context to play for one cycle from this pose towards ready for
        ``context`` (None: any); None: ready."""
        if self.ready(x, y, yaw, context):
            return None
        if self._inside(x, y, self.workspace):
            half = 0.5 * self.turn_step
            turns = [_wrap(h - yaw) for h in _HEADINGS
                     if all(self.ready(x, y, h + d) for d in (-half, 0.0, half))]
            if turns:
                return 'turn_left' if min(turns, key=abs) > 0 else 'turn_right'
        x0, x1, y0, y1 = self.workspace
        bearing = math.atan2(0.5 * (y0 + y1) - y, 0.5 * (x0 + x1) - x)
        error = _wrap(bearing - yaw)
        if abs(error) > max(self.heading_tolerance, 0.5 * self.turn_step + math.radians(5)):
            return 'turn_left' if error > 0 else 'turn_right'
        return 'go_straight'


class OwnGaits:
    """Which of a run's own gaits may walk the robot back: a context's once
    each of its last ``last`` episodes played from the policy (the band's
    noise around it, no p0) met the context's criteria upright (``criteria``:
    rewards.load_criteria(); they judge 3 cycles, ``repeats``), a turn's
    also moving the robot no further over them than a hand-written turn
    cycle may (TURN_MOVE): the walk-back turns about where the robot stands,
    often at the view's edge, and a learned turn that walks there walks out
    of view. Before that, and after any of them falls short again, the
    hand-written gait walks. ``turn_step``: how far the own turns turn a
    cycle, at most, from the same episodes (their heading over ``repeats``
    cycles, 20 % to spare)."""

    def __init__(self, criteria: dict, last: int, repeats: int, turns: frozenset = TURNS):
        self.criteria, self.last, self.repeats, self.turns = criteria, int(last), int(repeats), turns
        self._recent: dict[str, list[tuple[bool, float]]] = {c: [] for c in criteria}

    def add(self, context: str, source: str, outcome: str, d_fwd: float, heading: float,
            moved: float = math.nan) -> None:
        """One recorded episode (an episodes.jsonl line's fields; m, rad; ``moved``:
        start to end, m, ``d_moved``; unknown (nan) keeps a turn off)."""
        if self.last < 1 or source != 'policy' or context not in self._recent or outcome not in ('valid', 'fall'):
            return   # last 0: hand-written only, nothing to keep
        ok = outcome == 'valid' and meets(context, self.criteria, d_fwd, heading)
        if context in self.turns:
            ok = ok and moved <= TURN_MOVE
        recent = self._recent[context]
        recent.append((ok, heading))
        del recent[:-self.last]

    def passing(self, context: str) -> bool:
        recent = self._recent.get(context, [])
        return self.last > 0 and len(recent) == self.last and all(ok for ok, _ in recent)

    def turn_step(self, contexts) -> float:
        """rad a cycle of these own turns turns at most (TURN_STEP if none)."""
        steps = [1.2 * abs(h) / self.repeats for c in contexts for _, h in self._recent.get(c, [])]
        return min(max(steps + [TURN_STEP]), math.radians(80))
