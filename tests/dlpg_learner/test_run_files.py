"""Run files that check themselves: a damaged, truncated or empty checkpoint is
refused with its path and the reason (never resumed, never played), the
previous checkpoint rolls it back, damaged log lines are refused on resume and
skipped by readers, and a refused start can be told before anything starts."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from dlpg.trainer import load_config
from dlpg_learner.run import (
    PREVIOUS,
    RunLock,
    RunRefused,
    Stage,
    TrainingRun,
    check_run_dir,
    load_policy,
    read_episodes,
    recorded,
)
from dlpg_learner.settings import LearnerSettings
from snapbot_description import load_joint_table
from snapbot_episode.rewards import load_contexts

TABLE, CONTEXTS = load_joint_table(), load_contexts()
PLAYED = (LearnerSettings.from_values().rate, LearnerSettings.from_values().repeats)
STAGES = [Stage('curriculum_1', 20)]


def small_config():
    return load_config(hidden=(32, 32), latent_dim=4, rollouts_per_update=4, n_iters=5, batch_size=8)


def open_run(path, resume=False):
    return TrainingRun(path, small_config(), STAGES, CONTEXTS, TABLE, *PLAYED, resume=resume)


def trained(path, n=6):
    """A run of n valid episodes (an update among them), closed."""
    run = open_run(path)
    for _ in range(n):
        ep = run.next_episode()
        run.record(ep, float(np.ptp(ep.positions[:, 0])), True)
    run.close()
    return path


def damage(path, how):
    data = bytearray(path.read_bytes())
    if how == 'random bytes':
        mid = len(data) // 2
        data[mid:mid + 2000] = os.urandom(2000)
    elif how == 'truncated':
        data = data[:len(data) // 2]
    else:
        data = bytearray()
    path.write_bytes(bytes(data))


@pytest.mark.parametrize('how, reason', [('random bytes', 'CRC-32'), ('truncated', 'not a whole checkpoint'),
                                         ('empty', 'not a whole checkpoint')])
def test_a_damaged_checkpoint_is_refused_everywhere_with_its_path_and_how_to_roll_back(tmp_path, how, reason):
    run_dir = trained(tmp_path / 'run')
    checkpoint = run_dir / 'checkpoint.pt'
    damage(checkpoint, how)
    before = {p.name: p.read_bytes() for p in run_dir.iterdir() if p.is_file()}
    for read in (lambda: open_run(run_dir, resume=True), lambda: load_policy(run_dir),
                 lambda: recorded(run_dir), lambda: check_run_dir(run_dir, True)):
        with pytest.raises(RunRefused, match=reason) as refused:
            read()
        assert str(checkpoint) in str(refused.value) and f'cp {run_dir / PREVIOUS} {checkpoint}' in str(refused.value)
    # Refused, nothing changed (the damaged file is kept for whoever looks at it).
    assert {p.name: p.read_bytes() for p in run_dir.iterdir() if p.is_file() and p.name != 'lock'} == \
        {k: v for k, v in before.items() if k != 'lock'}


def test_the_documented_roll_back_resumes_one_episode_earlier_and_keeps_the_episode(tmp_path):
    run_dir = trained(tmp_path / 'run', n=6)
    damage(run_dir / 'checkpoint.pt', 'random bytes')
    shutil.copy(run_dir / PREVIOUS, run_dir / 'checkpoint.pt')   # the command the refusal gives
    run = open_run(run_dir, resume=True)
    assert run.episodes_done == 5 and run.dropped_lines >= 1
    assert len(read_episodes(run_dir)) == 5
    assert len(read_episodes(run_dir, 'episodes.jsonl.dropped')) == 1  # cut from the log, not lost
    run.close()


def test_the_previous_checkpoint_is_the_one_before(tmp_path):
    run_dir = trained(tmp_path / 'run', n=3)
    assert load_policy(run_dir).n_episodes == 3
    shutil.copy(run_dir / PREVIOUS, tmp_path / 'checkpoint.pt')
    assert load_policy(tmp_path).n_episodes == 2


def test_a_damaged_log_line_is_refused_on_resume_and_skipped_by_readers(tmp_path, capsys):
    run_dir = trained(tmp_path / 'run')
    log = run_dir / 'episodes.jsonl'
    lines = log.read_text().splitlines()
    lines[2] = 'x' * 40
    log.write_text('\n'.join(lines) + '\n')
    with pytest.raises(RunRefused, match=r'episodes.jsonl: line 3 is not a JSON record'):
        open_run(run_dir, resume=True)
    assert len(read_episodes(run_dir)) == len(lines) - 1
    assert 'skipped 1 line(s)' in capsys.readouterr().err


def test_a_garbage_last_line_is_cut_on_resume_and_kept_aside(tmp_path):
    run_dir = trained(tmp_path / 'run')
    with open(run_dir / 'episodes.jsonl', 'a') as f:
        f.write('{"not": "closed\n')
    run = open_run(run_dir, resume=True)
    assert run.dropped_lines == 1 and len(read_episodes(run_dir)) == 6
    assert (run_dir / 'episodes.jsonl.dropped').read_text() == '{"not": "closed\n'
    run.close()


def test_check_tells_a_refused_start_before_anything_starts(tmp_path):
    def check(*args):
        return subprocess.run([sys.executable, '-m', 'dlpg_learner.run', 'check', *map(str, args)],
                              capture_output=True, text=True, timeout=120)
    new = check(tmp_path / 'new')
    assert new.returncode == 0 and not (tmp_path / 'new').exists()  # checking creates nothing
    run_dir = trained(tmp_path / 'run')
    again = check(run_dir)
    assert again.returncode == 2 and 'already holds a run (6 valid episodes)' in again.stderr
    assert check(run_dir, '--resume').returncode == 0
    missing = check(tmp_path / 'nothing', '--resume')
    assert missing.returncode == 2 and 'nothing to resume' in missing.stderr
    lock = RunLock(run_dir)   # a live learner on it
    try:
        busy = check(run_dir, '--resume')
        assert busy.returncode == 2 and f'in use by another learner (pid {os.getpid()})' in busy.stderr
    finally:
        lock.release()
    assert check(run_dir, '--resume').returncode == 0   # and the check left the lock as it was


def test_a_run_counts_its_falls_across_a_resume(tmp_path):
    run = open_run(tmp_path / 'r')
    for k in range(5):
        ep = run.next_episode()
        run.record(ep, 1.0, True, {'outcome': 'fall' if k in (1, 3) else 'valid'})
    assert run.status()['falls'] == 2
    run.close()
    again = open_run(tmp_path / 'r', resume=True)
    try:
        ep = again.next_episode()
        again.record(ep, 1.0, True, {'outcome': 'fall'})
        assert again.status()['falls'] == 3
    finally:
        again.close()
