"""scripts/train_sim.sh refuses a malformed option before it starts anything."""
import subprocess
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / 'scripts' / 'train_sim.sh'


def test_a_sim_param_without_a_value_is_refused_before_anything_starts(tmp_path):
    r = subprocess.run(['bash', str(SCRIPT), '--sim-param', 'real_time_factor', str(tmp_path / 'run')],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "--sim-param needs NAME:=VALUE, got 'real_time_factor'" in r.stderr
    assert not (tmp_path / 'run').exists()
