"""The latent policy (section III-B, Fig. 2): encoder q(z | tau, c), decoder mu(c, z).

tau is a flat vector of normalised anchors (J * n_free); c is a one-hot of
the context. p(tau | z, c) is Laplace with scale b (eq. 10, b = 1), so its
log-likelihood is an L1 reconstruction error; p(z) = N(0, I).
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import nn

ACTIVATIONS = {'tanh': nn.Tanh, 'softplus': nn.Softplus, 'relu': nn.ReLU, 'elu': nn.ELU}


def mlp(n_in: int, hidden: Sequence[int], n_out: int, activation: str) -> nn.Sequential:
    """Fully connected: hidden layers with ``activation``, a linear output layer."""
    if activation not in ACTIVATIONS:
        raise ValueError(f'unknown activation {activation!r}; choose from {sorted(ACTIVATIONS)}')
    layers: list[nn.Module] = []
    for h in hidden:
        layers += [nn.Linear(n_in, int(h)), ACTIVATIONS[activation]()]
        n_in = int(h)
    layers.append(nn.Linear(n_in, n_out))
    return nn.Sequential(*layers)


def one_hot(context: torch.Tensor | Sequence[int], n_contexts: int) -> torch.Tensor:
    """(B,) context indices -> (B, n_contexts) float one-hots."""
    c = torch.as_tensor(context, dtype=torch.long)
    return nn.functional.one_hot(c, n_contexts).to(torch.get_default_dtype())


def laplace_log_prob(tau: torch.Tensor, mu: torch.Tensor, b: float = 1.0) -> torch.Tensor:
    """Eq. 10 summed over tau's dimensions: (B, D) -> (B,)."""
    return (-(tau - mu).abs() / b - math.log(2.0 * b)).sum(-1)


class LatentPolicy(nn.Module):
    """Encoder and decoder of DLPG; ``decode(c, z)`` is the policy mean mu_theta(c, z)."""

    def __init__(self, tau_dim: int, n_contexts: int, latent_dim: int = 32,
                 hidden: Sequence[int] = (128, 128), activation: str = 'softplus'):
        super().__init__()
        self.tau_dim, self.n_contexts, self.latent_dim = tau_dim, n_contexts, latent_dim
        self.encoder = mlp(tau_dim + n_contexts, hidden, 2 * latent_dim, activation)
        self.decoder = mlp(n_contexts + latent_dim, hidden, tau_dim, activation)

    def encode(self, tau: torch.Tensor, c: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(mean, log-variance) of q(z | tau, c); c is one-hot."""
        h = self.encoder(torch.cat([tau, c], -1))
        mu, logvar = h.chunk(2, -1)
        return mu, logvar.clamp(-12.0, 6.0)

    def decode(self, c: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        return self.decoder(torch.cat([c, z], -1))

    def elbo_terms(self, tau: torch.Tensor, c: torch.Tensor, b: float = 1.0,
                   generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Per sample: (E_q log p(tau | z, c) by one reparameterised z, KL(q || N(0, I)))."""
        mu_z, logvar = self.encode(tau, c)
        eps = torch.randn(mu_z.shape, generator=generator, dtype=mu_z.dtype)
        z = mu_z + torch.exp(0.5 * logvar) * eps
        log_lik = laplace_log_prob(tau, self.decode(c, z), b)
        kl = 0.5 * (mu_z ** 2 + logvar.exp() - 1.0 - logvar).sum(-1)
        return log_lik, kl

    @torch.no_grad()
    def sample_mean(self, c: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        """mu_theta(c, z) for z ~ p(z): the Monte Carlo policy p(tau | c) ~ p(tau | z, c)."""
        z = torch.randn((c.shape[0], self.latent_dim), generator=generator, dtype=c.dtype)
        return self.decode(c, z)


class MeanPolicy(nn.Module):
    """The REINFORCE baseline's policy: mu_theta(c), same MLP, no latent variable."""

    def __init__(self, tau_dim: int, n_contexts: int, hidden: Sequence[int] = (128, 128),
                 activation: str = 'softplus'):
        super().__init__()
        self.tau_dim, self.n_contexts = tau_dim, n_contexts
        self.net = mlp(n_contexts, hidden, tau_dim, activation)

    def forward(self, c: torch.Tensor) -> torch.Tensor:
        return self.net(c)

    @torch.no_grad()
    def sample_mean(self, c: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        return self.net(c)
