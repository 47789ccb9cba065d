"""Fine-tuning: a new run that starts with another policy's weights (a run
directory or a shipped policy.pt), records where it started, refuses a policy
of another architecture or robot, and resumes only as what it is."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import torch
import yaml

from dlpg.trainer import load_config
from dlpg_learner.run import RunRefused, Stage, TrainingRun, file_sha256
from dlpg_learner.settings import LearnerSettings
from snapbot_description import load_joint_table
from snapbot_description.joints import share_dir
from snapbot_episode.rewards import load_contexts

TABLE, CONTEXTS = load_joint_table(), load_contexts()
PLAYED = (LearnerSettings.from_values().rate, LearnerSettings.from_values().repeats)
SHIPPED = Path(__file__).resolve().parents[2] / 'ros2_ws' / 'src' / 'dlpg_learner' / 'policies' / 'snapbot_gaits'
STAGES = [Stage('curriculum_2', 10, 0.05, 0.0)]


def fine_tune_config(**changes):
    return load_config(section='fine_tune', **changes)


def open_run(path, start_from=str(SHIPPED), resume=False, config=None):
    return TrainingRun(path, config or fine_tune_config(), STAGES, CONTEXTS, TABLE, *PLAYED, resume=resume,
                       start_from=start_from)


def weights(trainer) -> list[torch.Tensor]:
    return [v.clone() for v in trainer.policy.state_dict().values()]


def test_a_new_run_starts_with_the_policys_weights_and_records_where_from(tmp_path):
    shipped = torch.load(SHIPPED / 'policy.pt', weights_only=True)
    run = open_run(tmp_path / 'ft')
    try:
        for mine, theirs in zip(weights(run.trainer), shipped['policy'].values()):
            torch.testing.assert_close(mine, theirs)
        assert run.trainer.step == run.trainer.n_episodes == 0          # its own episodes, from 0
        assert run.origin == {'path': str(SHIPPED.resolve()), 'file': str((SHIPPED / 'policy.pt').resolve()),
                              'sha256': file_sha256(SHIPPED / 'policy.pt'), 'episodes': shipped['episodes']}
        ep = run.next_episode()
        assert ep.proposal.source == 'policy'                            # p0 off: prior_prob 0
        run.record(ep, 1.0, True)
    finally:
        run.close()
    saved = torch.load(tmp_path / 'ft' / 'checkpoint.pt', weights_only=True)
    assert saved['run']['start_from'] == run.origin


def test_a_run_directory_is_a_start_too_and_the_scratch_default_is_untouched(tmp_path):
    first = open_run(tmp_path / 'a')
    first.close()
    second = open_run(tmp_path / 'b', start_from=str(tmp_path / 'a'))
    try:
        assert second.origin['file'] == str(tmp_path / 'a' / 'checkpoint.pt')
        for x, y in zip(weights(first.trainer), weights(second.trainer)):
            torch.testing.assert_close(x, y)
    finally:
        second.close()
    scratch = open_run(tmp_path / 'c', start_from='', config=load_config())
    try:
        assert scratch.origin is None
        assert not all(torch.equal(x, y) for x, y in zip(weights(scratch.trainer), weights(first.trainer)))
    finally:
        scratch.close()


def test_a_policy_of_another_architecture_or_nothing_at_all_is_refused(tmp_path):
    with pytest.raises(RunRefused, match=r"hidden \(64, 64\) \(the policy has \(256, 256\)\)"):
        open_run(tmp_path / 'x', config=fine_tune_config(hidden=(64, 64)))
    with pytest.raises(RunRefused, match='start_from: .*nothing.* does not exist'):
        open_run(tmp_path / 'y', start_from=str(tmp_path / 'nothing'))
    with pytest.raises(RunRefused, match='no checkpoint.pt or policy.pt'):
        open_run(tmp_path / 'z', start_from=str(tmp_path))
    assert not (tmp_path / 'x' / 'checkpoint.pt').exists()


def test_a_fine_tuned_run_resumes_only_from_where_it_started(tmp_path):
    open_run(tmp_path / 'ft').close()
    with pytest.raises(RunRefused, match="start_from '' \\(the run has '.*snapbot_gaits'\\)"):
        open_run(tmp_path / 'ft', start_from='', resume=True)
    again = open_run(tmp_path / 'ft', resume=True)
    try:
        assert again.resumed and again.origin['path'] == str(SHIPPED.resolve())
    finally:
        again.close()


def test_the_fine_tuning_schedule_is_the_papers_but_for_noise_p0_and_batch():
    paper, fine = dataclasses.asdict(load_config()), dataclasses.asdict(fine_tune_config())
    assert {k for k in paper if paper[k] != fine[k]} == {'rollouts_per_update', 'prior_prob', 'noise_std'}
    assert fine['prior_prob'] == 0 and fine['noise_std'] < paper['noise_std']
    params = yaml.safe_load((Path(share_dir('dlpg_learner')) / 'config' / 'fine_tune.yaml').read_text())
    s = LearnerSettings.from_values(params['/**']['ros__parameters'])
    assert s.dlpg_section == 'fine_tune' and s.stage_prior_prob == (0.0,) and len(s.stage_profiles) == 1
    with pytest.raises(ValueError, match="no section 'nope'"):
        load_config(section='nope')


def test_the_first_stages_exploration_is_the_stages_not_the_configs(tmp_path):
    """stage_noise_std and stage_prior_prob hold from the first stage on (a
    -p override of them once changed nothing before the second stage)."""
    run = TrainingRun(tmp_path / 'r', fine_tune_config(), [Stage('curriculum_2', 10, 0.25, 0.3)], CONTEXTS, TABLE,
                      *PLAYED, start_from=str(SHIPPED))
    try:
        assert run.trainer.noise_std == 0.25 and run.trainer.prior_probability == 0.3
    finally:
        run.close()


def test_an_unknown_variant_to_evaluate_on_is_refused_with_the_known_ones():
    with pytest.raises(ValueError, match='evaluate_variant: unknown robot variant .*known: '):
        LearnerSettings.from_values(evaluate_every_update=True, evaluate_variant='servos_wek')
    assert LearnerSettings.from_values(evaluate_every_update=True, evaluate_variant='servos_weak').evaluate_variant


def test_the_fewer_episodes_preset_is_the_papers_but_for_batch_ranks_falls_and_the_shield():
    """train_sim.sh --fewer-episodes: the setting measured through the graph (docs/gaits.md)."""
    paper, fewer = dataclasses.asdict(load_config()), dataclasses.asdict(load_config(section='fewer_episodes'))
    assert {k: fewer[k] for k in paper if paper[k] != fewer[k]} == {
        'rollouts_per_update': 15, 'top_fraction': 0.2, 'fall_shrink': 0.5}
    params = yaml.safe_load((Path(share_dir('dlpg_learner')) / 'config' / 'fewer_episodes.yaml').read_text())
    s = LearnerSettings.from_values(params['/**']['ros__parameters'])
    assert s.dlpg_section == 'fewer_episodes' and s.stage_profiles == ('scratch',) and s.shield
