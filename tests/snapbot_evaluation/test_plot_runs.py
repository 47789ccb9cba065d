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


def test_a_second_set_of_runs_is_drawn_beside_the_first(tmp_path, monkeypatch, capsys):
    import json
    import sys

    from snapbot_evaluation import plot_runs
    for name, n in (('ft', 20), ('scratch', 60)):
        run = tmp_path / name
        run.mkdir()
        lines = [{'valid': True, 'context': c, 'profile': 'curriculum_2', 'episodes_done': 3 * k + i + 1,
                  'reward': float(k), 'outcome': 'valid'} for k in range(n) for i, c in enumerate(plot_runs.CONTEXTS)]
        (run / 'episodes.jsonl').write_text(''.join(json.dumps(e) + '\n' for e in lines))
        (run / 'evaluations.jsonl').write_text(json.dumps(
            {'episodes': 3 * n, 'summary': {c: {'pass': name == 'ft'} for c in plot_runs.CONTEXTS}}) + '\n')
    out = tmp_path / 'curves.png'
    monkeypatch.setattr(sys, 'argv', ['plot_runs', str(tmp_path / 'ft'), '--label', 'fine-tune',
                                      '--vs', str(tmp_path / 'scratch'), '--vs-label', 'scratch',
                                      '--xmax', '100', '--out', str(out)])
    plot_runs.main()
    printed = capsys.readouterr().out
    assert out.stat().st_size > 0
    assert f"{tmp_path / 'ft'}: criteria first held at episode {{'turn_left': 60" in printed
    assert f"{tmp_path / 'scratch'}: criteria first held at episode never" in printed


def test_all_criteria_held_means_at_one_evaluation_not_each_once(tmp_path):
    import json

    from snapbot_evaluation.plot_runs import first_pass
    evals = [(50, (True, False)), (100, (False, True)), (150, (True, True))]
    (tmp_path / 'evaluations.jsonl').write_text(''.join(json.dumps(
        {'episodes': n, 'summary': {'a': {'pass': a}, 'b': {'pass': b}}}) + '\n' for n, (a, b) in evals))
    assert first_pass(tmp_path) == {'a': 50, 'b': 100, 'all': 150}
