"""The step-based baselines of the MuJoCo comparison: PPO, SAC, TD3, DDPG with parameter-space noise.

Every method sees the same task as DLPG (``gym_tasks.make_ppo_env``): gymnasium
HalfCheetah-v5 / Ant-v5 acting at 20 Hz, the paper's reward, 5 s episodes
(100 steps) and gymnasium's termination on Ant. Episodes are counted as DLPG
counts them: every episode the method runs, in order, exploration and warm-up
included, scored with the paper's reward (``EpisodeLog``, which sits below
any normalisation, so it sees the raw reward). A run stops after its
budget in episodes.

Hyperparameters (``HYPERPARAMS``) are rl-baselines3-zoo's for HalfCheetah-v4
and Ant-v4 (``ZOO_SOURCE``); what was not kept and why is in docs/dlpg.md.
``ddpg_pn`` is the paper's DDPG: actor and critic 64-64 ReLU, adaptive
parameter-space noise on the actor (Plappert et al. 2018) instead of action
noise (``ParamNoiseDDPG``).
"""
from __future__ import annotations

import copy
import json
import math
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from snapbot_bench.gym_tasks import make_ppo_env

#: Where the tuned settings come from: file and commit of DLR-RM/rl-baselines3-zoo.
ZOO_SOURCE = 'DLR-RM/rl-baselines3-zoo hyperparams/{ppo,sac,td3,ddpg}.yml @ 22e3ff2450fd92033f7f032915e1f64894a09584'

#: (method, task) -> (SB3 class name, kwargs, VecNormalize or None). n_timesteps is
#: not kept: the budget is in episodes. ``policy_kwargs`` activation names are strings
#: (JSON-able), turned into torch modules in ``build_model``.
HYPERPARAMS: dict[tuple[str, str], tuple[str, dict, dict | None]] = {
    # ppo.yml HalfCheetah-v4 (tuned), normalize: true
    ('ppo_zoo', 'halfcheetah'): ('PPO', {
        'batch_size': 64, 'n_steps': 512, 'gamma': 0.98, 'learning_rate': 2.0633e-05,
        'ent_coef': 0.000401762, 'clip_range': 0.1, 'n_epochs': 20, 'gae_lambda': 0.92,
        'max_grad_norm': 0.8, 'vf_coef': 0.58096,
        'policy_kwargs': {'log_std_init': -2, 'ortho_init': False, 'activation_fn': 'relu',
                          'net_arch': {'pi': [256, 256], 'vf': [256, 256]}}},
        {'norm_obs': True, 'norm_reward': True, 'gamma': 0.98}),
    # ppo.yml Ant-v4 (&mujoco-defaults): normalize: true, SB3 defaults otherwise
    ('ppo_zoo', 'ant'): ('PPO', {}, {'norm_obs': True, 'norm_reward': True, 'gamma': 0.99}),
    # sac.yml HalfCheetah-v4 / Ant-v4 (&mujoco-defaults): learning_starts 10000, SB3 defaults otherwise
    ('sac', 'halfcheetah'): ('SAC', {'learning_starts': 10000}, None),
    ('sac', 'ant'): ('SAC', {'learning_starts': 10000}, None),
    # td3.yml HalfCheetah-v4 / Ant-v4: normal action noise 0.1, lr 1e-3, batch 256, 400-300
    ('td3', 'halfcheetah'): ('TD3', {
        'learning_starts': 10000, 'train_freq': 1, 'gradient_steps': 1, 'learning_rate': 1e-3,
        'batch_size': 256, 'policy_kwargs': {'net_arch': [400, 300]}, 'action_noise_std': 0.1}, None),
    # the paper's DDPG (64-64 ReLU, parameter-space noise) with ddpg.yml's MuJoCo optimiser settings
    ('ddpg_pn', 'halfcheetah'): ('ParamNoiseDDPG', {
        'learning_starts': 10000, 'train_freq': 1, 'gradient_steps': 1, 'learning_rate': 1e-3,
        'batch_size': 256, 'policy_kwargs': {'net_arch': [64, 64], 'activation_fn': 'relu'}}, None),
}
HYPERPARAMS[('td3', 'ant')] = HYPERPARAMS[('td3', 'halfcheetah')]
HYPERPARAMS[('ddpg_pn', 'ant')] = HYPERPARAMS[('ddpg_pn', 'halfcheetah')]
BASELINES = ('ppo', 'ppo_zoo', 'sac', 'td3', 'ddpg_pn')


