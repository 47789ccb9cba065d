"""plot_runs puts runs of any length on one axis: each run counts up to its own
last episode, not the shortest run's."""
import numpy as np

from snapbot_evaluation.plot_runs import on_one_axis


def test_runs_of_different_lengths_keep_their_own_ends():
    short = (np.array([1, 3, 5]), np.array([0.0, 1.0, 2.0]))
    long = (np.array([2, 4, 6, 8, 10]), np.array([0.0, 2.0, 4.0, 6.0, 8.0]))
    x, y = on_one_axis([short, long, (np.zeros(0), np.zeros(0))])
    assert x[0] == 1 and x[-1] == 10
    assert y[1, -1] == 8.0 and np.isnan(y[0, -1])          # past the short run's end: nothing of it
    assert y[0, list(x).index(4)] == 1.5                    # interpolated between its episodes
    assert np.isnan(y[2]).all()


def test_no_run_has_an_episode():
    x, y = on_one_axis([(np.zeros(0), np.zeros(0))])
    assert len(x) == 0 and y.shape == (1, 0)
