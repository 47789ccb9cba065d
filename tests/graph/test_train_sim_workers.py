"""scripts/train_sim.sh --workers 2: two sims, each with its reward node on its
own sim's clock in a namespace of its own, one learner keeping both busy."""
import json
import os
import re
import signal
import subprocess
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration
SCRIPT = Path(__file__).resolve().parents[2] / 'scripts' / 'train_sim.sh'


def test_train_sim_with_two_workers_trains_on_both(tmp_path):
    run = tmp_path / 'run'
    proc = subprocess.Popen(['bash', str(SCRIPT), '--workers', '2', str(run), '--ros-args',
                             '-p', 'stage_episodes:=[4,4]'], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=240)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGTERM)
        out, _ = proc.communicate(timeout=30)
        pytest.fail(f'train_sim.sh --workers 2 did not finish:\n{out[-3000:]}')
    assert proc.returncode == 0, out[-3000:]
    assert 'workers:=[w1,w2]' in out
    episodes = [json.loads(line) for line in (run / 'episodes.jsonl').read_text().splitlines()]
    assert len(episodes) == 8 and sum(e['valid'] for e in episodes) >= 6
    logs = run / 'logs'
    assert {p.name for p in logs.glob('*.log')} >= {'sim_w1.log', 'sim_w2.log', 'reward_w1.log', 'reward_w2.log'}
    # Each reward node scored episodes on its own sim's clock (/wN/clock: there is no /clock).
    scored = {w: len(re.findall(rf'\[{w}\.reward\]: episode \d+ \w+: (valid|fall) reward',
                                (logs / f'reward_{w}.log').read_text())) for w in ('w1', 'w2')}
    assert scored['w1'] >= 1 and scored['w2'] >= 1 and sum(scored.values()) >= 6, scored
