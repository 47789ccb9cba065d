"""The DLPG update (eqs. 8, 9): maximise the reward-weighted ELBO on D_train.

D_train = D_{step-1} U D_step. Each sample's Laplace log-likelihood (eq. 8,
the decoder theta) and its KL to p(z) (eq. 9, the encoder phi) are weighted
by w(R), a transform of its reward (``weights.py``). Both are optimised
together as one weighted ELBO: the encoder's gradient also flows through the
reparameterised z of the likelihood term, as in any VAE; eq. 9 alone would
only shrink the KL and collapse the posterior. The KL carries a weight
(``kl_weight``): at 1 the KL fell to ~0 and the latent went unused
(``../shared/notes/dlpg-on-mujoco.md``).
"""
from __future__ import annotations

import numpy as np
import torch

from dlpg.policy import LatentPolicy, one_hot


def weighted_elbo_loss(policy: LatentPolicy, tau: torch.Tensor, c: torch.Tensor, w: torch.Tensor,
                       kl_weight: float, b: float = 1.0,
                       generator: torch.Generator | None = None) -> tuple[torch.Tensor, dict]:
    """-mean_i w_i (log p(tau_i | z_i, c_i) - kl_weight KL_i), and its parts for logging (Laplace NLL per anchor, KL)."""
    log_lik, kl = policy.elbo_terms(tau, c, b, generator)
    loss = -(w * (log_lik - kl_weight * kl)).mean()
    return loss, {'nll_per_dim': float(-log_lik.detach().mean()) / policy.tau_dim, 'kl': float(kl.detach().mean())}


def dlpg_update(policy: LatentPolicy, optimizer: torch.optim.Optimizer, tau: np.ndarray,
                context: np.ndarray, weights: np.ndarray, *, n_iters: int, batch_size: int,
                kl_weight: float, b: float = 1.0,
                generator: torch.Generator | None = None) -> dict:
    """``n_iters`` minibatch steps on D_train; the networks carry over between updates.

    tau (N, D) normalised anchors, context (N,) indices, weights (N,) from
    ``reward_weights``. Returns the last minibatch's loss, Laplace NLL per anchor and mean KL.
    """
    t_tau = torch.as_tensor(np.asarray(tau), dtype=torch.float32)
    t_c = one_hot(np.asarray(context), policy.n_contexts).float()
    t_w = torch.as_tensor(np.asarray(weights), dtype=torch.float32)
    n = len(t_tau)
    stats: dict = {}
    for _ in range(n_iters):
        idx = torch.randint(n, (min(batch_size, n),), generator=generator)
        loss, stats = weighted_elbo_loss(policy, t_tau[idx], t_c[idx], t_w[idx], kl_weight, b, generator)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        stats['loss'] = float(loss.detach())
    return stats
