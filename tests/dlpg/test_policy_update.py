"""The latent policy and the two updates: DLPG (eqs. 8-9) and REINFORCE (eq. 5)."""
import numpy as np
import pytest
import torch

from dlpg.policy import LatentPolicy, MeanPolicy, laplace_log_prob, one_hot
from dlpg.reinforce import advantages, reinforce_update
from dlpg.update import dlpg_update
from dlpg.weights import reward_weights

torch.set_num_threads(1)
D = 12


def two_clusters(seed=0, n=40):
    rng = np.random.default_rng(seed)
    a = 0.5 + 0.05 * rng.standard_normal((n, D))
    b = -0.5 + 0.05 * rng.standard_normal((n, D))
    return a, b


def elbo(policy, tau, n_z=32):
    """Monte Carlo ELBO per sample with kl weight 1, averaged over z draws."""
    g = torch.Generator().manual_seed(99)
    t = torch.as_tensor(tau, dtype=torch.float32)
    c = one_hot(np.zeros(len(tau), int), 1).float()
    with torch.no_grad():
        vals = [torch.sub(*policy.elbo_terms(t, c, 1.0, g)) for _ in range(n_z)]
    return torch.stack(vals).mean().item()


def test_laplace_log_prob_is_l1():
    tau, mu = torch.tensor([[0.5, -1.0]]), torch.tensor([[0.0, 0.0]])
    assert laplace_log_prob(tau, mu, 1.0).item() == pytest.approx(-1.5 - 2 * np.log(2.0))
    assert laplace_log_prob(tau, mu, 0.5).item() == pytest.approx(-3.0 - 2 * np.log(1.0))


def test_networks_follow_the_configuration():
    p = LatentPolicy(D, 3, latent_dim=5, hidden=(17, 9), activation='tanh')
    lin = [m for m in p.decoder if isinstance(m, torch.nn.Linear)]
    assert [m.out_features for m in lin] == [17, 9, D] and lin[0].in_features == 3 + 5
    assert isinstance(p.decoder[1], torch.nn.Tanh)
    assert p.encoder[0].in_features == D + 3 and p.encoder[-1].out_features == 10
    with pytest.raises(ValueError):
        LatentPolicy(D, 1, activation='sigmoidish')


@pytest.mark.parametrize('high', ['a', 'b'])
def test_dlpg_update_raises_likelihood_of_high_reward_samples(high):
    torch.manual_seed(0)
    policy = LatentPolicy(D, 1, latent_dim=4, hidden=(64, 64))
    opt = torch.optim.Adam(policy.parameters(), lr=1e-3)
    a, b = two_clusters()
    tau = np.concatenate([a, b])
    reward = np.r_[np.full(len(a), -1.0), np.full(len(b), -5.0)]
    if high == 'b':
        reward = -6.0 - reward
    good, bad = (a, b) if high == 'a' else (b, a)
    gap0 = elbo(policy, good) - elbo(policy, bad)
    w = reward_weights(reward, 'exp', 0.5)
    dlpg_update(policy, opt, tau, np.zeros(len(tau), int), w, n_iters=150, batch_size=32,
                kl_weight=0.05, generator=torch.Generator().manual_seed(1))
    gap1 = elbo(policy, good) - elbo(policy, bad)
    assert gap1 > gap0 + 2.0
    # the decoded policy mean moved toward the high-reward cluster
    z = torch.randn(200, 4, generator=torch.Generator().manual_seed(2))
    mu = policy.decode(one_hot(np.zeros(200, int), 1).float(), z).detach().numpy()
    assert np.abs(mu - good.mean(0)).mean() < np.abs(mu - bad.mean(0)).mean()


def test_latent_keeps_two_modes_apart():
    """Equal weights on two gaits: different z must decode to different gaits (no collapse)."""
    torch.manual_seed(0)
    policy = LatentPolicy(D, 1, latent_dim=4, hidden=(64, 64))
    opt = torch.optim.Adam(policy.parameters(), lr=2e-3)
    a, b = two_clusters(1)
    tau = np.concatenate([a, b])
    # KL weight 1: a smaller weight keeps the KL up, but lets the posteriors drift away from
    # p(z), and z ~ p(z) then decodes mostly to gaits between the two modes.
    stats = dlpg_update(policy, opt, tau, np.zeros(len(tau), int), np.ones(len(tau)), n_iters=1500,
                        batch_size=40, kl_weight=1.0, generator=torch.Generator().manual_seed(3))
    assert stats['kl'] > 0.3           # the posterior did not collapse to the prior
    z = torch.randn(400, 4, generator=torch.Generator().manual_seed(4))
    mu = policy.decode(one_hot(np.zeros(400, int), 1).float(), z).detach().numpy().mean(1)
    near_a, near_b = np.mean(np.abs(mu - 0.5) < 0.25), np.mean(np.abs(mu + 0.5) < 0.25)
    assert near_a > 0.25 and near_b > 0.25


def test_contexts_decode_to_their_own_targets():
    torch.manual_seed(0)
    policy = LatentPolicy(D, 3, latent_dim=4, hidden=(64, 64))
    opt = torch.optim.Adam(policy.parameters(), lr=2e-3)
    targets = np.array([-0.6, 0.0, 0.6])
    ctx = np.repeat(np.arange(3), 20)
    tau = targets[ctx][:, None] + 0.02 * np.random.default_rng(0).standard_normal((60, D))
    dlpg_update(policy, opt, tau, ctx, np.ones(60), n_iters=400, batch_size=30, kl_weight=1.0,
                generator=torch.Generator().manual_seed(5))
    z = torch.randn(300, 4, generator=torch.Generator().manual_seed(6))
    mu = policy.decode(one_hot(np.repeat([0, 1, 2], 100), 3).float(), z).detach().numpy()
    np.testing.assert_allclose(mu.mean(1).reshape(3, 100).mean(1), targets, atol=0.1)


@pytest.mark.parametrize('likelihood', ['gaussian', 'laplace'])
def test_reinforce_update_raises_likelihood_of_high_reward_samples(likelihood):
    torch.manual_seed(0)
    policy = MeanPolicy(D, 1, hidden=(32, 32))
    opt = torch.optim.Adam(policy.parameters(), lr=1e-3)
    a, b = two_clusters()
    tau = np.concatenate([a, b])
    reward = np.r_[np.full(len(a), 3.0), np.full(len(b), -2.0)]
    c = one_hot(np.zeros(1, int), 1).float()

    def gap():
        mu = policy(c).detach()
        return (laplace_log_prob(torch.as_tensor(a, dtype=torch.float32), mu).mean()
                - laplace_log_prob(torch.as_tensor(b, dtype=torch.float32), mu).mean()).item()
    g0 = gap()
    reinforce_update(policy, opt, tau, np.zeros(len(tau), int), reward, n_iters=20, likelihood=likelihood)
    assert gap() > g0 + 1.0
    np.testing.assert_allclose(advantages(np.full(4, 2.0)), 0.0)
