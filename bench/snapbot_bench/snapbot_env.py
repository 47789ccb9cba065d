"""The simulated Snapbot as a gymnasium env for step-based learners (SAC), ROS-free.

The question a robot owner asks: how much robot time
until a gait is learned, DLPG against a step-based method that acts on what
the real robot can measure. This env is that method's robot: the
in-process ``SnapbotSim`` driven at 20 Hz, scored with the same reward
profile DLPG's episodes get, with the reward node's reset, settle and fall
handling (``snapbot_episode.episode``).

- Episode: reset to the home pose at the floor origin (the reward node's
  ``reset: sim``), 6 s of 20 Hz steps (120), then ``settle_time`` of physics
  holding the last goals, as the reward node waits before its end pose.
- Action (8,): joint goals in DLPG's normalised units, joint = home +
  half_range * a (the joint table's limits), clipped to [-1, 1]; a goal that
  is not finite or of the wrong shape is refused (ValueError, nothing moves).
- Observation (20,): the measured joints in the same units, the floor pose
  relative to the episode's start (x, y along and across the start heading,
  m; sin and cos of the heading change), and the previous action.
- Reward: the profile's reward of the episode's pose track so far, minus
  what was paid before (``R(track[:t]) - R(track[:t-1])``), so the step
  rewards of an episode add up to the profile's reward of its whole track
  (r_fwd and r_mov telescope; r_rot and r_track are functions of the track
  so far, paid as they change). A fall (tilt past ``fall_tilt``) ends the
  episode and pays ``fall_reward`` minus what was paid: the episode's sum is
  the profile's fall reward, as the reward node scores it.
- Walking out of the camera's view ends the episode (truncated), scored on
  the poses seen, as the reward node does; markers lost mid-view while
  upright (the reward node's ``invalid``) ends it too, outcome ``invalid``.
"""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

from snapbot_episode.episode import EpisodeSettings, near_edge
from snapbot_episode.rewards import EpisodeMeasurement, RewardProfile, measure, reward_profile

#: The reward node's pose rate in the sim (SimIO): the settle is sampled at it.
POSE_RATE = 30.0


def episode_reward(profile: RewardProfile, context: str, poses: list, tracking_error: float):
    """The profile's Reward of a pose track (x, y, yaw rows) and its largest tracking error."""
    if len(poses) >= 2:
        m = measure(np.asarray(poses, float), tracking_error)
    else:
        m = EpisodeMeasurement(0.0, 0.0, 0.0, tracking_error)
    return profile(context, m), m


