"""scripts/bench.sh bench_snapbot: a short SAC run on the real sim, its files, DLPG's import, the report."""
import json
import math

import pytest

from snapbot_bench import bench_snapbot


@pytest.fixture(scope='module')
def bench():
    return bench_snapbot


def fake_dlpg_run(path, episodes=200, first_pass=150):
    """A train_inproc run directory: episodes round the three contexts, an evaluation
    every 50, go_straight 5/5 from first_pass on; one invalid episode (not counted as valid)."""
    path.mkdir()
    lines, done = [], 0
    for i in range(episodes + 1):
        valid = i != 10
        done += valid
        lines.append({'context': ['turn_left', 'go_straight', 'turn_right'][i % 3], 'profile': 'curriculum_1',
                      'reward': float(i), 'valid': valid, 'outcome': 'valid' if valid else 'invalid',
                      'd_fwd': 0.002 * i, 'heading_change': 0.0, 'episodes_done': done})
    (path / 'episodes.jsonl').write_text(''.join(json.dumps(e) + '\n' for e in lines))
    evs = [{'episodes': n, 'updates': n // 50,
            'summary': {'go_straight': {'trials': 5, 'passed': 5 if n >= first_pass else 2}}}
           for n in range(50, episodes + 1, 50)]
    (path / 'evaluations.jsonl').write_text(''.join(json.dumps(e) + '\n' for e in evs))


def test_a_sac_run_and_a_dlpg_run_make_the_report(bench, tmp_path):
    res = bench.run_sac(0, 4, eval_every=2, settings={'learning_starts': 50, 'batch_size': 32}, trials=1,
                        progress=lambda line: None)
    assert [e['episode'] for e in res['episodes']] == [1, 2, 3, 4]
    assert [e['episode'] for e in res['evaluations']] == [2, 4]
    assert all(0 < e['sim_s'] <= 6.0 + 0.35 and e['outcome'] in ('valid', 'fall', 'invalid')
               for e in res['episodes'])
    out = tmp_path / 'out'
    stem = bench.write_run(out, res)
    assert stem.name == 'sac_curriculum_1_seed0_ep4'
    back = bench.load_sac(out)[('curriculum_1', 0)]
    assert [r['reward'] for r in back['episodes']] == pytest.approx([r['reward'] for r in res['episodes']], rel=1e-5)
    fake_dlpg_run(tmp_path / 'dlpg-run')
    bench.import_dlpg(tmp_path / 'dlpg-run', 'base-seed0', out)
    text = bench.report(out, reset_s=0.0)
    assert (out / 'summary.md').exists() and (out / 'curves.png').stat().st_size > 0
    row = next(line for line in text.splitlines() if line.startswith('| DLPG (base) | 0 |'))
    # 5/5 first at the evaluation of 150 valid episodes: log line 151 (one invalid before it),
    # 50 of them go_straight, 151 x 6.8 s of robot time.
    cells = [c.strip() for c in row.split('|')]
    assert cells[4:7] == ['151', '50', f'{151 * bench.DLPG_EPISODE_S / 60:.1f}']
    assert any(line.startswith('| SAC (curriculum_1) | 0 | 4 ') for line in text.splitlines())
    # A run cut before its cap is reported from its partial files, marked.
    bench.write_run(out, {**res, 'seed': 1, 'episodes': res['episodes'][:2]}, partial=True)
    assert bench.load_sac(out)[('curriculum_1', 1)]['partial']
    assert '| SAC (curriculum_1) | 1 (cut) | 2 ' in bench.report(out)
    # A reset cost adds to every episode.
    text = bench.report(out, reset_s=10.0)
    row = next(line for line in text.splitlines() if line.startswith('| DLPG (base) | 0 |'))
    assert row.split('|')[6].strip() == f'{151 * (bench.DLPG_EPISODE_S + 10) / 60:.1f}'
    assert not math.isnan(res['cpu_s'])
