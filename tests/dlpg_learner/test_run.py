"""A training run on disk: curriculum stages, failed episodes kept but not
learned from, trajectories the executors accept, resume from disk only when
asked and only with the run's own settings, the run directory's lock, and a
log that agrees with the checkpoint after a crash between the two writes."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
import torch

from dlpg.trainer import load_config
from dlpg_learner import run as run_module
from dlpg_learner.settings import LearnerSettings
from dlpg_learner.run import (
    Episode,
    RunRefused,
    Stage,
    TrainingRun,
    fresh_run_dir,
    read_episodes,
    reconcile_log,
    recorded,
)
from snapbot_description import load_joint_table, make_plan
from snapbot_episode.rewards import load_contexts

TABLE = load_joint_table()
CONTEXTS = load_contexts()
#: What the learner plays by default (learner_node.yaml): rate Hz, repeats.
PLAYED = (LearnerSettings.from_values().rate, LearnerSettings.from_values().repeats)


def small_config(**kw):
    return load_config(**{'hidden': (32, 32), 'latent_dim': 4, 'rollouts_per_update': 4,
                          'n_iters': 5, 'batch_size': 8, **kw})


def fake_reward(ep):
    """Reward a hip swing in the first joint (a stand-in, no robot needed)."""
    return float(np.ptp(ep.positions[:, 0]))


def test_contexts_in_one_hot_order_of_the_paper():
    assert CONTEXTS == ['turn_left', 'go_straight', 'turn_right']


def test_episodes_are_trajectories_the_executors_accept(tmp_path):
    run = TrainingRun(tmp_path, small_config(), [Stage('curriculum_1', 10)], CONTEXTS, TABLE, *PLAYED)
    for _ in range(10):
        ep = run.next_episode()
        assert ep.context in CONTEXTS and ep.profile == 'curriculum_1'
        assert ep.times[0] == 0.0 and ep.times[-1] == pytest.approx(2.0) and len(ep.times) == 41
        np.testing.assert_allclose(ep.positions[0], ep.positions[-1], atol=1e-9)
        make_plan(TABLE.names, ep.times, ep.positions, 3, TABLE)
        run.record(ep, fake_reward(ep), True)


def test_stages_advance_on_valid_episodes_only_and_failures_are_logged(tmp_path):
    run = TrainingRun(tmp_path, small_config(), [Stage('curriculum_1', 3), Stage('curriculum_2', 2)],
                      CONTEXTS, TABLE, *PLAYED)
    profiles = []
    for i in range(6):
        ep = run.next_episode()
        profiles.append(ep.profile)
        run.record(ep, fake_reward(ep), valid=(i != 1), info={'message': 'markers lost' if i == 1 else ''})
    assert profiles == ['curriculum_1'] * 4 + ['curriculum_2'] * 2
    assert run.done()
    with pytest.raises(RuntimeError, match='complete'):
        run.next_episode()
    log = read_episodes(tmp_path)
    assert len(log) == 6
    assert [e['valid'] for e in log].count(False) == 1
    assert log[1]['message'] == 'markers lost'
    assert run.status()['done'] and run.episodes_done == 5


def test_a_run_resumes_from_disk_where_it_stopped(tmp_path):
    stages = [Stage('curriculum_1', 12)]
    straight = TrainingRun(tmp_path / 'a', small_config(), stages, CONTEXTS, TABLE, *PLAYED)
    for _ in range(6):
        ep = straight.next_episode()
        straight.record(ep, fake_reward(ep), True)

    first = TrainingRun(tmp_path / 'b', small_config(), stages, CONTEXTS, TABLE, *PLAYED)
    for _ in range(3):
        ep = first.next_episode()
        first.record(ep, fake_reward(ep), True)
    first.close()   # the learner was stopped here
    resumed = TrainingRun(tmp_path / 'b', small_config(), stages, CONTEXTS, TABLE, *PLAYED, resume=True)
    assert resumed.resumed and resumed.episodes_done == 3
    for _ in range(3):
        ep = resumed.next_episode()
        resumed.record(ep, fake_reward(ep), True)

    assert resumed.trainer.step == straight.trainer.step == 1
    a, b = straight.trainer.policy.state_dict(), resumed.trainer.policy.state_dict()
    for k in a:
        torch.testing.assert_close(a[k], b[k])
    ra = [e['reward'] for e in read_episodes(tmp_path / 'a')]
    rb = [e['reward'] for e in read_episodes(tmp_path / 'b')]
    assert ra == rb


def test_deploy_trajectory_refuses_an_unknown_context(tmp_path):
    run = TrainingRun(tmp_path, small_config(), [Stage('curriculum_1', 1)], CONTEXTS, TABLE, *PLAYED)
    t, q = run.deploy_trajectory('turn_left')
    make_plan(TABLE.names, t, q, 3, TABLE)
    with pytest.raises(ValueError, match='moonwalk'):
        run.deploy_trajectory('moonwalk')


def test_a_config_that_does_not_fit_the_robot_is_refused(tmp_path):
    with pytest.raises(ValueError, match='joints'):
        TrainingRun(tmp_path, small_config(n_joints=6), [Stage('scratch', 1)], CONTEXTS, TABLE, *PLAYED)


def test_episodes_in_flight_count_towards_the_budget(tmp_path):
    run = TrainingRun(tmp_path, small_config(), [Stage('curriculum_1', 2)], CONTEXTS, TABLE, *PLAYED)
    a, b = run.next_episode(), run.next_episode()     # two workers busy
    assert not run.can_propose() and not run.done()
    run.record(a, fake_reward(a), valid=False)          # one fails: room for a retry
    assert run.can_propose()
    c = run.next_episode()
    run.record(b, fake_reward(b), True)
    run.record(c, fake_reward(c), True)
    assert run.done() and run.episodes_done == 2


def test_contexts_from_where_the_robot_stands_keep_their_share_of_every_batch(tmp_path):
    """Given whether the robot could start each context where it stands, the
    run prefers a ready context but never lets one take another's share."""
    run = TrainingRun(tmp_path, small_config(rollouts_per_update=6), [Stage('curriculum_1', 40)],
                      CONTEXTS, TABLE, *PLAYED)
    for _ in range(4):
        batch = []
        for _ in range(6):
            ep = run.next_episode(lambda context: context != 'go_straight')   # no room ahead
            batch.append(ep.context)
            run.record(ep, fake_reward(ep), True)
        assert sorted(batch) == sorted(CONTEXTS * 2)             # 2 + 2 + 2, whatever was ready
        assert set(batch[:4]) == {'turn_left', 'turn_right'}     # the ready ones first
    batch = [run.next_episode(lambda context: True) for _ in range(6)]   # room for all: owed most first
    assert sorted(e.context for e in batch[:3]) == sorted(CONTEXTS)
    for ep in batch:
        run.record(ep, fake_reward(ep), True)
    left = lambda context: context == 'turn_left'
    flying = [run.next_episode(left).context for _ in range(3)]  # three workers, none recorded yet
    assert flying[:2] == ['turn_left', 'turn_left'] and flying[2] != 'turn_left'


