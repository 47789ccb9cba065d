"""The paper's MuJoCo comparison tasks (section IV-A) on gymnasium HalfCheetah-v5 and Ant-v5.

Episodes are 5 s at 20 Hz (gymnasium's dt = 0.05 s, 100 steps). The paper's
rewards replace gymnasium's, for every method alike (``PaperReward``):

- HalfCheetah: sum over steps of min(x_d / dt, 1) - 0.1 sum_i a_i^2;
- Ant: min(x_d / dt, 1) - 1e-4 (h_d^2 + y_d^2) - 1e-4 sum f_ext^2
  - 0.1 sum_i a_i^2 + 1, the episode ending when the ant is unhealthy
  (gymnasium's z range). The paper leaves units open: here h_d is the
  heading change since the episode start in degrees, y_d the sideways
  displacement since the start in metres, and f_ext the contact forces
  ``cfrc_ext`` of every body clipped to [-1, 1] as Ant-v2 did (they are only
  filled in by ``mj_rnePostConstraint``, called after every 20 Hz step).

DLPG and REINFORCE do not act at 20 Hz: their path is tracked by a PD
controller at every physics sub-step (5 of 0.01 s per step), aiming at the
GRP mean and its analytic derivative at the end of the sub-step; a PD that
acts only every 0.05 s tracks a 3 Hz gait poorly. Trajectory columns are
joints by name; actuators are matched to joints by name (Ant-v5's actuator
order is not its joint order). The step-based baselines (``gym_baselines``:
PPO, SAC, TD3, DDPG) act at 20 Hz on the same reward and episode
(``make_ppo_env``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import gymnasium as gym
import mujoco
import numpy as np

from dlpg.grp import GRPath
from dlpg.trainer import RolloutResult

#: PD gains in control units (ctrl in [-1, 1] is scaled by each actuator's gear).
#: Picked by DLPG's reward after 1000 episodes on seed 100 (not a benchmark seed):
#: stiffer gains track better but pay more of the 0.1 sum(a^2) cost (docs/dlpg.md).
DEFAULT_GAINS = {'HalfCheetah-v5': (2.0, 0.05), 'Ant-v5': (1.0, 0.1)}


@dataclass
class TaskConfig:
    """One simulated task: the environment, the episode, the tracking controller."""

    env_id: str = 'HalfCheetah-v5'
    """gymnasium id: HalfCheetah-v5 or Ant-v5."""
    episode_seconds: float = 5.0
    """Fixed episode length (paper: 5 s at 20 Hz)."""
    kp: float | None = None
    """Proportional gain in control units per rad (None: DEFAULT_GAINS)."""
    kd: float | None = None
    """Derivative gain in control units per rad/s (None: DEFAULT_GAINS)."""
    substep_control: bool = True
    """PD at every physics sub-step; False holds each 20 Hz step's torque (for comparison only)."""


def _yaw(quat_wxyz: np.ndarray) -> float:
    w, x, y, z = quat_wxyz
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


class PaperReward:
    """The paper's per-step reward for HalfCheetah or Ant, from MuJoCo data."""

    def __init__(self, env_id: str, dt: float):
        self.ant = env_id.startswith('Ant')
        self.dt = dt
        self.x0 = self.y0 = self.yaw0 = 0.0

    def begin(self, data) -> None:
        self.x0, self.y0 = float(data.qpos[0]), float(data.qpos[1])
        self.yaw0 = _yaw(data.qpos[3:7]) if self.ant else 0.0

    def step(self, x_before: float, data, action_sq: float) -> tuple[float, dict]:
        """Reward of one 20 Hz step; ``action_sq`` = sum_i a_i^2 over the step (mean over sub-steps)."""
        forward = min((float(data.qpos[0]) - x_before) / self.dt, 1.0)
        terms = {'forward': forward, 'ctrl': -0.1 * action_sq}
        if self.ant:
            h_d = math.degrees(_wrap(_yaw(data.qpos[3:7]) - self.yaw0))
            y_d = float(data.qpos[1]) - self.y0
            f = np.clip(data.cfrc_ext, -1.0, 1.0)
            terms.update(heading=-1e-4 * (h_d ** 2 + y_d ** 2), contact=-1e-4 * float(np.sum(f ** 2)),
                         survive=1.0)
        return float(sum(terms.values())), terms

    def healthy(self, data) -> bool:
        if not self.ant:
            return True
        z = float(data.qpos[2])
        return bool(np.all(np.isfinite(data.qpos)) and 0.2 <= z <= 1.0)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


