"""scripts/run_node.sh snapbot_evaluation evaluate: a missing run is one line
and exit 2; the shipped policy's verdict goes to runs/, never into the source tree."""
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / 'ros2_ws' / 'src' / 'dlpg_learner' / 'policies' / 'snapbot_gaits'


def evaluate(*args, cwd):
    return subprocess.run(['bash', str(ROOT / 'scripts' / 'run_node.sh'), 'snapbot_evaluation', 'evaluate', *args],
                          capture_output=True, text=True, timeout=600, cwd=cwd)


def test_a_missing_run_is_one_clear_line(tmp_path):
    r = evaluate(str(tmp_path / 'nothing'), cwd=tmp_path)
    assert r.returncode == 2 and 'Traceback' not in r.stderr
    assert r.stderr.strip() == f'evaluate: no checkpoint.pt or policy.pt in {tmp_path / "nothing"} ' \
                               '(train first, or point run_dir at a run)'


def test_the_shipped_policy_is_evaluated_without_writing_into_the_source_tree(tmp_path):
    before = sorted(p.name for p in SHIPPED.iterdir())
    r = evaluate(str(SHIPPED), '--trials', '1', cwd=tmp_path)
    assert r.returncode in (0, 1), r.stderr[-2000:]
    assert sorted(p.name for p in SHIPPED.iterdir()) == before
    assert (tmp_path / 'runs' / 'snapbot_gaits-evaluation.json').exists()


def test_a_variant_is_played_and_recorded_and_an_unknown_one_refused(tmp_path):
    import json
    r = evaluate(str(SHIPPED), '--trials', '1', '--variant', 'servos_weak', cwd=tmp_path)
    assert r.returncode in (0, 1), r.stderr[-2000:]
    assert "on the servos_weak robot: {'servo_torque_scale': 0.68}" in r.stdout
    result = json.loads((tmp_path / 'runs' / 'snapbot_gaits-evaluation-servos_weak.json').read_text())
    assert result['variant'] == 'servos_weak' and result['robot'] == {'servo_torque_scale': 0.68}
    bad = evaluate(str(SHIPPED), '--variant', 'nope', cwd=tmp_path)
    assert bad.returncode == 2 and bad.stderr.startswith("evaluate: unknown robot variant 'nope'; known: ")
    assert len(bad.stderr.strip().splitlines()) == 1