def test_stage_exploration_settings_repeat_their_last_value_and_refuse_extra_entries():
    from dlpg_learner.run import Stage, stages_from_params
    p = {'stage_profiles': ['curriculum_1', 'curriculum_2'], 'stage_episodes': [10, 20],
         'stage_noise_std': [0.3], 'stage_prior_prob': [0.5, 0.1]}
    assert stages_from_params(p) == [Stage('curriculum_1', 10, 0.3, 0.5), Stage('curriculum_2', 20, 0.3, 0.1)]
    assert stages_from_params({**p, 'stage_noise_std': []})[1].noise_std is None
    with pytest.raises(ValueError, match='more entries'):
        stages_from_params({**p, 'stage_profiles': ['scratch'], 'stage_episodes': [5]})
    with pytest.raises(ValueError, match=r'\[0, 1\]'):
        stages_from_params({**p, 'stage_noise_std': [1.5]})
    with pytest.raises(ValueError, match=r"\['curriculum_2'\] are not reward profiles"):
        stages_from_params(p, known_profiles={'curriculum_1': None})


def record_some(run, n):
    for _ in range(n):
        ep = run.next_episode()
        run.record(ep, fake_reward(ep), True)


def test_a_new_run_never_resumes_an_old_one_by_accident(tmp_path):
    stages = [Stage('curriculum_1', 8)]
    first = TrainingRun(tmp_path, small_config(), stages, CONTEXTS, TABLE, *PLAYED)
    record_some(first, 2)
    first.close()
    before = (tmp_path / 'checkpoint.pt').read_bytes(), (tmp_path / 'episodes.jsonl').read_bytes()
    with pytest.raises(RunRefused, match=r'already holds a run \(2 valid episodes\).*resume:=true'):
        TrainingRun(tmp_path, small_config(), stages, CONTEXTS, TABLE, *PLAYED)
    with pytest.raises(RunRefused, match=r'seed 1 \(the run has 0\)'):
        TrainingRun(tmp_path, small_config(seed=1), stages, CONTEXTS, TABLE, *PLAYED, resume=True)
    with pytest.raises(RunRefused, match=r"stages \[\('curriculum_1', 9, None, None\)\] "
                                         r"\(the run has \[\('curriculum_1', 8, None, None\)\]"):
        TrainingRun(tmp_path, small_config(), [Stage('curriculum_1', 9)], CONTEXTS, TABLE, *PLAYED, resume=True)
    with pytest.raises(RunRefused, match=r'repeats 2 \(the run has 3\)'):
        TrainingRun(tmp_path, small_config(), stages, CONTEXTS, TABLE, PLAYED[0], 2, resume=True)
    with pytest.raises(RunRefused, match=r'rate 10.0 \(the run has 20.0\)'):
        TrainingRun(tmp_path, small_config(), stages, CONTEXTS, TABLE, 10.0, PLAYED[1], resume=True)
    # Refusals change nothing, and leave the directory unlocked.
    assert ((tmp_path / 'checkpoint.pt').read_bytes(), (tmp_path / 'episodes.jsonl').read_bytes()) == before
    again = TrainingRun(tmp_path, small_config(), stages, CONTEXTS, TABLE, *PLAYED, resume=True)
    assert again.resumed and again.episodes_done == 2


