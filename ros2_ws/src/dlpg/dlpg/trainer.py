"""Algorithm 1 as a reusable trainer with a pluggable rollout.

The same loop drives gymnasium (``scripts/bench.sh bench_gym``) and the ROS graph
(the learner node): it only needs a way to turn a path and a context into a
reward. Two ways to drive it:

- pull: ``Trainer(cfg, rollout).run(n_episodes)`` calls
  ``rollout(path: GRPath, context: int) -> float | RolloutResult``;
- push (a ROS node, several workers): ``p = trainer.propose()``, run
  ``p.path`` somewhere, then ``trainer.record(p, reward)``; an update runs
  by itself after every ``rollouts_per_update`` recorded episodes.

All randomness comes from two generators seeded in ``__init__`` (numpy for
contexts, p0 and the GRP band; torch for z, minibatches and the network
initialisation), and both are in the checkpoint, so ``load`` then
continuing gives the same next update as never stopping. Checkpoint between
``record`` and the next ``propose``: proposals in flight are not saved.
"""
from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Union

import numpy as np
import torch
import yaml

from dlpg.grp import GRPath, GRPSpace
from dlpg.policy import LatentPolicy, MeanPolicy, one_hot
from dlpg.reinforce import reinforce_update
from dlpg.update import dlpg_update
from dlpg.weights import TRANSFORMS, reward_weights


