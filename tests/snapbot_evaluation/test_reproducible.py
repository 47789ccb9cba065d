"""The same seed gives the same run. In-process (scripts/run_node.sh snapbot_evaluation train_inproc: the
trainer, the episode runner on an in-process sim) the whole episode log and
the updates come out identical, bit for bit, across updates that learn from
the rewards. Through the node graph see tests/graph/test_reproducible_graph.py:
what holds there and what does not (docs/speed.md)."""
import json
import subprocess
import sys

import torch

SMALL = ['--set', 'hidden=[32, 32]', '--set', 'latent_dim=4', '--set', 'rollouts_per_update=3',
         '--set', 'n_iters=5', '--set', 'batch_size=8']


def train(run_dir, seed):
    subprocess.run([sys.executable, '-m', 'snapbot_evaluation.train_inproc', str(run_dir), '--seed', str(seed),
                    '--stages', 'curriculum_1:7', *SMALL], check=True, capture_output=True, timeout=300,
                   env={'OMP_NUM_THREADS': '1', 'MKL_NUM_THREADS': '1', **__import__('os').environ})
    episodes = [json.loads(line) for line in (run_dir / 'episodes.jsonl').read_text().splitlines()]
    updates = [json.loads(line) for line in (run_dir / 'updates.jsonl').read_text().splitlines()]
    for e in episodes:
        e.pop('time')  # the wall clock of the write, the one thing that may differ
    for u in updates:
        u.pop('wall_s', None)
        u.pop('time', None)
    ckpt = torch.load(run_dir / 'checkpoint.pt', weights_only=True)
    return episodes, updates, ckpt


def test_the_same_seed_gives_the_same_episode_log_in_process(tmp_path):
    a = train(tmp_path / 'a', 3)
    b = train(tmp_path / 'b', 3)
    c = train(tmp_path / 'c', 4)
    episodes, updates, ckpt = a
    assert len(episodes) == 7 and len(updates) == 2   # proposals after an update depend on rewards
    assert {e['source'] for e in episodes} <= {'prior', 'policy'}
    assert episodes == b[0]
    assert updates == b[1]
    for k in ('d_prev', 'd_step'):   # the trajectories sampled, with their rewards
        assert torch.equal(ckpt[k]['tau'], b[2][k]['tau'])
        assert ckpt[k]['reward'] == b[2][k]['reward']
    for name, w in ckpt['policy'].items():
        assert torch.equal(w, b[2]['policy'][name]), name
    assert [e['reward'] for e in c[0]] != [e['reward'] for e in episodes]   # the seed matters


def test_in_process_fine_tuning_on_a_variant_starts_from_the_policy_and_is_judged_there(tmp_path):
    """train_inproc --fine-tune FROM --variant NAME, as train_sim.sh: the run
    records where it started, learns without p0, and each update's
    evaluation is played on that variant."""
    from pathlib import Path
    shipped = Path(__file__).resolve().parents[2] / 'ros2_ws/src/dlpg_learner/policies/snapbot_gaits'
    run = tmp_path / 'ft'
    subprocess.run([sys.executable, '-m', 'snapbot_evaluation.train_inproc', str(run), '--fine-tune', str(shipped),
                    '--variant', 'servos_weak', '--stages', 'curriculum_2:4', '--set', 'rollouts_per_update=2',
                    '--set', 'n_iters=5', '--evaluate'], check=True, capture_output=True, timeout=300,
                   env={'OMP_NUM_THREADS': '1', **__import__('os').environ})
    episodes = [json.loads(line) for line in (run / 'episodes.jsonl').read_text().splitlines()]
    evaluations = [json.loads(line) for line in (run / 'evaluations.jsonl').read_text().splitlines()]
    assert len(episodes) == 4 and {e['source'] for e in episodes} == {'policy'}
    assert len(evaluations) == 2 and all(e['variant'] == 'servos_weak' for e in evaluations)
    origin = torch.load(run / 'checkpoint.pt', weights_only=False)['run']['start_from']
    assert origin['path'] == str(shipped.resolve())