def test_resume_needs_a_checkpoint_and_a_foreign_directory_is_refused(tmp_path):
    with pytest.raises(RunRefused, match='nothing to resume'):
        TrainingRun(tmp_path / 'typo', small_config(), [Stage('scratch', 1)], CONTEXTS, TABLE, *PLAYED, resume=True)
    (tmp_path / 'other').mkdir()
    (tmp_path / 'other' / 'episodes.jsonl').write_text('{}\n')
    with pytest.raises(RunRefused, match='no checkpoint'):
        TrainingRun(tmp_path / 'other', small_config(), [Stage('scratch', 1)], CONTEXTS, TABLE, *PLAYED)
    assert (tmp_path / 'other' / 'episodes.jsonl').read_text() == '{}\n'


def test_fresh_run_dirs_are_named_by_time_and_seed():
    t = time.mktime((2026, 12, 15, 1, 2, 3, 0, 0, -1))
    assert str(fresh_run_dir(3, 'runs', t)) == 'runs/sim-20261215-010203-seed3'


def test_deploy_opens_a_run_read_only_and_unlocked(tmp_path):
    train = TrainingRun(tmp_path, small_config(), [Stage('scratch', 4)], CONTEXTS, TABLE, *PLAYED)
    record_some(train, 1)
    deploy = TrainingRun(tmp_path, small_config(seed=5), [Stage('scratch', 1)], CONTEXTS, TABLE, *PLAYED, read_only=True)
    assert deploy.episodes_done == 1
    with pytest.raises(RuntimeError, match='not open for training'):
        deploy.record(train.next_episode(), 1.0, True)
    with pytest.raises(RunRefused, match='no checkpoint'):
        TrainingRun(tmp_path / 'none', small_config(), [Stage('scratch', 1)], CONTEXTS, TABLE, *PLAYED, read_only=True)


