"""Trajectory-based REINFORCE with the same GRP (eq. 5): the paper's baseline.

Everything but the update matches DLPG: the same anchors, the same GRP band
for exploration, p0, the same D_train. The policy is mu_theta(c) with no
latent variable, and the update ascends eq. 5, E[log p_theta(tau | c) A],
with the advantage A = (R - mean R) / std R over D_train (a mean baseline;
eq. 5 with a raw, positive R has the same expectation but a higher variance).

log p_theta(tau | c) is DLPG's Laplace (b = 1) by default, as the paper keeps
every configuration identical. Its score A sign(tau - mu) / b does not match
the band the samples come from and keeps pushing the mean away from bad
samples: on HalfCheetah (seed 0, 500 episodes) every anchor of the mean ended
outside the joint limits with 20 steps an update, 83 % with 5, and a mean
outside the limits is clipped to the same path for every sample, so
learning stalls there. This is the baseline's weakness the paper reports,
not a bug to tune away; a Gaussian of the band's std (the sampling
distribution, correlations dropped) did no better on the tuning seeds.
"""
from __future__ import annotations

import numpy as np
import torch

from dlpg.policy import MeanPolicy, laplace_log_prob, one_hot


def advantages(rewards: np.ndarray) -> np.ndarray:
    """Standardised rewards: the mean is the baseline; all equal gives zeros."""
    r = np.asarray(rewards, float)
    std = r.std()
    return np.zeros_like(r) if std < 1e-12 else (r - r.mean()) / std


def log_likelihood(tau: torch.Tensor, mu: torch.Tensor, likelihood: str, sigma: float, b: float) -> torch.Tensor:
    """(B,) log p(tau | c) up to a constant: 'gaussian' with std sigma, or 'laplace' with scale b."""
    if likelihood == 'gaussian':
        return -((tau - mu) ** 2).sum(-1) / (2.0 * sigma ** 2)
    if likelihood == 'laplace':
        return laplace_log_prob(tau, mu, b)
    raise ValueError(f"likelihood must be 'gaussian' or 'laplace', got {likelihood!r}")


def reinforce_update(policy: MeanPolicy, optimizer: torch.optim.Optimizer, tau: np.ndarray,
                     context: np.ndarray, rewards: np.ndarray, *, n_iters: int, b: float = 1.0,
                     likelihood: str = 'laplace', sigma: float = 0.2,
                     batch_size: int | None = None,
                     generator: torch.Generator | None = None) -> dict:
    """``n_iters`` gradient steps of -mean(A log p(tau | c)) on D_train."""
    t_tau = torch.as_tensor(np.asarray(tau), dtype=torch.float32)
    t_c = one_hot(np.asarray(context), policy.n_contexts).float()
    t_a = torch.as_tensor(advantages(rewards), dtype=torch.float32)
    n = len(t_tau)
    loss = torch.zeros(())
    for _ in range(n_iters):
        idx = torch.randint(n, (min(batch_size or n, n),), generator=generator)
        loss = -(t_a[idx] * log_likelihood(t_tau[idx], policy(t_c[idx]), likelihood, sigma, b)).mean()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    return {'loss': float(loss.detach())}
