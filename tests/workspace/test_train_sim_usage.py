"""scripts/train_sim.sh and start_graph.sh refuse a malformed option before they start anything."""
import subprocess
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parents[2] / 'scripts'


@pytest.mark.parametrize('script, args, message', [
    ('train_sim.sh', ['--sim-param', 'real_time_factor'], "--sim-param needs NAME:=VALUE, got 'real_time_factor'"),
    ('train_sim.sh', ['--workers', '0'], "--workers needs a count of at least 1, got '0'"),
    ('start_graph.sh', ['--workers', 'two'], "--workers needs a count of at least 1, got 'two'"),
    ('start_graph.sh', ['robot-sim', '--workers', '2'], '--workers: robot-sim has one robot'),
])
def test_a_malformed_option_is_refused_before_anything_starts(tmp_path, script, args, message):
    where = ['--logs', str(tmp_path / 'run')] if script == 'start_graph.sh' else [str(tmp_path / 'run')]
    r = subprocess.run(['bash', str(SCRIPTS / script), *args, *where], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and message in r.stderr, r.stderr
    assert not (tmp_path / 'run').exists()