HOLD_LOCK = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from dlpg_learner.run import RunLock
    lock = RunLock(Path(sys.argv[1]))
    print('locked', flush=True)
    time.sleep(300)
""")


def test_a_run_directory_is_locked_by_a_live_learner_and_taken_over_from_a_dead_one(tmp_path):
    stages = [Stage('scratch', 4)]
    first = TrainingRun(tmp_path, small_config(), stages, CONTEXTS, TABLE, *PLAYED)
    with pytest.raises(RunRefused, match=f'in use by another learner \\(pid {os.getpid()}\\)'):
        TrainingRun(tmp_path, small_config(), stages, CONTEXTS, TABLE, *PLAYED, resume=True)
    first.close()

    holder = subprocess.Popen([sys.executable, '-c', HOLD_LOCK, str(tmp_path)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == 'locked'
        with pytest.raises(RunRefused, match=f'pid {holder.pid}\\)'):
            TrainingRun(tmp_path, small_config(), stages, CONTEXTS, TABLE, *PLAYED, resume=True)
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait(10)
    taken = TrainingRun(tmp_path, small_config(), stages, CONTEXTS, TABLE, *PLAYED, resume=True)
    assert taken.lock.stale_pid == str(holder.pid)
    assert (tmp_path / 'lock').read_text().strip() == str(os.getpid())


CRASH_BETWEEN_WRITES = textwrap.dedent("""
    import os, sys
    import numpy as np
    from dlpg_learner import run as run_module
    from snapbot_episode.rewards import load_contexts
    from dlpg_learner.run import Stage, TrainingRun
    from dlpg.trainer import load_config
    from snapbot_description import load_joint_table
    cfg = load_config(hidden=(32, 32), latent_dim=4, rollouts_per_update=4, n_iters=5, batch_size=8)
    run = TrainingRun(sys.argv[1], cfg, [Stage('curriculum_1', 12)], load_contexts(), load_joint_table(), 20.0, 3)
    saves, crash_at = [0], int(sys.argv[2])   # checkpoints after the run's creation
    real = run_module.save_atomic
    def save(state, path, previous=None):
        saves[0] += 1
        if saves[0] > crash_at:      # the log line of this episode is on disk, its checkpoint not
            os._exit(9)
        real(state, path, previous)
    run_module.save_atomic = save
    while True:
        ep = run.next_episode()
        run.record(ep, float(np.ptp(ep.positions[:, 0])), True)