@dataclass
class DLPGConfig:
    """Hyperparameters of DLPG and its REINFORCE baseline. The defaults below serve
    configs built in code (tests); config/dlpg.yaml (Snapbot) and the benchmark's
    files state every field, so none of them falls back on these (tests hold them
    to it)."""

    # --- the trajectory: a GRP through anchors (section III-A) ---
    n_joints: int = 8
    """J, joints per trajectory."""
    n_anchors: int = 10
    """M, anchors a joint, counting a periodic set's repeated last anchor (paper: 10 Snapbot, 20 MuJoCo)."""
    period: float = 2.0
    """Seconds covered by the anchors: one gait cycle when periodic (Snapbot 2 s; 1/3 s, 1/2 s MuJoCo)."""
    periodic: bool = True
    """First anchor equals last and the path repeats smoothly (the gait is played several times)."""
    length_ratio: float = 0.125
    """SE length scale as a fraction of the period. The paper's "1/(4T)" read as seconds is
    longer than the period and flattens the mean; a fraction of the period keeps it expressive."""

    # --- the policy (section III-B) ---
    n_contexts: int = 3
    """Size of the one-hot context c (Snapbot: turn left, go straight, turn right; 1 = no context)."""
    latent_dim: int = 32
    """Size of z."""
    hidden: tuple[int, ...] = (256, 256)
    """Hidden layer sizes of encoder and decoder (paper: 256 Snapbot, 128 MuJoCo)."""
    activation: str = 'tanh'
    """Hidden activation (paper: tanh Snapbot, softplus MuJoCo)."""
    laplace_b: float = 1.0
    """Scale b of the Laplace likelihood, eq. 10 (paper: 1), in normalised anchor units."""

    # --- Algorithm 1: exploration ---
    algorithm: str = 'dlpg'
    """'dlpg' (eqs. 8-9) or 'reinforce' (eq. 5, the paper's baseline)."""
    rollouts_per_update: int = 50
    """Episodes between updates (paper: 50; 50 HalfCheetah, 100 Ant)."""
    prior_prob: float = 0.5
    """p0 is used with probability prior_prob * exp(-step / prior_decay) (paper: 0.5 exp(-step/2))."""
    prior_decay: float = 2.0
    """See prior_prob."""
    prior_std: float = 0.5
    """Standard deviation of p0's paths away from the pinned start and end, normalised units."""
    noise_std: float = 0.2
    """Exploration: std, at the anchors, of the smooth leveraged-GRP band sampled around the
    decoded anchors (normalised units); sets the anchors' leverage (Fig. 1b)."""
    noise_decay: float = 0.9
    """The band's std is multiplied by this after every update ..."""
    noise_min: float = 0.05
    """... down to this floor."""
    fall_shrink: float = 1.0
    """A fall while a policy path played multiplies the band of its context (and of the
    context's mirror image) by this; 1: off. Rank weights give a fall no more weight than
    any episode outside the best, so nothing else steers exploration away from a gait the
    band's noise throws over (docs/gaits.md, where the falls come from). An extension of
    the paper."""
    fall_regrow: float = 1.25
    """Each update without such a fall in a context multiplies its band by this, back up
    to the schedule's (noise_std)."""
    fall_floor: float = 0.1
    """The least share of the schedule's band that falls can leave a context."""
    met_weight: float = 1.0
    """p(c), the paper's line 4: each context's weight is 1 less the share of its last
    ``met_window`` policy episodes that met its criteria (``RolloutResult.met``), but at
    least this; 1: uniform, the paper's. A context that already does what it is for gives
    its episodes to one that does not yet (docs/dlpg.md). An extension of the paper."""
    met_window: int = 10
    """Policy episodes of a context that met_weight looks back on; fewer count as none met."""

    # --- the update ---
    lr: float = 1e-3
    """Adam learning rate (the optimiser and networks carry over between updates)."""
    n_iters: int = 200
    """Minibatch steps per update on D_train = D_{step-1} U D_step."""
    batch_size: int = 128
    """Minibatch size."""
    kl_weight: float = 0.3
    """Weight of the KL term (eq. 9). 1 collapsed the posterior on HalfCheetah (KL ~ 1e-5);
    0.05 keeps the KL up but lets z ~ p(z) decode to paths between the learned modes."""
    weight_transform: str = 'exp'
    """Reward-to-weight transform, one of weights.TRANSFORMS (rewards are not positive in practice)."""
    weight_temperature: float = 0.5
    """Temperature of the 'exp' and 'squash' transforms (on z-scores; smaller is sharper)."""
    top_fraction: float = 0.333
    """Fraction of D_train kept by the 'rank' transform."""
    weights_per_context: bool = True
    """Transform rewards within each context: contexts' rewards differ in scale."""
    covariate_baseline: bool = False
    """Weight by the reward minus the part a linear model of the episode's covariates explains
    (``RolloutResult.covariates``: what the path did not choose, e.g. the start state an open-loop
    path cannot react to): a control variate, so that weights rank paths, not lucky starts.
    Cross-fitted: D_step's slope corrects D_{step-1} and the other way round (an episode's own
    reward never fits its correction). An extension of the paper; measured on HalfCheetah
    (docs/dlpg.md), where the start state is about 2/3 of a fixed path's reward spread."""
    covariate_ridge: float = 0.1
    """Ridge penalty of that fit, per sample, on standardised covariates."""
    mirror: bool = False
    """Learn from every episode and from its left-right mirror image (the robot's mirror map,
    Trainer's ``mirror``), which earns the same reward on a symmetric robot: twice the data,
    and turns left and right learn from each other. An extension of the paper."""
    mirror_self_shift: float = 0.5
    """A context that is its own mirror image (going straight) takes the mirror image shifted by
    this fraction of the period: a trot is its own mirror image half a period later, so
    the copy and the original agree in phase, and what both share is the straight part. The
    plain mirror image of a trot is the trot half a period out of phase: learning from both
    averages the gait away (measured: docs/gaits.md). Its reward is the original's only
    approximately (the gait starts half a cycle later). 0: the plain mirror image."""
    reinforce_iters: int = 5
    """Gradient steps per update of the REINFORCE baseline (full batch); 20 drifted."""
    reinforce_likelihood: str = 'laplace'
    """REINFORCE's log p(tau | c): 'laplace' with b = laplace_b (DLPG's, the paper's identical
    configuration) or 'gaussian' with the band's current std (the sampling distribution)."""

    seed: int = 0
    """Seeds every random number of the run (here, and nowhere else)."""

    def __post_init__(self):
        self.hidden = tuple(int(h) for h in self.hidden)
        if self.algorithm not in ('dlpg', 'reinforce'):
            raise ValueError(f"algorithm must be 'dlpg' or 'reinforce', got {self.algorithm!r}")
        if self.reinforce_likelihood not in ('gaussian', 'laplace'):
            raise ValueError("reinforce_likelihood must be 'gaussian' or 'laplace'")
        if self.weight_transform not in TRANSFORMS:
            raise ValueError(f'weight_transform must be one of {TRANSFORMS}')
        if self.n_joints < 1 or self.n_contexts < 1 or self.rollouts_per_update < 1:
            raise ValueError('n_joints, n_contexts and rollouts_per_update must be at least 1')
        if self.period <= 0 or self.length_ratio <= 0:
            raise ValueError('period and length_ratio must be positive')
        if self.covariate_ridge < 0:
            raise ValueError('covariate_ridge must be non-negative')
        if not (0 < self.fall_shrink <= 1 and self.fall_regrow >= 1 and 0 < self.fall_floor <= 1):
            raise ValueError('fall_shrink and fall_floor must be in (0, 1], fall_regrow at least 1')
        if not (0 < self.met_weight <= 1 and self.met_window >= 1):
            raise ValueError('met_weight must be in (0, 1], met_window at least 1')

    @property
    def length(self) -> float:
        """The SE length scale in seconds."""
        return self.length_ratio * self.period

    def space(self) -> GRPSpace:
        return GRPSpace(self.n_joints, self.n_anchors, self.period, self.periodic, self.length)


