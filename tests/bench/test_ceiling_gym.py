"""scripts/bench.sh ceiling_gym: CMA-ES over DLPG's anchors scores the paths DLPG would play (no result asserted)."""
import gzip
import json

import numpy as np
import pytest
import torch

from snapbot_bench import bench_gym, ceiling_gym

torch.set_num_threads(1)


def test_open_loop_paths_are_the_trainers_paths_inside_its_bounds():
    ceiling = ceiling_gym
    ol = ceiling.OpenLoop('halfcheetah', 0, {})
    assert ol.shape == (6, 19) and ol.lower.shape == ol.upper.shape == (114,)
    t = np.linspace(0.0, 1.0, 7)
    x = np.random.default_rng(0).uniform(-0.5, 0.5, 114)
    np.testing.assert_allclose(ol.path(x).positions(t), ol.trainer.to_path(x.reshape(6, 19)).positions(t))
    # a point past the bounds plays the clipped anchors, as DLPG's proposals are clipped
    far = np.full(114, 50.0)
    top = np.broadcast_to(ol.trainer.u_high, (6, 19))
    np.testing.assert_allclose(ol.path(far).anchors, ol.trainer.to_path(top).anchors)
    # the held-out stream is not the search's: the same path scores differently on it
    assert ol.sample(x) != [ol.score(x, 1)['mean']]
    # common start states: the same resets give the same episodes, whatever ran between
    a = ol.sample(x, [5, 6])
    ol.sample(x)
    assert ol.sample(x, [5, 6]) == a and len(a) == 2 and a[0] != a[1] and ol.sample(x, [7, 6])[1] == a[1]


def test_search_spends_exactly_its_budget_and_its_report_reads_the_file(tmp_path):
    ceiling = ceiling_gym
    args = ['--episodes', '25', '--popsize', '10', '--eval-every', '10', '--eval-resets', '2',
            '--final-resets', '3', '--out', str(tmp_path)]
    res = ceiling.main(args)
    assert len(res['samples']) == 25                      # 10 + 10 + the 5 of a cut generation
    assert [c['episodes'] for c in res['curve']] == [10, 20, 25]
    assert len(res['final']['best']['anchors']) == len(res['final']['last']['anchors']) == 114
    assert set(res['final']['best']['terms']) >= {'forward', 'ctrl', 'steps'}
    saved = json.loads(gzip.decompress((tmp_path / 'halfcheetah_cmaes_seed0_ep25.json.gz').read_bytes()))
    assert saved['samples'] == res['samples'] and saved['popsize'] == 10
    assert ceiling.main(args)['samples'] == res['samples']    # seeded: the same search again
    text = ceiling.report(tmp_path)
    assert 'halfcheetah_cmaes_seed0_ep25' in text and (tmp_path / 'summary.md').read_text() == text
    assert (tmp_path / 'ceiling_halfcheetah.png').stat().st_size > 1000 and not (tmp_path / 'ceiling_ant.png').exists()


def test_common_resets_rank_a_generation_on_shared_start_states(tmp_path):
    ceiling = ceiling_gym
    res = ceiling.search('halfcheetah', 0, 40, 0.1, 6, 100, 2, 2, {}, common_resets=3)
    # generations of 6 candidates x 3 resets; the last cut to what is left of the budget
    assert len(res['samples']) == 42 and res['common_resets'] == 3


def test_a_variant_needs_a_tag(tmp_path):
    ceiling = ceiling_gym
    with pytest.raises(SystemExit):
        ceiling.main(['--set', 'period=0.5', '--episodes', '5', '--out', str(tmp_path)])
    with pytest.raises(ValueError, match='not a DLPG setting'):
        ceiling.main(['--set', 'periodd=0.5', '--tag', 'x', '--episodes', '5', '--out', str(tmp_path)])


def test_from_dlpg_plays_the_benchmarks_dlpg_run_then_starts_at_its_deployed_path():
    ceiling, bench = ceiling_gym, bench_gym
    sets = {'rollouts_per_update': 10, 'prior_std': 0.15}
    res = ceiling.search('halfcheetah', 3, 30, 0.05, 10, 100, 2, 2, sets, from_dlpg=20)
    dlpg = bench.run_trajectory_method('halfcheetah', 'dlpg', 3, 20, sets=sets)
    assert res['samples'][:20] == pytest.approx(dlpg['rewards'], abs=5e-4)   # samples are kept to 3 decimals
    assert res['curve'][0]['episodes'] == 20 and res['curve'][0]['dlpg']
    assert len(res['samples']) == 30 and res['from_dlpg'] == 20
