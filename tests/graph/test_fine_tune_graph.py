"""The documented path for a new robot, through the graph: train_sim.sh
--variant NAME --fine-tune FROM trains on that robot, starting from FROM's
policy, and the run says where it started."""
import subprocess
from pathlib import Path

import pytest
import torch

pytestmark = pytest.mark.integration
ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / 'ros2_ws' / 'src' / 'dlpg_learner' / 'policies' / 'snapbot_gaits'


def test_fine_tuning_the_shipped_policy_on_a_weaker_robot(tmp_path):
    run = tmp_path / 'ft'
    r = subprocess.run(['bash', str(ROOT / 'scripts' / 'train_sim.sh'), '--variant', 'servos_weak', '--fine-tune',
                        str(SHIPPED), str(run), '--ros-args', '-p', 'stage_episodes:=[6]'],
                       capture_output=True, text=True, timeout=600)
    out = r.stdout + r.stderr   # the learner's log lines are on stderr, as ROS logs
    assert r.returncode == 0, out[-3000:]
    assert f'fine-tuning from {SHIPPED / "policy.pt"}' in out
    assert 'training complete: 6/6 valid episodes' in out
    state = torch.load(run / 'checkpoint.pt', weights_only=True)
    assert state['run']['start_from']['path'] == str(SHIPPED)
    assert state['config']['rollouts_per_update'] == 20 and state['config']['prior_prob'] == 0.0
    assert state['run']['stages'] == [['curriculum_2', 6, 0.05, 0.0]]
    # The sim was that robot: the model with the variant's torque, not training's heavier one.
    sim_start = (run / 'logs' / 'sim.log').read_text().splitlines()[0]
    assert 'servo_torque_scale:=0.68' in sim_start and 'training.yaml' not in sim_start
