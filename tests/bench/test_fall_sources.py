"""fall_sources: the paths it plays are the ones deploy and training play."""
import subprocess
import sys

import numpy as np
import pytest
import torch

from dlpg_learner.run import load_policy
from snapbot_bench.fall_sources import draw_anchors
from snapbot_description import share_dir

SHIPPED = share_dir('dlpg_learner') / 'policies' / 'snapbot_gaits'


@pytest.fixture(scope='module')
def trainer():
    return load_policy(SHIPPED)


def draws(trainer, way, n, band=0.05, context=0):
    rng, gen = np.random.default_rng(1), torch.Generator().manual_seed(1)
    return np.stack([draw_anchors(trainer, context, way, band, rng, gen) for _ in range(n)])


def test_deploy_is_what_deploy_plays(trainer):
    for c in range(3):
        u = draws(trainer, 'deploy', 1, context=c)[0]
        mine, deployed = trainer.to_path(u).sample(20.0, repeats=1), trainer.deploy_path(c).sample(20.0, repeats=1)
        np.testing.assert_allclose(mine[1], deployed[1], atol=1e-9)


def test_latent_draws_differ_and_band_has_its_std(trainer):
    latent = draws(trainer, 'latent', 4)
    assert np.ptp(latent, axis=0).max() > 1e-3
    centre = draws(trainer, 'deploy', 1)[0]
    inside = (centre > trainer.u_low + 0.2) & (centre < trainer.u_high - 0.2)   # away from the clip
    dev = draws(trainer, 'band', 200, band=0.05) - centre
    assert 0.035 < dev[:, inside].std() < 0.065


def test_unknown_way_is_refused(trainer):
    with pytest.raises(ValueError, match='unknown way'):
        draws(trainer, 'wobble', 1)


def test_cli_plays_each_sim():
    out = subprocess.run([sys.executable, '-m', 'snapbot_bench.fall_sources', str(SHIPPED), '--contexts',
                          'turn_left', '--ways', 'deploy', '--episodes', '1'],
                         capture_output=True, text=True, timeout=300, check=True).stdout.splitlines()
    rows = [line.split() for line in out[1:]]
    assert [r[:3] for r in rows] == [['nominal', 'deploy', 'turn_left'], ['training', 'deploy', 'turn_left']]
    assert all(r[3] in ('0/1', '1/1') for r in rows)
