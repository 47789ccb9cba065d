"""Gaussian random paths: eqs. 1-3, leverage, the prior p0, periodic sets, derivatives."""
import numpy as np
import pytest

from dlpg.grp import (
    GRPSpace,
    anchor_times,
    grp_cov,
    grp_mean,
    grp_mean_dt,
    leverage_for_std,
    leveraged_kernel,
    se_kernel,
)


@pytest.mark.parametrize('period', [None, 1.0])
def test_mean_passes_through_anchors(period):
    rng = np.random.default_rng(0)
    s = anchor_times(11, 1.0, periodic=period is not None)
    x = rng.uniform(-1, 1, (3, len(s)))
    mu = grp_mean(s, s, x, length=1.2 * (s[1] - s[0]), period=period)
    np.testing.assert_allclose(mu, x, atol=1e-4)
    # and not trivially: between anchors the mean differs from the anchors' values
    mid = grp_mean(s[:-1] + 0.5 * (s[1] - s[0]), s, x, length=1.2 * (s[1] - s[0]), period=period)
    assert np.abs(mid - x[:, :-1]).max() > 0.05


def test_variance_small_at_leverage_one_and_grows_as_leverage_falls():
    s = np.linspace(0.0, 1.0, 6)
    t = np.linspace(0.0, 1.0, 101)
    at_anchor = np.isin(np.round(t, 8), np.round(s, 8))
    var = {lev: np.diag(grp_cov(t, s, lev, length=0.15)) for lev in (1.0, 0.9, 0.7, 0.4)}
    assert var[1.0][at_anchor].max() < 1e-6
    assert var[1.0][~at_anchor].max() > 1e-3          # the band opens between anchors
    for hi, lo in [(1.0, 0.9), (0.9, 0.7), (0.7, 0.4)]:
        assert np.all(var[lo][at_anchor] > var[hi][at_anchor] + 1e-3)
    # one low-leverage anchor widens the band only around itself
    lev = np.ones(6)
    lev[2] = 0.5
    v = np.diag(grp_cov(s, s, lev, length=0.15))
    assert v[2] > 0.3 and np.delete(v, 2).max() < 1e-3


def test_band_std_matches_requested_std():
    space = GRPSpace(2, 9, 1.0, True, 0.15)
    rng = np.random.default_rng(1)
    x = np.zeros((2, space.n_free))
    samples = np.stack([space.sample_band(rng, x, 0.3) for _ in range(4000)])
    assert samples.std(axis=(0, 1)) == pytest.approx(np.full(space.n_free, 0.3), rel=0.08)
    assert leverage_for_std(0.0) == 1.0 and leverage_for_std(5.0) == 0.0
    # smooth noise: neighbouring anchors strongly correlated
    flat = samples[:, 0, :]
    assert np.corrcoef(flat[:, 0], flat[:, 1])[0, 1] > 0.5


@pytest.mark.parametrize('periodic', [False, True])
def test_prior_samples_start_and_end_at_the_pinned_pose(periodic):
    space = GRPSpace(3, 10, 2.0, periodic, 0.3)
    rng = np.random.default_rng(2)
    u = space.sample_prior(rng, std=0.5, n=500)
    home = np.array([0.1, -0.4, 0.7])
    for tau in u[:20]:
        path = space.path(tau, offset=home, scale=1.0)
        q = path.positions([0.0, 2.0])
        np.testing.assert_allclose(q, np.stack([home, home]), atol=2e-3)
    assert np.abs(u[:, :, 0]).max() < 1e-3
    if not periodic:
        assert np.abs(u[:, :, -1]).max() < 1e-3
    mid = u[:, :, space.n_free // 2]
    assert mid.std() == pytest.approx(0.5, rel=0.1)   # and the prior does explore


@pytest.mark.parametrize('period', [None, 0.7])
def test_kernels_are_psd(period):
    rng = np.random.default_rng(3)
    a = rng.uniform(0, 2, 40)
    lev = rng.uniform(0, 1, 40)
    for K in (se_kernel(a, a, 0.2, 1.5, period), leveraged_kernel(a, a, lev, lev, 0.2, 1.5, period),
              grp_cov(a, a[:7], lev[:7], 0.2, 1.5, period)):
        np.testing.assert_allclose(K, K.T, atol=1e-12)
        assert np.linalg.eigvalsh(K).min() > -1e-8


def test_periodic_path_repeats_smoothly_and_first_anchor_equals_last():
    space = GRPSpace(2, 8, 0.5, True, 0.06)
    tau = np.random.default_rng(4).uniform(-1, 1, (2, space.n_free))
    path = space.path(tau)
    t = np.linspace(0, 0.5, 37)
    np.testing.assert_allclose(path.positions(t), path.positions(t + 1.0), atol=1e-9)
    np.testing.assert_allclose(path.velocities([0.0]), path.velocities([0.5]), atol=1e-6)
    times, full = path.full_anchors()
    assert times[-1] == 0.5 and np.array_equal(full[:, 0], full[:, -1]) and full.shape == (2, 8)
    ts, q = path.sample(rate=20.0, repeats=3)
    assert len(ts) == 31 and q.shape == (31, 2) and ts[-1] == pytest.approx(1.5)


@pytest.mark.parametrize('period', [None, 0.5])
def test_mean_derivative_is_analytic(period):
    s = anchor_times(10, 0.5, periodic=period is not None)
    x = np.random.default_rng(5).uniform(-1, 1, (2, len(s)))
    t = np.linspace(0.01, 0.49, 23)
    h = 1e-6
    fd = (grp_mean(t + h, s, x, 0.06, period) - grp_mean(t - h, s, x, 0.06, period)) / (2 * h)
    np.testing.assert_allclose(grp_mean_dt(t, s, x, 0.06, period), fd, rtol=1e-5, atol=1e-4)