class GymTask:
    """A rollout function for the Trainer: track a GRP path for one episode, return the paper's reward."""

    def __init__(self, cfg: TaskConfig, seed: int = 0):
        self.cfg = cfg
        self.env = gym.make(cfg.env_id)
        self.env.reset(seed=seed)
        u = self.env.unwrapped
        self.model, self.data = u.model, u.data
        self.frame_skip = u.frame_skip
        self.dt = self.model.opt.timestep * self.frame_skip
        self.n_steps = int(round(cfg.episode_seconds / self.dt))
        m = self.model
        # Trajectory columns: the actuated hinge joints, in the model's joint order, by name.
        act_joint = [int(m.actuator_trnid[a, 0]) for a in range(m.nu)]
        joints = sorted(set(act_joint))
        self.joint_names = tuple(m.joint(j).name for j in joints)
        self.actuator_of = np.array([act_joint.index(j) for j in joints])
        self.qadr = np.array([m.jnt_qposadr[j] for j in joints])
        self.dadr = np.array([m.jnt_dofadr[j] for j in joints])
        self.lower = m.jnt_range[joints, 0].copy()
        self.upper = m.jnt_range[joints, 1].copy()
        kp, kd = DEFAULT_GAINS.get(cfg.env_id, (2.0, 0.1))
        self.kp = kp if cfg.kp is None else cfg.kp
        self.kd = kd if cfg.kd is None else cfg.kd
        self.reward = PaperReward(cfg.env_id, self.dt)
        lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
        self.ctrl_lo, self.ctrl_hi = lo[self.actuator_of], hi[self.actuator_of]

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    def __call__(self, path: GRPath, context: int = 0) -> RolloutResult:
        return self.rollout(path)

    def rollout(self, path: GRPath, reset_seed: int | None = None) -> RolloutResult:
        """``reset_seed``: this start state instead of the next of the stream seeded once (paths
        compared on common start states: scripts/bench.sh ceiling_gym)."""
        m, d = self.model, self.data
        self.env.reset(seed=reset_seed)  # gymnasium's start state and reset noise
        self.reward.begin(d)
        start = self.start_state()
        h = m.opt.timestep
        t = h * np.arange(1, self.n_steps * self.frame_skip + 1)
        q_des = np.clip(path.positions(t), self.lower, self.upper)
        qd_des = path.velocities(t)
        total, err, steps = 0.0, 0.0, 0
        terms_sum: dict = {}
        ctrl = np.zeros(m.nu)
        for k in range(self.n_steps):
            x_before = float(d.qpos[0])
            a_sq = 0.0
            for j in range(self.frame_skip):
                i = k * self.frame_skip + j
                q, qd = d.qpos[self.qadr], d.qvel[self.dadr]
                err += float(np.abs(q_des[i] - q).mean())
                if self.cfg.substep_control or j == 0:
                    # aim at the end of this sub-step (held: at the end of the 20 Hz step)
                    a = i if self.cfg.substep_control else (k + 1) * self.frame_skip - 1
                    u = np.clip(self.kp * (q_des[a] - q) + self.kd * (qd_des[a] - qd), self.ctrl_lo, self.ctrl_hi)
                ctrl[self.actuator_of] = u
                d.ctrl[:] = ctrl
                mujoco.mj_step(m, d)
                a_sq += float(u @ u)
            mujoco.mj_rnePostConstraint(m, d)
            r, terms = self.reward.step(x_before, d, a_sq / self.frame_skip)
            total += r
            steps += 1
            for key, v in terms.items():
                terms_sum[key] = terms_sum.get(key, 0.0) + v
            if not self.reward.healthy(d):
                break
        return RolloutResult(total, True, {'steps': steps, 'tracking_error': err / (steps * self.frame_skip),
                                           'x': float(d.qpos[0]), **terms_sum}, covariates=start)

    def start_state(self) -> np.ndarray:
        """The reset's draw the path cannot react to: qpos and qvel away from the model's initial
        state, without the horizontal position the rewards are relative to (x; Ant also y)."""
        d, skip = self.data, 2 if self.reward.ant else 1
        return np.concatenate([d.qpos[skip:] - self.model.qpos0[skip:], d.qvel])


class PaperRewardWrapper(gym.Wrapper):
    """gymnasium env with the paper's reward and a fixed 5 s episode, for PPO."""

    def __init__(self, env: gym.Env, env_id: str, episode_seconds: float = 5.0):
        super().__init__(env)
        self.dt = env.unwrapped.dt
        self.max_steps = int(round(episode_seconds / self.dt))
        self.reward_fn = PaperReward(env_id, self.dt)
        self._t = 0

    def reset(self, **kw):
        obs, info = self.env.reset(**kw)
        self.reward_fn.begin(self.env.unwrapped.data)
        self._t = 0
        return obs, info

    def step(self, action):
        d = self.env.unwrapped.data
        x_before = float(d.qpos[0])
        obs, _, terminated, truncated, info = self.env.step(action)
        a = np.clip(np.asarray(action, float), -1.0, 1.0)
        reward, _ = self.reward_fn.step(x_before, d, float(a @ a))
        self._t += 1
        truncated = truncated or self._t >= self.max_steps
        return obs, reward, terminated, truncated, info


def make_ppo_env(env_id: str, episode_seconds: float = 5.0) -> gym.Env:
    """The same task for PPO: the paper's reward, 5 s episodes, gymnasium's termination."""
    env = gym.make(env_id)
    env = PaperRewardWrapper(env, env_id, episode_seconds)
    return env
