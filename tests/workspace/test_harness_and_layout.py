"""The test harness itself (stops whole process groups, private domains) and
the layout rule that every package's core imports without rclpy."""
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from harness.domain import claim_domain_id
from harness.processes import ProcessGroup, pid_alive

SRC = Path(__file__).resolve().parents[2] / 'ros2_ws' / 'src'
# Modules of snapbot_ros that are the thin ROS layer by design.
ROS_MODULES = {'trajectory_server', 'node_main', 'floor_pose', 'node_parameters', 'intake', 'ready', 'wire', 'topic_echo',
               'operator'}


def test_stop_all_kills_a_node_and_the_children_it_spawned(tmp_path):
    group = ProcessGroup(tmp_path)
    child_file = tmp_path / 'child.pid'
    # A parent that ignores SIGINT and leaves a grandchild behind.
    script = (f'import signal, subprocess, time\n'
              f'signal.signal(signal.SIGINT, signal.SIG_IGN)\n'
              f'c = subprocess.Popen(["sleep", "300"])\n'
              f'open({str(child_file)!r}, "w").write(str(c.pid))\n'
              f'time.sleep(300)\n')
    p = group.run([sys.executable, '-c', script], 'stubborn')
    deadline = time.monotonic() + 20
    while not child_file.exists() or not child_file.read_text():
        assert time.monotonic() < deadline, p.output()
        time.sleep(0.05)
    child = int(child_file.read_text())
    assert pid_alive(p.pid) and pid_alive(child)
    group.stop_all()
    assert not pid_alive(p.pid)
    assert not pid_alive(child)


def test_a_dead_node_is_reported_with_its_output(tmp_path):
    group = ProcessGroup(tmp_path)
    p = group.run([sys.executable, '-c', 'print("boom from the node"); raise SystemExit(3)'], 'dies')
    p.proc.wait(20)
    with pytest.raises(RuntimeError, match='exited with 3(.|\n)*boom from the node'):
        group.check_alive()
    group.stop_all()


def test_a_one_shot_command_may_exit_cleanly_but_not_fail(tmp_path):
    group = ProcessGroup(tmp_path)
    ok = group.run([sys.executable, '-c', 'pass'], 'one_shot', expect_exit=True)
    ok.proc.wait(20)
    group.check_alive()                       # exit 0 was expected
    bad = group.run([sys.executable, '-c', 'raise SystemExit(1)'], 'one_shot', expect_exit=True)
    bad.proc.wait(20)
    with pytest.raises(RuntimeError, match='exited with 1'):
        group.check_alive()
    group.stop_all()


def stopped(tmp_path, script, expected=()):
    """Run a python script as a node, wait until it is up, stop it; why its end was bad."""
    tmp_path.mkdir(exist_ok=True)
    group = ProcessGroup(tmp_path)
    ready = tmp_path / 'ready'
    p = group.run([sys.executable, '-c', f'import pathlib, signal, sys, time\n{script}\n'
                   f'pathlib.Path({str(ready)!r}).touch()\ntime.sleep(300)\n'], 'node')
    p.expected_codes.update(expected)
    deadline = time.monotonic() + 20
    while not ready.exists():
        assert p.alive() or p.returncode is not None, p.output()
        assert time.monotonic() < deadline, p.output()
        time.sleep(0.05)
    group.stop_all()
    return group.bad_exits()


def test_a_node_that_shuts_down_cleanly_passes(tmp_path):
    assert stopped(tmp_path, 'signal.signal(signal.SIGINT, lambda *a: sys.exit(0))') == []
    assert stopped(tmp_path / 'b', '') == []    # killed by the SIGINT it does not handle


def test_a_node_that_crashes_on_shutdown_or_does_not_stop_is_a_failure(tmp_path):
    crash = 'def boom(*a):\n    raise RuntimeError("boom on shutdown")\nsignal.signal(signal.SIGINT, boom)'
    [why] = stopped(tmp_path, crash)
    assert 'exited after SIGINT with 1' in why and 'boom on shutdown' in why
    ignore = 'signal.signal(signal.SIGINT, signal.SIG_IGN); signal.signal(signal.SIGTERM, signal.SIG_IGN)'
    [why] = stopped(tmp_path / 'b', ignore)
    assert 'did not stop on SIGINT or SIGTERM' in why


def test_a_declared_exit_code_is_no_failure(tmp_path):
    group = ProcessGroup(tmp_path)
    p = group.run([sys.executable, '-c', 'raise SystemExit(2)'], 'refuses')
    p.proc.wait(20)
    group.stop_all()
    assert 'exited on its own with 2' in group.bad_exits()[0]
    p.expected_codes.add(2)
    assert group.bad_exits() == []


CRASHING_TEST = """
import sys
def test_uses_a_node_that_crashes_at_teardown(procs):
    procs.run([sys.executable, '-c', 'import signal, sys, time\\n'
               'signal.signal(signal.SIGINT, lambda *a: sys.exit(7))\\n'
               'print("up", flush=True); time.sleep(300)'], 'crashy')
    import time
    while 'up' not in procs.procs[0].output():
        time.sleep(0.05)
"""