class SnapbotEnv(gym.Env):
    """One context's episodes on a SnapbotSim (see the module docstring)."""

    metadata = {'render_modes': []}

    def __init__(self, sim=None, context: str = 'go_straight', profile: str | RewardProfile = 'curriculum_2',
                 settings: EpisodeSettings | None = None, episode_seconds: float = 6.0, rate: float = 20.0,
                 sim_overrides: dict | None = None):
        from snapbot_sim.simulator import SnapbotSim
        if settings is None:
            from snapbot_episode.settings import RewardSettings
            settings = RewardSettings.from_values().episode_settings()
        self.sim = sim if sim is not None else SnapbotSim(**(sim_overrides or {}))
        self.table = self.sim.table
        self.profile = profile if isinstance(profile, RewardProfile) else reward_profile(profile)
        if context not in self.profile.alpha:
            raise ValueError(f'unknown context {context!r}; expected one of {sorted(self.profile.alpha)}')
        if not (rate > 0 and episode_seconds > 0):
            raise ValueError(f'rate and episode_seconds must be positive, got {rate}, {episode_seconds}')
        self.context, self.settings, self.limits = context, settings, settings.limits
        self.dt = 1.0 / rate
        self.max_steps = int(round(episode_seconds * rate))
        self.n_sub = max(1, int(round(self.dt / self.sim.model.opt.timestep)))
        self.home = self.table.home.copy()
        self.half_range = 0.5 * (self.table.upper - self.table.lower)
        J = len(self.table)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (J,), np.float32)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (2 * J + 4,), np.float32)
        self._prev_action = np.zeros(J)
        self._poses: list[tuple[float, float, float]] = []
        self._stamps: list[float] = []
        self._tilts: list[tuple[float, float]] = []
        self._done = True

    # -- helpers ---------------------------------------------------------
    def goal(self, action) -> tuple[np.ndarray, np.ndarray]:
        """(the clipped action, its joint goals in rad): refused if not finite or of the wrong shape."""
        a = np.asarray(action, dtype=float)
        if a.shape != self.action_space.shape:
            raise ValueError(f'an action is {self.action_space.shape[0]} joint goals, got shape {a.shape}')
        if not np.all(np.isfinite(a)):
            raise ValueError(f'an action must be finite, got {a.tolist()}')
        a = np.clip(a, -1.0, 1.0)
        return a, self.table.clip(self.home + self.half_range * a)

    def _obs(self) -> np.ndarray:
        q = self.sim.joint_state()[0]
        x0, y0, yaw0 = self._poses[0]
        x, y, yaw = self._poses[-1]
        c, s = math.cos(yaw0), math.sin(yaw0)
        dx, dy = x - x0, y - y0
        rel = [c * dx + s * dy, -s * dx + c * dy, math.sin(yaw - yaw0), math.cos(yaw - yaw0)]
        return np.concatenate([(q - self.home) / self.half_range, rel, self._prev_action]).astype(np.float32)

    def _sample(self) -> str:
        """Take a pose (if the camera sees the markers) and check the tilt: '' or why the episode ends."""
        tilt, stamp = self.sim.tilt(), self.sim.time
        self._tilts.append((stamp, tilt))
        self.max_tilt = max(self.max_tilt, tilt)
        if tilt > self.limits.fall_tilt:
            return 'fall'
        if not self.sim.markers_visible():
            x, y = self._poses[-1][:2]
            return 'out_of_view' if near_edge(x, y, self.limits) else 'lost'
        self._poses.append(self.sim.body_pose())
        self._stamps.append(stamp)
        return ''

    # -- gymnasium -------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.sim.reset()
        self._prev_action = np.zeros(len(self.table))
        self._poses = [self.sim.body_pose()]
        self._stamps = [self.sim.time]
        self._tilts = [(self.sim.time, self.sim.tilt())]
        self.max_tracking_error = 0.0
        self.max_tilt = self.sim.tilt()
        self.paid = 0.0
        self.steps = 0
        self.sim_seconds = 0.0
        self._done = False
        return self._obs(), {}

    def step(self, action):
        if self._done:
            raise RuntimeError('the episode has ended: call reset() first')
        a, q = self.goal(action)
        self.sim.set_command(q)
        self.sim.step(self.n_sub)
        self.steps += 1
        self.sim_seconds += self.n_sub * self.sim.model.opt.timestep
        measured = self.sim.joint_state()[0]
        # The player's tracking error: the goal asked for against the joints just before the next one.
        self.max_tracking_error = max(self.max_tracking_error, float(np.max(np.abs(q - measured))))
        self._prev_action = a
        end = self._sample()
        if not end and self.steps >= self.max_steps:
            # The reward node's settle: physics goes on, goals held, sampled at the pose rate.
            n = max(1, int(round(1.0 / POSE_RATE / self.sim.model.opt.timestep)))
            for _ in range(int(math.ceil(self.settings.settle_time * POSE_RATE - 1e-9))):
                self.sim.step(n)
                self.sim_seconds += n * self.sim.model.opt.timestep
                end = self._sample()
                if end:
                    break
            end = end or 'time'
        r, m = episode_reward(self.profile, self.context, self._poses, self.max_tracking_error)
        outcome = {'fall': 'fall', 'lost': 'invalid'}.get(end, 'valid')
        total = self.profile.fall_reward if outcome == 'fall' else r.total
        reward = total - self.paid
        self.paid = total
        terminated = outcome == 'fall'
        truncated = end in ('time', 'out_of_view', 'lost')
        self._done = terminated or truncated
        info = {}
        if self._done:
            info = {'outcome': outcome, 'truncated': end in ('out_of_view', 'lost'), 'reward': total,
                    'r_fwd': r.r_fwd, 'r_rot': r.r_rot, 'r_mov': r.r_mov, 'r_track': r.r_track,
                    'd_fwd': m.d_fwd, 'd_total': m.d_total, 'heading_change': m.heading_change,
                    'tracking_error': m.tracking_error, 'max_tilt': self.max_tilt,
                    'steps': self.steps, 'sim_seconds': self.sim_seconds}
        return self._obs(), float(reward), terminated, truncated, info

    @property
    def track(self) -> np.ndarray:
        """The episode's pose track so far as the reward node keeps it (N, 4: sim time s,
        x m, y m, yaw rad): the poses the camera saw, which the reward is paid on."""
        return np.column_stack([self._stamps, np.asarray(self._poses, float).reshape(-1, 3)])

    @property
    def tilts(self) -> np.ndarray:
        """(M, 2: sim time s, tilt rad) of every sample, seen or not."""
        return np.asarray(self._tilts, float).reshape(-1, 2)

    def close(self) -> None:
        self.sim.close()


def evaluate_policy(act, context: str = 'go_straight', cfg: dict | None = None, trials: int | None = None,
                    seed: int = 0, profile: str | RewardProfile = 'curriculum_2',
                    settings: EpisodeSettings | None = None) -> list[dict]:
    """A closed-loop policy ``act(obs) -> action`` over the evaluator's perturbed sims
    (``evaluate.perturbed_sim``: trial 0 nominal, then scaled friction and mass and
    reset noise), judged by the evaluator's criteria (``evaluate.meets``, no fall)."""
    from snapbot_episode.rewards import meets
    from snapbot_evaluation.evaluate import load_evaluation, perturbed_sim
    cfg = cfg or load_evaluation()
    out = []
    for k in range(int(cfg['trials'] if trials is None else trials)):
        sim, f, m = perturbed_sim(k, cfg, seed)
        env = SnapbotEnv(sim, context, profile, settings)
        try:
            obs, _ = env.reset()
            done, info = False, {}
            while not done:
                obs, _, term, trunc, info = env.step(act(obs))
                done = term or trunc
            ok = info['outcome'] == 'valid' and meets(context, cfg['criteria'], info['d_fwd'],
                                                      info['heading_change'])
            out.append({'trial': k, 'friction_scale': f, 'mass_scale': m, 'passed': bool(ok),
                        **{key: info[key] for key in ('outcome', 'reward', 'd_fwd', 'heading_change', 'max_tilt')}})
        finally:
            env.close()
    return out
