"""Trajectory-based REINFORCE with the same GRP (eq. 5): the paper's baseline.

Everything but the update matches DLPG: the same anchors, the same GRP band
for exploration, the same Laplace likelihood (b = 1) on the anchors, the
same D_train. The policy is mu_theta(c) with no latent variable, and the
update ascends eq. 5, E[log p_theta(tau | c) A], with the advantage
A = (R - mean R) / std R over D_train (a mean baseline; eq. 5 with a raw,
positive R has the same expectation but a higher variance).
"""
from __future__ import annotations

import numpy as np
import torch

from dlpg_learner.policy import MeanPolicy, laplace_log_prob, one_hot


def advantages(rewards: np.ndarray) -> np.ndarray:
    """Standardised rewards: the mean is the baseline; all equal gives zeros."""
    r = np.asarray(rewards, float)
    std = r.std()
    return np.zeros_like(r) if std < 1e-12 else (r - r.mean()) / std


def reinforce_update(policy: MeanPolicy, optimizer: torch.optim.Optimizer, tau: np.ndarray,
                     context: np.ndarray, rewards: np.ndarray, *, n_iters: int, b: float = 1.0,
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
        loss = -(t_a[idx] * laplace_log_prob(t_tau[idx], policy(t_c[idx]), b)).mean()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    return {'loss': float(loss.detach())}