def config_dir() -> Path:
    """This package's config/: beside the sources (a checkout, a symlink
    install) or in the install prefix's share/dlpg. Found without ROS's
    ament index, so that the algorithm needs nothing of ROS."""
    here = Path(__file__).resolve().parent
    # <prefix>/lib/pythonX.Y/site-packages/dlpg -> <prefix>/share/dlpg/config
    for d in (here.parent / 'config', here.parents[3] / 'share' / 'dlpg' / 'config'):
        if (d / 'dlpg.yaml').exists():
            return d
    raise FileNotFoundError(f'no config/dlpg.yaml beside {here} or in its install prefix')


def load_config(path: str | Path | None = None, section: str = 'dlpg', **overrides) -> DLPGConfig:
    """DLPGConfig from the ``section`` mapping of a YAML file (default config/dlpg.yaml), then overrides."""
    path = Path(path) if path is not None else config_dir() / 'dlpg.yaml'
    with open(path) as f:
        data = yaml.safe_load(f) or {}
    if section not in data:
        raise ValueError(f'{path}: no section {section!r} (sections: {", ".join(data) or "none"})')
    values = dict(data[section] or {})
    values.update(overrides)
    known = {f.name for f in dataclasses.fields(DLPGConfig)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ValueError(f'{path}: unknown DLPG settings {unknown}')
    return DLPGConfig(**values)


@dataclass
class RolloutResult:
    """What a rollout may return instead of a bare reward."""

    reward: float
    valid: bool = True
    """False: the episode failed (fault, robot out of view) and is not learned from."""
    info: dict = field(default_factory=dict)
    group: str = ''
    """Rewards are weighted against each other only within one (context, group):
    the graph puts the reward profile here, since two profiles' rewards do not compare."""
    covariates: np.ndarray | None = None
    """(K,) observed quantities the path did not choose (gym: the start state), for
    DLPGConfig.covariate_baseline."""
    fall: bool = False
    """The robot fell (DLPGConfig.fall_shrink)."""
    met: bool | None = None
    """The episode did what its context asks (the robot's criteria; a fall: False);
    None: not judged (DLPGConfig.met_weight)."""


@dataclass(frozen=True)
class Proposal:
    """One episode to run: the context, the normalised anchors tau, the path in joint units."""

    id: int
    context: int
    tau: np.ndarray      # (J, n_free) normalised anchors, as recorded in the data set
    path: GRPath         # joint units, evaluable at any rate
    source: str          # 'prior' (p0) or 'policy'


Rollout = Callable[[GRPath, int], Union[float, RolloutResult]]


class Trainer:
    """Algorithm 1 of the paper.

    ``lower``/``upper`` (J,) are joint limits and ``home`` (J,) the pose the
    prior p0 starts and ends at (default: mid-range). Anchors are learned in
    normalised units u, joint = home + half_range * u, and clipped to the limits.
    """

    def __init__(self, config: DLPGConfig, rollout: Rollout | None = None,
                 lower=None, upper=None, home=None, mirror: dict | None = None):
        self.cfg = cfg = config
        self.rollout = rollout
        self.space = cfg.space()
        J = cfg.n_joints
        lower = np.full(J, -1.0) if lower is None else np.asarray(lower, float)
        upper = np.full(J, 1.0) if upper is None else np.asarray(upper, float)
        if lower.shape != (J,) or upper.shape != (J,) or np.any(lower >= upper):
            raise ValueError(f'lower and upper must be {J} limits with lower < upper')
        self.lower, self.upper = lower, upper
        self.home = 0.5 * (lower + upper) if home is None else np.asarray(home, float)
        self.scale = 0.5 * (upper - lower)
        self.u_low = ((lower - self.home) / self.scale)[:, None]
        self.u_high = ((upper - self.home) / self.scale)[:, None]
        # {'joints': (J,) index, 'signs': (J,), 'contexts': (C,) index}: the mirror map.
        self.mirror = None if mirror is None else {k: [float(v) if k == 'signs' else int(v) for v in vals]
                                                   for k, vals in mirror.items()}
        if cfg.mirror:
            self._check_mirror()

        # Seeding, in one place.
        self.rng = np.random.default_rng(cfg.seed)
        self.gen = torch.Generator().manual_seed(cfg.seed)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(cfg.seed)
            if cfg.algorithm == 'dlpg':
                self.policy = LatentPolicy(self.space.dim, cfg.n_contexts, cfg.latent_dim,
                                           cfg.hidden, cfg.activation)
            else:
                self.policy = MeanPolicy(self.space.dim, cfg.n_contexts, cfg.hidden, cfg.activation)
        self.optimizer = torch.optim.Adam(self.policy.parameters(), lr=cfg.lr)

        self.step = 0             # updates done
        # The exploration schedule restarts with every curriculum stage (begin_stage).
        self.stage = {'index': 0, 'first_step': 0, 'noise_std': cfg.noise_std, 'prior_prob': cfg.prior_prob}
        self.band_scale = [1.0] * cfg.n_contexts   # each context's share of the band (fall_shrink)
        self.fell: set[int] = set()                 # contexts with a fall since the last update
        self.met: list[list[bool]] = [[] for _ in range(cfg.n_contexts)]   # each context's last policy episodes
        self.n_episodes = 0       # episodes recorded
        self._next_id = 0
        self.d_prev: list[dict] = []   # D_{step-1}
        self.d_step: list[dict] = []   # D_step
        self.history: list[dict] = []  # one entry per update
        self.episodes: list[dict] = []  # (episode, context, reward, source) of every recorded episode

    def _check_mirror(self) -> None:
        m, J = self.mirror, self.cfg.n_joints
        if m is None:
            raise ValueError('mirror: true needs the robot\'s mirror map (joints, signs, contexts)')
        idx, sign = np.array(m['joints']), np.array(m['signs'])
        if idx.shape != (J,) or sign.shape != (J,) or sorted(m['contexts']) != list(range(self.cfg.n_contexts)):
            raise ValueError(f'mirror map must cover {J} joints and {self.cfg.n_contexts} contexts')
        if not (np.allclose(self.home[idx] * sign, self.home) and np.allclose(self.scale[idx], self.scale)):
            raise ValueError('mirror map: the home pose and the limits must map onto themselves')

    def mirrored(self, d: dict) -> dict:
        """An episode's mirror image: joints swapped and signed, context mirrored, same reward
        (and shifted by mirror_self_shift of the period for a context that is its own mirror)."""
        m, c = self.mirror, d['context']
        tau = d['tau'].reshape(self.cfg.n_joints, -1)
        if m['contexts'][c] == c and self.cfg.mirror_self_shift and self.cfg.periodic:
            sp = self.space
            tau = sp.path(tau).positions(sp.times + self.cfg.mirror_self_shift * sp.duration).T
        tau = tau[m['joints']] * np.array(m['signs'])[:, None]
        return {**d, 'tau': tau.ravel(), 'context': m['contexts'][c]}

    @classmethod
    def from_joint_table(cls, config: DLPGConfig, table, rollout: Rollout | None = None,
                         mirror_contexts: list[int] | None = None) -> 'Trainer':
        """Limits, home pose and (with mirror_contexts) the mirror map from a joint table
        (snapbot_description.load_joint_table())."""
        if len(table.names) != config.n_joints:
            raise ValueError(f'config has {config.n_joints} joints, the joint table {len(table.names)}')
        mirror = None
        if mirror_contexts is not None and table.mirror_index is not None:
            mirror = {'joints': table.mirror_index.tolist(), 'signs': table.mirror_sign.tolist(),
                      'contexts': list(mirror_contexts)}
        return cls(config, rollout, lower=table.lower, upper=table.upper, home=table.home, mirror=mirror)

    # --- Algorithm 1, lines 4-8 ---
    def begin_stage(self, index: int, noise_std: float | None = None, prior_prob: float | None = None) -> None:
        """Restart the exploration schedule for a new curriculum stage.

        Without it a second stage starts with the band at its floor and p0
        all but gone, and cannot find what its new reward pays for (turns).
        None keeps the config's starting value."""
        c = self.cfg
        self.stage = {'index': int(index), 'first_step': self.step,
                      'noise_std': c.noise_std if noise_std is None else float(noise_std),
                      'prior_prob': c.prior_prob if prior_prob is None else float(prior_prob)}
        self.band_scale, self.fell = [1.0] * c.n_contexts, set()
        self.met = [[] for _ in range(c.n_contexts)]   # a new reward: judged afresh

    @property
    def stage_step(self) -> int:
        """Updates done in the current stage."""
        return self.step - self.stage['first_step']

    @property
    def prior_probability(self) -> float:
        return self.stage['prior_prob'] * math.exp(-self.stage_step / self.cfg.prior_decay)

    @property
    def noise_std(self) -> float:
        c = self.cfg
        return max(c.noise_min, self.stage['noise_std'] * c.noise_decay ** self.stage_step)

    @property
    def context_weights(self) -> np.ndarray:
        """p(c) (DLPGConfig.met_weight): uniform, or less for contexts whose recent
        policy episodes met their criteria."""
        c = self.cfg
        met = [sum(m) / len(m) if len(m) == c.met_window else 0.0 for m in self.met]
        w = np.array([max(c.met_weight, 1.0 - r) for r in met])
        return w / w.sum()

    def propose(self, context: int | None = None) -> Proposal:
        """Sample a context from p(c) (unless given) and a path from p0 or from the policy."""
        if context is not None:
            c = int(context)
        elif self.cfg.met_weight < 1:
            c = int(self.rng.choice(self.cfg.n_contexts, p=self.context_weights))
        else:
            c = int(self.rng.integers(self.cfg.n_contexts))
        if self.rng.random() < self.prior_probability:
            u, source = self.space.sample_prior(self.rng, self.cfg.prior_std)[0], 'prior'
        else:
            u, source = self.policy_anchors(c, band=self.noise_std * self.band_scale[c]), 'policy'
        u = np.clip(u, self.u_low, self.u_high)
        self._next_id += 1
        return Proposal(self._next_id, c, u, self.to_path(u), source)

    def policy_anchors(self, context: int, sample_z: bool = True, band: float = 0.0,
                       rng: np.random.Generator | None = None, gen: torch.Generator | None = None) -> np.ndarray:
        """Normalised anchors (J, n_free) from the policy, within the limits: decoded from
        z ~ p(z) (or z = 0), then the band of std ``band`` around them (0: none). What
        propose draws, with the trainer's own generators unless ``rng`` and ``gen`` are given."""
        c = one_hot([int(context)], self.cfg.n_contexts).float()
        with torch.no_grad():
            if sample_z or not isinstance(self.policy, LatentPolicy):
                mu = self.policy.sample_mean(c, self.gen if gen is None else gen)
            else:
                mu = self.policy.decode(c, torch.zeros(1, self.cfg.latent_dim))
        u = mu.numpy().astype(float).reshape(self.cfg.n_joints, self.space.n_free)
        if band > 0:
            u = self.space.sample_band(self.rng if rng is None else rng, u, band)
        return np.clip(u, self.u_low, self.u_high)

    def owed_contexts(self, in_flight=()) -> list[int]:
        """The contexts the current batch still owes, one entry an episode: its
        rollouts_per_update split among the contexts by p(c) (context_weights;
        what rounding leaves goes to the largest remainders, ties to the next
        contexts in turn, update by update), less the episodes in D_step and
        ``in_flight`` (contexts proposed, not recorded). With the batch filled
        by episodes in flight, any context."""
        B, C = self.cfg.rollouts_per_update, self.cfg.n_contexts
        quota = B * self.context_weights
        share = [int(q + 1e-9) for q in quota]
        order = sorted(range(C), key=lambda c: (-round(quota[c] - share[c], 9), (c - self.step) % C))
        for c in order[:B - sum(share)]:
            share[c] += 1
        for c in [d['context'] for d in self.d_step] + [int(c) for c in in_flight]:
            share[c] -= 1
        owed = [c for c in range(C) for _ in range(max(0, share[c]))]
        return owed or list(range(C))

    def to_path(self, tau: np.ndarray) -> GRPath:
        """The mean path, in joint units, through normalised anchors tau (J, n_free)."""
        return self.space.path(tau, self.home, self.scale)

    def deploy_path(self, context: int, z: np.ndarray | None = None) -> GRPath:
        """The policy's path for a context, no exploration noise (z = 0, the mode of p(z), by default)."""
        c = one_hot([int(context)], self.cfg.n_contexts).float()
        with torch.no_grad():
            if isinstance(self.policy, LatentPolicy):
                zz = torch.zeros(1, self.cfg.latent_dim) if z is None else torch.as_tensor(
                    np.asarray(z, np.float32).reshape(1, -1))
                mu = self.policy.decode(c, zz)
            else:
                mu = self.policy(c)
        u = np.clip(mu.numpy().astype(float).reshape(self.cfg.n_joints, -1), self.u_low, self.u_high)
        return self.to_path(u)

    # --- lines 9-15 ---
    def record(self, proposal: Proposal, result: float | RolloutResult) -> dict | None:
        """Add an episode to D_step; returns the update's statistics when one ran."""
        if not isinstance(result, RolloutResult):
            result = RolloutResult(float(result))
        if not result.valid:
            return None
        if not math.isfinite(result.reward):
            raise ValueError(f'reward of episode {proposal.id} is not finite: {result.reward}')
        cov = None if result.covariates is None else np.asarray(result.covariates, float).ravel()
        if self.cfg.covariate_baseline and (cov is None or not np.all(np.isfinite(cov))):
            raise ValueError(f'covariate_baseline: episode {proposal.id} has no finite covariates')
        if result.fall and proposal.source == 'policy' and self.cfg.fall_shrink < 1:
            for k in {proposal.context} | ({self.mirror['contexts'][proposal.context]} if self.cfg.mirror else set()):
                self.band_scale[k] = max(self.cfg.fall_floor, self.band_scale[k] * self.cfg.fall_shrink)
                self.fell.add(k)
        if result.met is not None and proposal.source == 'policy':
            m = self.met[proposal.context]
            m.append(bool(result.met))
            del m[:-self.cfg.met_window]
        self.n_episodes += 1
        self.d_step.append({'tau': np.asarray(proposal.tau, float).ravel(), 'context': proposal.context,
                            'reward': float(result.reward), 'source': proposal.source,
                            'group': str(result.group), 'covariates': cov})
        self.episodes.append({'episode': self.n_episodes, 'context': proposal.context,
                              'reward': float(result.reward), 'source': proposal.source})
        if len(self.d_step) >= self.cfg.rollouts_per_update:
            return self.update()
        return None

    def run(self, n_episodes: int, callback: Callable[[dict], None] | None = None) -> list[dict]:
        """Propose, roll out and record ``n_episodes`` episodes with the pluggable rollout."""
        if self.rollout is None:
            raise RuntimeError('Trainer.run needs a rollout function')
        for _ in range(n_episodes):
            p = self.propose()
            stats = self.record(p, self.rollout(p.path, p.context))
            if stats is not None and callback is not None:
                callback(stats)
        return self.history

    def training_weights(self, rewards: np.ndarray, contexts: np.ndarray, groups=None) -> np.ndarray:
        """Weights within each (context, group) when weights_per_context, else within each group.

        Groups (reward profiles) are never weighted against each other, so
        the first update of a new stage does not rank one profile's rewards
        against another's; each group's weights have mean 1."""
        c = self.cfg
        groups = np.full(len(rewards), '') if groups is None else np.asarray(groups, dtype=str)
        keys = [self.weight_key(k, g) for k, g in zip(contexts, groups)]
        w = np.empty_like(rewards)
        for key in set(keys):
            m = np.array([k == key for k in keys])
            w[m] = reward_weights(rewards[m], c.weight_transform, c.weight_temperature, c.top_fraction)
        return w

    def weight_key(self, context: int, group: str) -> tuple:
        """The set an episode's reward is weighted within: (its context when
        weights_per_context, else 0; its group)."""
        return (context if self.cfg.weights_per_context else 0, group)

    def baseline_rewards(self, d_prev: list[dict], d_step: list[dict]) -> tuple[list[dict], list[dict]]:
        """Both sets with each reward minus its covariates' linear effect, cross-fitted.

        Within each (context, group) key, a ridge slope of reward on standardised
        covariates is fitted in one set (centred on its own means, since the two
        sets come from different policies) and subtracted in the other. A key
        with fewer than 2 episodes in either set is left as it is."""
        c = self.cfg
        out = [[dict(d) for d in d_prev], [dict(d) for d in d_step]]
        keys = {self.weight_key(d['context'], d.get('group', '')) for d in d_prev + d_step}
        for key in keys:
            idx = [[i for i, d in enumerate(ds) if self.weight_key(d['context'], d.get('group', '')) == key]
                   for ds in (d_prev, d_step)]
            if min(len(i) for i in idx) < 2:
                continue
            X = [np.stack([ds[i]['covariates'] for i in ii]) for ds, ii in zip((d_prev, d_step), idx)]
            y = [np.array([ds[i]['reward'] for i in ii]) for ds, ii in zip((d_prev, d_step), idx)]
            scale = np.concatenate(X).std(0)
            scale[scale < 1e-12] = 1.0
            Xc = [(x - x.mean(0)) / scale for x in X]
            slopes = [np.linalg.solve(x.T @ x + c.covariate_ridge * len(x) * np.eye(x.shape[1]), x.T @ (v - v.mean()))
                      for x, v in zip(Xc, y)]
            for h in (0, 1):
                adj = y[h] - Xc[h] @ slopes[1 - h]
                for i, r in zip(idx[h], adj):
                    out[h][i]['reward'] = float(r)
        return out[0], out[1]

    def update(self) -> dict:
        """One update on D_train = D_{step-1} U D_step, then step += 1 and D_step = {}."""
        c = self.cfg
        self.band_scale = [s if k in self.fell else min(1.0, s * c.fall_regrow) for k, s in enumerate(self.band_scale)]
        self.fell = set()
        d_train = self.d_prev + self.d_step
        if c.covariate_baseline and c.algorithm == 'dlpg':
            d_train = sum(self.baseline_rewards(self.d_prev, self.d_step), [])
        if c.mirror:
            d_train = d_train + [self.mirrored(d) for d in d_train]
        tau = np.stack([d['tau'] for d in d_train])
        ctx = np.array([d['context'] for d in d_train])
        rew = np.array([d['reward'] for d in d_train])
        if c.algorithm == 'dlpg':
            w = self.training_weights(rew, ctx, [d.get('group', '') for d in d_train])
            stats = dlpg_update(self.policy, self.optimizer, tau, ctx, w, n_iters=c.n_iters,
                                batch_size=c.batch_size, kl_weight=c.kl_weight, b=c.laplace_b,
                                generator=self.gen)
        else:
            stats = reinforce_update(self.policy, self.optimizer, tau, ctx, rew, n_iters=c.reinforce_iters,
                                     b=c.laplace_b, likelihood=c.reinforce_likelihood,
                                     sigma=self.noise_std, generator=self.gen)
        batch = np.array([d['reward'] for d in self.d_step])
        stats.update(step=self.step + 1, episodes=self.n_episodes, reward_mean=float(batch.mean()),
                     reward_max=float(batch.max()), noise_std=self.noise_std,
                     prior_fraction=float(np.mean([d['source'] == 'prior' for d in self.d_step])))
        self.history.append(stats)
        self.step += 1
        self.d_prev, self.d_step = self.d_step, []
        return stats

    # --- checkpoints ---
    def state_dict(self) -> dict:
        def pack(ds):
            return {'tau': torch.as_tensor(np.stack([d['tau'] for d in ds])) if ds else torch.zeros(0),
                    'context': [d['context'] for d in ds], 'reward': [d['reward'] for d in ds],
                    'source': [d['source'] for d in ds], 'group': [d.get('group', '') for d in ds],
                    'covariates': [None if d.get('covariates') is None else [float(v) for v in d['covariates']]
                                   for d in ds]}
        return {'config': dataclasses.asdict(self.cfg),
                'limits': {'lower': self.lower.tolist(), 'upper': self.upper.tolist(), 'home': self.home.tolist()},
                'mirror': self.mirror,
                'policy': self.policy.state_dict(), 'optimizer': self.optimizer.state_dict(),
                'd_prev': pack(self.d_prev), 'd_step': pack(self.d_step),
                'step': self.step, 'stage': dict(self.stage), 'n_episodes': self.n_episodes,
                'band_scale': list(self.band_scale), 'fell': sorted(self.fell), 'met': [list(m) for m in self.met],
                'next_id': self._next_id,
                'numpy_rng': self.rng.bit_generator.state, 'torch_rng': self.gen.get_state(),
                'history': self.history, 'episodes': self.episodes}

    def save(self, path: str | Path) -> None:
        """Write a checkpoint atomically (a crash never leaves half a file)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + '.tmp')
        torch.save(self.state_dict(), tmp)
        os.replace(tmp, path)

    def export_policy(self, path: str | Path, note: str = '') -> None:
        """The policy alone, to ship or deploy: weights, config, limits and mirror map;
        no optimiser state, no episodes (``from_policy`` reads it)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        torch.save({'config': dataclasses.asdict(self.cfg), 'note': note, 'episodes': self.n_episodes,
                    'limits': {'lower': self.lower.tolist(), 'upper': self.upper.tolist(),
                               'home': self.home.tolist()},
                    'mirror': self.mirror, 'policy': self.policy.state_dict()}, path)

    @classmethod
    def from_policy(cls, path: str | Path) -> 'Trainer':
        """A trainer holding an exported policy: for deploy_path (it learns on from scratch data)."""
        return cls.from_exported(torch.load(path, weights_only=True))

    @classmethod
    def from_exported(cls, s: dict) -> 'Trainer':
        """A trainer from a loaded export_policy() file."""
        t = cls(DLPGConfig(**s['config']), None, **s['limits'], mirror=s.get('mirror'))
        t.policy.load_state_dict(s['policy'])
        t.n_episodes = int(s.get('episodes', 0))   # what it was trained on, for the record
        return t

    @classmethod
    def load(cls, path: str | Path, rollout: Rollout | None = None) -> 'Trainer':
        """A trainer that continues exactly where the checkpoint stopped."""
        # Our own files: numpy's RNG state is plain dicts and ints; weights_only
        # refuses nothing we store, and refuses arbitrary code in a foreign file.
        return cls.from_state(torch.load(path, weights_only=True), rollout)

    @classmethod
    def from_state(cls, s: dict, rollout: Rollout | None = None) -> 'Trainer':
        """A trainer from a loaded checkpoint (state_dict(), as load() reads it)."""
        cfg = DLPGConfig(**s['config'])
        t = cls(cfg, rollout, **s['limits'], mirror=s.get('mirror'))
        t.policy.load_state_dict(s['policy'])
        t.optimizer.load_state_dict(s['optimizer'])

        def unpack(p):
            cov = p.get('covariates', [None] * len(p['context']))
            return [{'tau': p['tau'][i].numpy().astype(float), 'context': int(p['context'][i]),
                     'reward': float(p['reward'][i]), 'source': p['source'][i],
                     'group': p.get('group', [''] * len(p['context']))[i],
                     'covariates': None if cov[i] is None else np.asarray(cov[i], float)}
                    for i in range(len(p['context']))]
        t.d_prev, t.d_step = unpack(s['d_prev']), unpack(s['d_step'])
        t.step, t.n_episodes, t._next_id = s['step'], s['n_episodes'], s['next_id']
        t.stage = dict(s.get('stage', t.stage))
        t.band_scale = [float(v) for v in s.get('band_scale', t.band_scale)]
        t.fell = {int(k) for k in s.get('fell', [])}
        t.met = [[bool(v) for v in m] for m in s.get('met', t.met)]
        t.rng.bit_generator.state = s['numpy_rng']
        t.gen.set_state(s['torch_rng'])
        t.history, t.episodes = list(s['history']), list(s['episodes'])
        return t