class EpisodeLog(gym.Wrapper):
    """Records every finished episode's return (the wrapped env's reward) and length, in order.

    Put it directly around the paper-reward env, below Monitor/VecNormalize, so
    normalisation never changes what is recorded. An episode counts when it
    terminates or is truncated; a reset mid-episode (never done by SB3) drops it.
    """

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.returns: list[float] = []
        self.lengths: list[int] = []
        self._ret, self._len = 0.0, 0

    def reset(self, **kw):
        self._ret, self._len = 0.0, 0
        return self.env.reset(**kw)

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        self._ret += float(r)
        self._len += 1
        if term or trunc:
            self.returns.append(self._ret)
            self.lengths.append(self._len)
            self._ret, self._len = 0.0, 0
        return obs, r, term, trunc, info


# --- adaptive parameter-space noise (Plappert et al. 2018, section 3 and appendix C) ---

@dataclass
class AdaptiveParamNoise:
    """The std of the Gaussian added to every actor parameter, adapted to a target action distance.

    After each measurement, std /= coef if the perturbed actor's actions are
    farther than ``target`` from the unperturbed ones, else std *= coef
    (OpenAI baselines' ``AdaptiveParamNoiseSpec``: 0.1, 0.2, 1.01; DDPG's
    distance is sqrt(mean (pi(s) - pi~(s))^2) in the [-1, 1] action scale).
    """

    std: float = 0.1
    target: float = 0.2
    coef: float = 1.01

    def __post_init__(self):
        if not (self.std > 0 and self.target > 0 and self.coef > 1):
            raise ValueError(f'need std > 0, target > 0, coef > 1; got {self.std}, {self.target}, {self.coef}')

    def adapt(self, distance: float) -> float:
        if not math.isfinite(distance):
            raise ValueError(f'action distance is not finite: {distance}')
        self.std = self.std / self.coef if distance > self.target else self.std * self.coef
        return self.std


def perturb(src: nn.Module, dst: nn.Module, std: float, generator: torch.Generator | None = None) -> None:
    """dst = src with N(0, std^2) added to every parameter; src is unchanged."""
    with torch.no_grad():
        for p_src, p_dst in zip(src.parameters(), dst.parameters(), strict=True):
            p_dst.copy_(p_src + std * torch.randn(p_src.shape, generator=generator, dtype=p_src.dtype))


def action_distance(actor: nn.Module, perturbed: nn.Module, obs: torch.Tensor) -> float:
    """sqrt(mean over states and action dims of (pi(s) - pi~(s))^2)."""
    with torch.no_grad():
        return float(torch.sqrt(torch.mean((actor(obs) - perturbed(obs)) ** 2)))


def _param_noise_ddpg_class():
    from stable_baselines3 import DDPG

    class ParamNoiseDDPG(DDPG):
        """SB3 DDPG exploring with a perturbed copy of the actor instead of action noise.

        The copy is re-drawn from the current actor at the start of every
        episode; every ``adapt_interval`` steps the noise std is adapted on a
        replay batch with a second, freshly perturbed copy (as baselines does).
        """

        def __init__(self, *args, param_noise: AdaptiveParamNoise | None = None, adapt_interval: int = 50,
                     **kw):
            self.param_noise = param_noise or AdaptiveParamNoise()
            self.adapt_interval = adapt_interval
            self.noise_log: list[tuple[int, float, float]] = []   # (step, distance, std after)
            super().__init__(*args, **kw)

        def _setup_model(self) -> None:
            super()._setup_model()
            self.perturbed_actor = copy.deepcopy(self.actor)
            self.adaptive_actor = copy.deepcopy(self.actor)
            self._noise_gen = torch.Generator().manual_seed(0 if self.seed is None else int(self.seed))
            self._perturbed_episode = -1
            self.n_perturbations = 0

        def _sample_action(self, learning_starts, action_noise=None, n_envs=1):
            if self.num_timesteps < learning_starts:
                return super()._sample_action(learning_starts, None, n_envs)
            if self._perturbed_episode != self._episode_num:
                perturb(self.actor, self.perturbed_actor, self.param_noise.std, self._noise_gen)
                self._perturbed_episode = self._episode_num
                self.n_perturbations += 1
            if self.num_timesteps % self.adapt_interval == 0 and self.replay_buffer.size() > 0:
                self.adapt_noise()
            obs, _ = self.policy.obs_to_tensor(self._last_obs)
            with torch.no_grad():
                scaled = self.perturbed_actor(obs).cpu().numpy().reshape((-1, *self.action_space.shape))
            scaled = np.clip(scaled, -1.0, 1.0)
            return self.policy.unscale_action(scaled), scaled

        def adapt_noise(self) -> float:
            obs = self.replay_buffer.sample(self.batch_size).observations
            perturb(self.actor, self.adaptive_actor, self.param_noise.std, self._noise_gen)
            d = action_distance(self.actor, self.adaptive_actor, obs)
            self.noise_log.append((self.num_timesteps, d, self.param_noise.adapt(d)))
            return d

    return ParamNoiseDDPG


