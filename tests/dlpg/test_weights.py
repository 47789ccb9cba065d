"""Reward-to-weight transforms: the properties weights.py promises."""
import numpy as np
import pytest

from dlpg.weights import TRANSFORMS, reward_weights

REWARDS = np.array([-310.0, -12.5, -40.0, -0.5, -95.0, -12.5, -200.0, -3.0, -60.0])


@pytest.mark.parametrize('transform', TRANSFORMS)
def test_non_negative_mean_one_and_monotone_for_negative_rewards(transform):
    w = reward_weights(REWARDS, transform)
    assert np.all(w >= 0) and w.mean() == pytest.approx(1.0)
    order = np.argsort(REWARDS)
    assert np.all(np.diff(w[order]) >= -1e-12)
    assert w[np.argmax(REWARDS)] > w[np.argmin(REWARDS)]
    assert w[1] == pytest.approx(w[5])          # equal rewards, equal weights


@pytest.mark.parametrize('transform', TRANSFORMS)
def test_invariant_to_shift_and_positive_scale(transform):
    w = reward_weights(REWARDS, transform)
    np.testing.assert_allclose(reward_weights(3.7 * REWARDS + 1000.0, transform), w, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize('transform', TRANSFORMS)
def test_equal_rewards_give_equal_weights(transform):
    np.testing.assert_allclose(reward_weights(np.full(5, -7.0), transform), np.ones(5))


def test_temperature_sharpens_exp_and_rank_keeps_the_top_fraction():
    r = np.arange(30.0)
    hot, cold = reward_weights(r, 'exp', 2.0), reward_weights(r, 'exp', 0.25)
    assert cold.max() > hot.max()
    w = reward_weights(r, 'rank', top_fraction=1 / 3)
    assert np.count_nonzero(w) == 10 and np.all(w[-10:] > 0) and np.all(w[:20] == 0)


def test_rejects_bad_input():
    with pytest.raises(ValueError):
        reward_weights([1.0, np.nan])
    with pytest.raises(ValueError):
        reward_weights([1.0, 2.0], 'softmax')
    with pytest.raises(ValueError):
        reward_weights([1.0, 2.0], 'exp', temperature=0.0)