""")


def test_log_and_checkpoint_agree_after_a_crash_between_the_two_writes(tmp_path):
    stages = [Stage('curriculum_1', 12)]
    straight = TrainingRun(tmp_path / 'straight', small_config(), stages, CONTEXTS, TABLE, *PLAYED)
    record_some(straight, 8)

    # Three episodes checkpointed; the fourth (which also ran the first update) is killed
    # after its episode and update lines are on disk, before its checkpoint.
    crashed = subprocess.run([sys.executable, '-c', CRASH_BETWEEN_WRITES, str(tmp_path / 'b'), '3'],
                             capture_output=True, text=True, timeout=120)
    assert crashed.returncode == 9, crashed.stderr
    assert len(read_episodes(tmp_path / 'b')) == 4       # one line more than the checkpoint covers
    assert len((tmp_path / 'b' / 'updates.jsonl').read_text().splitlines()) == 1
    resumed = TrainingRun(tmp_path / 'b', small_config(), stages, CONTEXTS, TABLE, *PLAYED, resume=True)
    assert resumed.dropped_lines == 2 and resumed.episodes_done == 3 and resumed.trainer.step == 0
    assert len(read_episodes(tmp_path / 'b')) == 3
    # Cut, not lost: the lines no checkpoint covered are kept beside the log.
    assert len(read_episodes(tmp_path / 'b', 'episodes.jsonl.dropped')) == 1
    assert len(read_episodes(tmp_path / 'b', 'updates.jsonl.dropped')) == 1
    assert (tmp_path / 'b' / 'updates.jsonl').read_text() == ''
    record_some(resumed, 5)
    # The same run as one never interrupted: the dropped episode ran again from the same state.
    assert [e['reward'] for e in read_episodes(tmp_path / 'b')] == [e['reward'] for e in read_episodes(tmp_path / 'straight')]
    assert [e['episodes_done'] for e in read_episodes(tmp_path / 'b')] == list(range(1, 9))
    assert len((tmp_path / 'b' / 'updates.jsonl').read_text().splitlines()) == 2


def test_a_checkpoint_written_while_the_next_episode_plays_is_the_one_recorded(tmp_path):
    """The learner's order: propose the next episode, send it, then write the last
    one's checkpoint (record(defer_checkpoint=True), flush()). The checkpoint is
    the state at the record, not after the proposal that came before the write;
    a learner killed before the write loses that episode's line only, and the
    resumed run is the run never stopped."""
    stages = [Stage('curriculum_1', 10)]
    straight = TrainingRun(tmp_path / 'straight', small_config(), stages, CONTEXTS, TABLE, *PLAYED)
    record_some(straight, 10)

    def learner_order(run, n, ep=None):
        ep = ep or run.next_episode()
        for _ in range(n):
            run.flush()   # while `ep` plays
            run.record(ep, fake_reward(ep), True, defer_checkpoint=True)
            ep = run.next_episode() if not run.done() else None
        return ep

    deferred = TrainingRun(tmp_path / 'b', small_config(), stages, CONTEXTS, TABLE, *PLAYED)
    ep = learner_order(deferred, 5)   # 5 recorded (one update), the 6th proposed, the 5th's checkpoint not written
    on_disk = torch.load(tmp_path / 'b' / 'checkpoint.pt', weights_only=True)
    assert on_disk['n_episodes'] == 4 and on_disk['run']['episodes.jsonl'] == 4
    deferred.flush()
    on_disk = torch.load(tmp_path / 'b' / 'checkpoint.pt', weights_only=True)
    proposed = deferred.trainer.state_dict()
    assert on_disk['n_episodes'] == 5 and on_disk['run']['episodes.jsonl'] == 5
    assert on_disk['next_id'] == proposed['next_id'] - 1                 # before the 6th proposal
    assert on_disk['numpy_rng'] != proposed['numpy_rng']
    assert on_disk['step'] == 1 and len(on_disk['history']) == 1

    learner_order(deferred, 2, ep)   # 7 recorded; the 7th's checkpoint is never written:
    deferred.lock.release()      # the learner dies here
    resumed = TrainingRun(tmp_path / 'b', small_config(), stages, CONTEXTS, TABLE, *PLAYED, resume=True)
    assert resumed.dropped_lines == 1 and resumed.episodes_done == 6
    assert learner_order(resumed, 4) is None
    resumed.close()
    assert [e['reward'] for e in read_episodes(tmp_path / 'b')] == [e['reward'] for e in read_episodes(tmp_path / 'straight')]
    a, b = straight.trainer.policy.state_dict(), resumed.trainer.policy.state_dict()
    for k in a:
        torch.testing.assert_close(a[k], b[k])


def test_reconcile_cuts_a_half_written_line_and_refuses_a_short_log(tmp_path):
    log = tmp_path / 'episodes.jsonl'
    log.write_bytes(b'{"a": 1}\n{"a": 2}\n{"a": 3')       # power cut mid-line
    assert reconcile_log(log, 2) == 1
    assert log.read_bytes() == b'{"a": 1}\n{"a": 2}\n'
    assert reconcile_log(log, 2) == 0
    with pytest.raises(RunRefused, match='has 2 lines but the checkpoint covers 3'):
        reconcile_log(log, 3)
    assert log.read_bytes() == b'{"a": 1}\n{"a": 2}\n'


def test_the_checkpoint_is_fsynced_before_its_rename_and_the_directory_after(tmp_path, monkeypatch):
    calls = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(run_module.os, 'fsync', lambda fd: (calls.append(('fsync', os.path.realpath(
        f'/proc/self/fd/{fd}'))), real_fsync(fd)))
    monkeypatch.setattr(run_module.os, 'replace', lambda a, b: (calls.append(('replace', str(b))), real_replace(a, b)))
    run_module.save_atomic({'x': torch.zeros(3)}, tmp_path / 'checkpoint.pt')
    assert calls == [('fsync', str(tmp_path / 'checkpoint.pt.tmp')), ('replace', str(tmp_path / 'checkpoint.pt')),
                     ('fsync', str(tmp_path))]
    assert torch.load(tmp_path / 'checkpoint.pt', weights_only=True)['x'].shape == (3,)


def test_a_run_records_what_its_evaluation_plays(tmp_path):
    """Rate, repeats and the last stage's profile are in the checkpoint, so the
    evaluator plays a run as it was trained whatever today's YAML says."""
    run = TrainingRun(tmp_path, small_config(), [Stage('curriculum_1', 2), Stage('scratch', 2)], CONTEXTS,
                      TABLE, 10.0, 2)
    record_some(run, 1)
    run.close()
    assert recorded(tmp_path) == {'rate': 10.0, 'repeats': 2, 'profile': 'scratch'}
    assert recorded(tmp_path / 'nothing') == {}


