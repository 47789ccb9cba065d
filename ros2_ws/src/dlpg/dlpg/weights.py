"""Reward-to-weight transforms for the reward-weighted ELBO.

Eqs. 8-9 weight each sample's log-likelihood and KL by its reward R and
assume R > 0. Real rewards are not positive (HalfCheetah's control cost,
Snapbot's rotation and tracking penalties), and a raw reward also makes the
step size depend on the reward's unit. Every transform here therefore

- returns weights >= 0 whose mean over the training set is 1 (the loss is a
  weighted mean, so the learning rate keeps its meaning);
- is non-decreasing in the reward (a better sample never weighs less);
- is invariant to shifting and to positive scaling of the rewards (units and
  offsets, such as Ant's survive bonus, do not matter);
- gives equal weights when all rewards are equal.

Transforms:
- ``exp``: softmax of the z-score, w ~ exp(z / temperature). Smaller
  temperature is sharper; the default 0.5 keeps roughly the best quarter.
- ``rank``: the best ``top_fraction`` of samples get weights falling
  linearly with rank, the rest 0 (cross-entropy-method style).
- ``squash``: sigmoid(z / temperature); the authors' code standardises and
  squashes. Flat: worse samples keep about half a weight.
- ``shift``: R - min(R), the paper's literal R made non-negative.
"""
from __future__ import annotations

import numpy as np

TRANSFORMS = ('exp', 'rank', 'squash', 'shift')


def _normalise(w: np.ndarray) -> np.ndarray:
    s = w.sum()
    if not np.isfinite(s) or s <= 0:
        return np.ones_like(w)
    return w * (len(w) / s)


def reward_weights(rewards, transform: str = 'exp', temperature: float = 0.5,
                   top_fraction: float = 1.0 / 3.0) -> np.ndarray:
    """Weights (N,) for rewards (N,); see the module docstring for the transforms."""
    r = np.asarray(rewards, float).ravel()
    if r.size == 0:
        return r
    if not np.all(np.isfinite(r)):
        raise ValueError('rewards must be finite')
    if transform not in TRANSFORMS:
        raise ValueError(f'unknown weight transform {transform!r}; choose from {TRANSFORMS}')
    if temperature <= 0:
        raise ValueError('temperature must be positive')
    std = r.std()
    if std < 1e-12 * max(1.0, np.abs(r).max()):
        return np.ones_like(r)
    z = (r - r.mean()) / std
    if transform == 'exp':
        a = z / temperature
        w = np.exp(a - a.max())
    elif transform == 'squash':
        w = 1.0 / (1.0 + np.exp(-z / temperature))
    elif transform == 'shift':
        w = r - r.min()
    else:  # rank
        n_top = max(1, int(np.ceil(top_fraction * len(r))))
        # ties share the mean rank so equal rewards get equal weights
        order = np.argsort(-r, kind='stable')
        ranks = np.empty(len(r))
        ranks[order] = np.arange(len(r))
        for v in np.unique(r):
            m = r == v
            ranks[m] = ranks[m].mean()
        w = np.clip(1.0 - ranks / n_top, 0.0, None)
    return _normalise(w)