_ACT = {'relu': nn.ReLU, 'tanh': nn.Tanh}


def paper_ppo_arch(obs_dim: int, act_dim: int) -> dict:
    """The paper's PPO sizes: first layer 5 x obs, second the geometric mean of the first and the output."""
    h1 = 5 * obs_dim
    return {'pi': [h1, int(round(math.sqrt(h1 * act_dim)))], 'vf': [h1, int(round(math.sqrt(h1)))]}


def build_model(method: str, task: str, env_id: str, seed: int, episodes: int):
    """(model, EpisodeLog, settings actually used) for one baseline run."""
    from stable_baselines3 import PPO, SAC, TD3
    from stable_baselines3.common.noise import NormalActionNoise
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    log = EpisodeLog(make_ppo_env(env_id))
    obs_dim, act_dim = log.observation_space.shape[0], log.action_space.shape[0]
    if method == 'ppo':
        # SB3 defaults, the paper's layer sizes; n_steps shrunk only for tiny (smoke-test) budgets
        steps = episodes * log.env.max_steps
        n_steps = min(2048, max(64, steps // 4 // 64 * 64))
        cls, kw, norm = 'PPO', {'n_steps': n_steps, 'batch_size': min(64, n_steps),
                                'policy_kwargs': {'net_arch': paper_ppo_arch(obs_dim, act_dim)}}, None
    else:
        cls, kw, norm = HYPERPARAMS[(method, task)]
        kw = copy.deepcopy(kw)
    used = {'class': cls, 'kwargs': copy.deepcopy(kw), 'vec_normalize': norm}
    pk = kw.get('policy_kwargs', {})
    if 'activation_fn' in pk:
        pk['activation_fn'] = _ACT[pk['activation_fn']]
    std = kw.pop('action_noise_std', None)
    if std is not None:
        kw['action_noise'] = NormalActionNoise(np.zeros(act_dim), std * np.ones(act_dim))
    env = DummyVecEnv([lambda: log])
    if norm is not None:
        env = VecNormalize(env, **norm)
    classes = {'PPO': PPO, 'SAC': SAC, 'TD3': TD3, 'ParamNoiseDDPG': _param_noise_ddpg_class()}
    model = classes[cls]('MlpPolicy', env, seed=seed, verbose=0, device='cpu', **kw)
    return model, log, used


def _stop_after(log: EpisodeLog, episodes: int):
    from stable_baselines3.common.callbacks import BaseCallback

    class StopAfterEpisodes(BaseCallback):
        """Stops at the first step after the budget's last episode: SB3 stores a
        step's transition only after this callback lets it, and a paused run
        must keep the last transition of its last episode. The step taken
        into the next episode is not counted (that episode never ends)."""

        def _on_step(self) -> bool:
            return len(log.returns) < episodes or log._len == 0

    return StopAfterEpisodes()


#: Methods whose runs can stop and go on (``run_baseline(state=...)``): the
#: off-policy learners that take hours on a CPU. A pause saves the model and
#: its optimisers (SB3's save) and the filled part of the replay buffer.
RESUMABLE = ('sac', 'td3')


def run_baseline(method: str, task: str, env_id: str, seed: int, episodes: int,
                 state: Path | None = None, more: int | None = None) -> dict:
    """Train until ``episodes`` episodes have finished; every episode's paper reward and length.

    With ``state`` (a directory; RESUMABLE methods) and ``more``, stop after
    at most ``more`` further episodes: the learner, its replay buffer and the
    episodes so far go to ``state``, and the next call with the same
    ``state`` goes on from there ('done' says whether the budget was
    reached). A pause falls between two episodes; the resumed learner starts
    a fresh one and its random streams are seeded anew from the seed and the
    episodes done, so a run in segments is reproducible for the same
    segments, but not equal to one run straight through.
    """
    torch.set_num_threads(1)
    if state is not None and method not in RESUMABLE:
        raise ValueError(f'{method} runs cannot pause and resume (only {RESUMABLE})')
    model, log, used = build_model(method, task, env_id, seed, episodes)
    spent = {'wall_s': 0.0, 'cpu_s': 0.0}
    if state is not None and (state / 'model.zip').exists():
        model, spent = _resume(model, log, state, seed)
    target = episodes if more is None else min(episodes, len(log.returns) + more)
    t0, c0 = time.time(), time.process_time()
    # A step cap far above any budget (Ant episodes may end early); the callback stops the run.
    model.learn(total_timesteps=episodes * log.env.max_steps * 10, callback=_stop_after(log, target),
                reset_num_timesteps=not model.num_timesteps)
    spent = {'wall_s': spent['wall_s'] + time.time() - t0, 'cpu_s': spent['cpu_s'] + time.process_time() - c0}
    done = len(log.returns) >= episodes
    if state is not None and not done:
        _pause(model, log, state, spent)
    out = {'rewards': log.returns[:episodes], 'steps': log.lengths[:episodes], **spent, 'done': done,
           'config': used, 'source': ZOO_SOURCE if method != 'ppo' else 'SB3 defaults'}
    if hasattr(model, 'noise_log'):
        out['param_noise'] = model.noise_log[::20]
    return out


def _pause(model, log: EpisodeLog, state: Path, spent: dict) -> None:
    """Everything a resumed run needs, written to a fresh directory first and then swapped in."""
    tmp = state.with_name(state.name + '.tmp')
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    model.save(tmp / 'model.zip')
    save_buffer(model.replay_buffer, tmp / 'replay_buffer.npz')
    (tmp / 'episodes.json').write_text(json.dumps({'returns': log.returns, 'lengths': log.lengths, **spent}))
    shutil.rmtree(state, ignore_errors=True)
    tmp.rename(state)


#: What a ReplayBuffer holds per transition (next_observations is None with optimize_memory_usage).
BUFFER_FIELDS = ('observations', 'next_observations', 'actions', 'rewards', 'dones', 'timeouts')


def save_buffer(buffer, path: Path) -> None:
    """The filled part of a replay buffer. SB3's save_replay_buffer pickles the
    whole allocation: 1.7 GB for Ant's million transitions after 2 episodes."""
    n = buffer.buffer_size if buffer.full else buffer.pos
    with open(path, 'wb') as f:
        np.savez(f, pos=buffer.pos, full=buffer.full,
                 **{k: getattr(buffer, k)[:n] for k in BUFFER_FIELDS if getattr(buffer, k, None) is not None})


def load_buffer(buffer, path: Path) -> None:
    """Into a buffer of the same shape (the one the loaded learner allocated)."""
    with np.load(path) as saved:
        for k in BUFFER_FIELDS:
            if k in saved:
                getattr(buffer, k)[:len(saved[k])] = saved[k]
        buffer.pos, buffer.full = int(saved['pos']), bool(saved['full'])


def _resume(fresh, log: EpisodeLog, state: Path, seed: int):
    """(the paused learner on the fresh env, the time it had spent); log gets its episodes back."""
    saved = json.loads((state / 'episodes.json').read_text())
    log.returns, log.lengths = list(saved['returns']), list(saved['lengths'])
    model = type(fresh).load(state / 'model.zip', env=fresh.get_env(), device='cpu')
    load_buffer(model.replay_buffer, state / 'replay_buffer.npz')
    model.set_random_seed(seed * 100_003 + len(log.returns))
    return model, {'wall_s': saved['wall_s'], 'cpu_s': saved['cpu_s']}