def test_a_fall_the_episode_log_reports_reaches_the_trainer(tmp_path):
    """The reward node's outcome is what fall_shrink acts on: a policy episode logged as a
    fall narrows its context's band, any other outcome does not."""
    run = TrainingRun(tmp_path, small_config(fall_shrink=0.5, prior_prob=0.0, rollouts_per_update=50),
                      [Stage('curriculum_1', 10)], CONTEXTS, TABLE, *PLAYED)
    for outcome in ('valid', 'truncated'):
        run.record(run.next_episode(), 1.0, True, {'outcome': outcome})
    assert run.trainer.band_scale == [1.0, 1.0, 1.0]
    ep = run.next_episode()
    run.record(ep, -1000.0, True, {'outcome': 'fall'})
    narrowed = {c for c, s in enumerate(run.trainer.band_scale) if s < 1}
    mirror = {'turn_left': 'turn_right', 'turn_right': 'turn_left'}.get(ep.context, ep.context)
    assert narrowed == {CONTEXTS.index(ep.context), CONTEXTS.index(mirror)}
    assert run.falls == 1


def test_whether_an_episode_met_its_criteria_reaches_the_trainer(tmp_path):
    """met_weight's judgement: the gait criteria on the logged measurement (m, rad), a
    fall never meets them, a truncated episode or one without its measurement is not judged."""
    run = TrainingRun(tmp_path, small_config(met_weight=0.25, met_window=5, prior_prob=0.0, rollouts_per_update=50),
                      [Stage('scratch', 20)], CONTEXTS, TABLE, *PLAYED)
    plays = [('go_straight', {'outcome': 'valid', 'd_fwd': 0.31, 'heading_change': 0.1}, True),
             ('go_straight', {'outcome': 'valid', 'd_fwd': 0.31, 'heading_change': 0.3}, False),  # veered 17 deg
             ('go_straight', {'outcome': 'valid', 'd_fwd': 0.29, 'heading_change': 0.0}, False),
             ('go_straight', {'outcome': 'truncated', 'd_fwd': 0.5, 'heading_change': 0.0}, None),
             ('turn_left', {'outcome': 'valid', 'd_fwd': 0.0, 'heading_change': 1.6}, True),
             ('turn_left', {'outcome': 'fall', 'd_fwd': 0.0, 'heading_change': 1.6}, False),
             ('turn_left', {'outcome': 'valid'}, None),
             ('turn_right', {'outcome': 'valid', 'd_fwd': 0.0, 'heading_change': 1.6}, False)]
    for context, info, _ in plays:
        p = run.trainer.propose(CONTEXTS.index(context))
        run.record(Episode(p, context, 'scratch', None, None), 1.0, True, info)
    expected = {c: [m for cc, _, m in plays if cc == c and m is not None] for c in CONTEXTS}
    assert run.trainer.met == [expected[c] for c in CONTEXTS]
