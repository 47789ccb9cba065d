"""scripts/train_sim.sh and start_graph.sh refuse a malformed option before
they start anything; the graph's configurations are files that the nodes'
settings accept, and start_graph.sh only picks them."""
import re
import subprocess
from pathlib import Path

import pytest
import yaml

from dlpg_learner.settings import LearnerSettings
from harness.processes import GRAPHS
from snapbot_driver.player import DriverSettings
from snapbot_episode.settings import RewardSettings
from snapbot_localizer.localizer import LocalizerSettings
from snapbot_sim.settings import SimConfig

SCRIPTS = Path(__file__).resolve().parents[2] / 'scripts'
#: A graph file's sections by node name (each node's own name in its code).
NODES = {'sim': SimConfig, 'reward': RewardSettings, 'localizer': LocalizerSettings,
         'snapbot_driver': DriverSettings, 'learner': LearnerSettings}


@pytest.mark.parametrize('script, args, message', [
    ('train_sim.sh', ['--sim-param', 'real_time_factor'], "--sim-param needs NAME:=VALUE, got 'real_time_factor'"),
    ('train_sim.sh', ['--workers', '0'], "--workers needs a count of at least 1, got '0'"),
    ('train_sim.sh', ['--run-dir'], "unknown option '--run-dir'"),
    ('train_sim.sh', ['--variant', 'nope'], "variants: unknown robot variant 'nope'; known: battery_low"),
    ('train_sim.sh', ['--variant', '--fast'], '--variant needs a NAME'),
    ('train_sim.sh', ['--fewer-episodes', '--fine-tune', 'scripts'], '--fewer-episodes learns from scratch'),
    ('start_graph.sh', ['--workers', 'two'], "--workers needs a count from 1 to 8 (workers.yaml's namespaces), got 'two'"),
    ('start_graph.sh', ['--workers', '9'], "--workers needs a count from 1 to 8"),
    ('start_graph.sh', ['robot'], 'robot: --calibration FILE is required'),
    ('start_graph.sh', ['robot-sim', '--wall-clock'], '--ground-truth and --wall-clock need the sim'),
    ('start_graph.sh', ['robot-sim', '--workers', '2'], '--workers: robot-sim has one robot'),
])
def test_a_malformed_option_is_refused_before_anything_starts(tmp_path, script, args, message):
    where = ['--logs', str(tmp_path / 'run')] if script == 'start_graph.sh' else [str(tmp_path / 'run')]
    r = subprocess.run(['bash', str(SCRIPTS / script), *args, *where], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and message in r.stderr, r.stderr
    assert not (tmp_path / 'run').exists()


def test_train_sim_refuses_a_stray_word_after_the_run_and_says_its_usage(tmp_path):
    r = subprocess.run(['bash', str(SCRIPTS / 'train_sim.sh'), str(tmp_path / 'run'), '-p', 'seed:=1'],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "only the learner's --ros-args ..., got '-p'" in r.stderr, r.stderr
    assert not (tmp_path / 'run').exists()
    usage = subprocess.run(['bash', str(SCRIPTS / 'train_sim.sh'), '--help'], capture_output=True, text=True, timeout=60)
    assert usage.returncode == 0 and usage.stdout.startswith('The main job') and '--resume' in usage.stdout
    assert 'set -euo' not in usage.stdout


@pytest.mark.parametrize('path', sorted(GRAPHS.glob('*.yaml')), ids=lambda p: p.name)
def test_every_graph_file_sets_parameters_its_nodes_accept(path):
    """Each section names a node of the graph and only its parameters, and the
    node's settings take them over its defaults (a typo in a file would
    otherwise be ignored by ROS: a parameter nobody declares)."""
    sections = yaml.safe_load(path.read_text())
    assert sections
    for key, section in sections.items():
        node = key.rsplit('/', 1)[-1]
        assert node in NODES, f'{path.name}: {key} is no node of the graph'
        values = dict(section['ros__parameters'])
        assert isinstance(values.pop('use_sim_time', False), bool)
        assert set(values) <= set(NODES[node].types()), set(values) - set(NODES[node].types())
        NODES[node].from_values(values)


def test_start_graph_picks_a_file_and_sets_nothing_of_its_own():
    """Every `-p` in start_graph.sh passes on a value the user gave ($2), and
    every file it picks exists."""
    code = [line.strip() for line in (SCRIPTS / 'start_graph.sh').read_text().splitlines()
            if not line.lstrip().startswith(('#', 'echo', 'mkdir', '((workers == 1)) || echo'))]
    given = [m.group(1) for line in code for m in re.finditer(r'(?:^|[\s(])-p\s+(.*)', line)]
    assert len(given) == 4 and all('$2' in g for g in given), given
    code = '\n'.join(code)
    for name in re.findall(r'graph=(\w+\.yaml)', code) + ['workers.yaml']:
        assert (GRAPHS / name).exists(), name
