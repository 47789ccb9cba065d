"""The model shield on the real simulator: a path that throws the model over is
unsafe, an upright trot is safe unless it tilts past the shield's limit; and a
training run drops what the shield refuses, draws again, and says so."""
import json
import math

import numpy as np
import pytest

from dlpg.trainer import load_config
from dlpg_learner.run import Stage, TrainingRun
from snapbot_description import gaits, load_joint_table
from snapbot_episode.rewards import load_contexts, load_reward_profiles
from snapbot_episode.settings import RewardSettings
from snapbot_evaluation.shield import ModelShield, Verdict

TABLE = load_joint_table()
PROFILES = load_reward_profiles()
SETTINGS = RewardSettings.from_values().episode_settings()


@pytest.fixture(scope='module')
def shield():
    s = ModelShield(math.radians(25), SETTINGS, PROFILES, 3, TABLE)
    yield s
    s.close()


def test_a_flip_is_unsafe_and_a_trot_safe_on_the_model(shield):
    flip = shield('go_straight', 'scratch', *gaits.flip(seed=2, table=TABLE))
    assert not flip.safe and flip.outcome == 'fall'
    trot = shield('go_straight', 'scratch', *gaits.trot(table=TABLE))
    assert trot.safe and trot.outcome == 'valid' and 0 < trot.max_tilt < math.radians(25)
    again = shield('go_straight', 'scratch', *gaits.trot(table=TABLE))
    assert again == trot                                  # the model resets exactly: the same verdict
    strict = ModelShield(0.5 * trot.max_tilt, SETTINGS, PROFILES, 3, TABLE)
    try:
        tight = strict('go_straight', 'scratch', *gaits.trot(table=TABLE))
    finally:
        strict.close()
    assert not tight.safe and tight.outcome == 'valid'   # upright, but past the limit


def test_a_run_draws_again_for_what_the_shield_refuses(tmp_path):
    """Refused policy paths are never handed out, never learned from and each is an
    events.jsonl line; p0's are not shown to the shield; the last try plays regardless."""
    cfg = load_config(None, 'dlpg', seed=3, prior_prob=0.5, rollouts_per_update=50)
    run = TrainingRun(tmp_path, cfg, [Stage('scratch', 30)], load_contexts(), TABLE, 20.0, 3)
    seen = []

    def refuse_policy_paths(context, profile, times, positions):
        seen.append(profile)
        return Verdict(False, 'fall', 1.2)

    handed = [run.next_episode(shield=refuse_policy_paths, tries=2) for _ in range(20)]
    policy = [e for e in handed if e.proposal.source == 'policy']
    assert policy and any(e.proposal.source == 'prior' for e in handed)
    events = [json.loads(line) for line in open(tmp_path / 'events.jsonl')]
    assert run.shielded == len(events) == len(seen) and all(e['event'] == 'shielded' for e in events)
    refused = {e['proposal'] for e in events}
    assert not refused & {e.proposal.id for e in handed}                 # a refused path is never played
    assert set(run.flying) == {e.proposal.id for e in handed}           # nor waits to be recorded
    assert all(e['max_tilt'] == 1.2 and e['outcome'] == 'fall' for e in events)
    # A policy episode handed out was its draw's last try, after one refused (ids run on).
    assert all(e.proposal.id - 1 in refused for e in policy)
    for e in handed:
        run.record(e, 1.0, True, {'outcome': 'valid'})
    assert run.trainer.n_episodes == 20 and len(run.trainer.d_step) == 20