def test_the_procs_fixture_fails_a_test_whose_node_ended_badly(tmp_path):
    (tmp_path / 'conftest.py').write_text((Path(__file__).parents[1] / 'conftest.py').read_text())
    (tmp_path / 'test_crashy.py').write_text(CRASHING_TEST)
    r = subprocess.run([sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider', str(tmp_path)],
                       capture_output=True, text=True, timeout=120, cwd=tmp_path,
                       env={**os.environ, 'PYTHONPATH': os.pathsep.join(
                           [str(Path(__file__).parents[1]), os.environ.get('PYTHONPATH', '')])})
    assert r.returncode == 1, r.stdout[-3000:]
    assert '1 passed, 1 error' in r.stdout and 'crashy' in r.stdout and 'exited after SIGINT with 7' in r.stdout


def test_domain_ids_are_not_shared_between_claims():
    here = int(os.environ['ROS_DOMAIN_ID'])
    other = claim_domain_id()
    assert other != here
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'


def run_blocked(blocked: tuple[str, ...], code: str) -> subprocess.CompletedProcess:
    """``code`` in a fresh interpreter where importing any of ``blocked`` fails."""
    prelude = ('import importlib, sys\n'
               f'for m in {blocked!r}: sys.modules[m] = None\n')
    return subprocess.run([sys.executable, '-c', prelude + code], capture_output=True, text=True, timeout=180)


def core_modules_by_package():
    for pkg_dir in sorted(SRC.iterdir()):
        py_pkg = pkg_dir / pkg_dir.name
        if not py_pkg.is_dir():
            continue
        modules = [pkg_dir.name] + [
            f'{pkg_dir.name}.{f.stem}' for f in sorted(py_pkg.glob('*.py'))
            if f.stem != '__init__' and not f.stem.endswith('_node') and f.stem not in ROS_MODULES]
        yield pytest.param(modules, id=pkg_dir.name)


@pytest.mark.parametrize('modules', list(core_modules_by_package()))
def test_core_modules_import_without_rclpy(modules):
    """Every module but *_node.py (and the shared action server) is ROS-free."""
    r = run_blocked(('rclpy', 'rclpy.node', 'rclpy.action'), f'for m in {modules!r}: importlib.import_module(m)\n')
    assert r.returncode == 0, r.stderr[-2000:]


def test_the_description_holds_facts_only():
    """snapbot_description imports with no ROS module at all (no rclpy, no messages):
    the ROS glue lives in snapbot_ros."""
    ros = ('rclpy', 'builtin_interfaces', 'geometry_msgs', 'trajectory_msgs', 'sensor_msgs',
           'std_msgs', 'snapbot_interfaces', 'snapbot_ros')
    pkg = SRC / 'snapbot_description' / 'snapbot_description'
    modules = ['snapbot_description'] + [f'snapbot_description.{f.stem}' for f in sorted(pkg.glob('*.py'))
                                         if f.stem != '__init__']
    r = run_blocked(ros, f'for m in {modules!r}: importlib.import_module(m)\n')
    assert r.returncode == 0, r.stderr[-2000:]


SHIPPED = SRC / 'dlpg_learner' / 'policies' / 'snapbot_gaits'


def test_the_robot_computers_nodes_run_without_the_sim_or_the_benchmarks():
    """Driver, localizer, reward and learner (train and deploy) import and take
    their default settings with mujoco, gymnasium and stable_baselines3 missing:
    the robot computer installs none of them."""
    code = f'''
for m in ("snapbot_driver.driver_node", "snapbot_localizer.localizer_node",
          "snapbot_episode.reward_node", "dlpg_learner.learner_node"):
    importlib.import_module(m)
from snapbot_driver.player import DriverSettings
from snapbot_localizer.localizer import LocalizerSettings
from snapbot_episode.settings import RewardSettings
from dlpg_learner.settings import LearnerSettings
from dlpg_learner.run import load_policy
DriverSettings.from_values(); LocalizerSettings.from_values()
view = RewardSettings.from_values().view
assert len(view) == 4 and view[0] < view[1], view
LearnerSettings.from_values()
LearnerSettings.from_values(mode="deploy", run_dir={str(SHIPPED)!r})
load_policy({str(SHIPPED)!r}).propose()
try:
    LearnerSettings.from_values(evaluate_every_update=True)
except ValueError as e:
    assert "snapbot_evaluation" in str(e), e
else:
    raise AssertionError("evaluate_every_update was accepted without the sim")
'''
    r = run_blocked(('mujoco', 'gymnasium', 'stable_baselines3', 'snapbot_sim', 'snapbot_evaluation'), code)
    assert r.returncode == 0, r.stderr[-3000:]


def test_the_dlpg_algorithm_imports_nothing_of_snapbot_or_ros():
    pkg = SRC / 'dlpg' / 'dlpg'
    modules = ['dlpg'] + [f'dlpg.{f.stem}' for f in sorted(pkg.glob('*.py')) if f.stem != '__init__']
    code = (f'for m in {modules!r}: importlib.import_module(m)\n'
            'from dlpg.trainer import load_config; load_config()\n'
            'left = sorted(m for m, v in sys.modules.items() if v is not None\n'
            '              and m.startswith(("snapbot", "rclpy", "rcl_", "ament")))\n'
            'assert not left, left\n')
    r = run_blocked(('rclpy', 'ament_index_python', 'snapbot_description', 'snapbot_ros', 'snapbot_episode'), code)
    assert r.returncode == 0, r.stderr[-3000:]
    # and the block is real: a module that reaches for ROS fails under it
    assert run_blocked(('rclpy',), 'import rclpy\n').returncode != 0
