"""Faults injected into a short training through scripts/train_sim.sh: each
ends in recovery or a clean stop within 30 s, leaves no process behind, loses
no recorded episode and truncates no log."""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest

from harness.processes import pid_alive

pytestmark = pytest.mark.integration
SCRIPTS = Path(__file__).resolve().parents[2] / 'scripts'
#: s a fault may take to end in a clean stop (the issue's deadline).
STOP_DEADLINE = 30.0


def gone(pid: int) -> bool:
    return not pid_alive(pid)


def lines(path: Path) -> list[str]:
    return path.read_text().splitlines() if path.exists() else []


class Training:
    """scripts/train_sim.sh in a session of its own, its output kept, its nodes' pids read from it."""

    def __init__(self, run: Path, *args: str, episodes: str = '[300,300]', env: dict | None = None):
        self.run = run
        self.out_path = next(p for k in range(100) if not (p := run.parent / f'{run.name}.{k}.out').exists())
        self.out = open(self.out_path, 'w')
        self.proc = subprocess.Popen(['bash', str(SCRIPTS / 'train_sim.sh'), *args, str(run), '--ros-args',
                                      '-p', f'stage_episodes:={episodes}'],
                                     stdout=self.out, stderr=subprocess.STDOUT, start_new_session=True,
                                     env={**os.environ, **(env or {})})

    def text(self) -> str:
        return self.out_path.read_text()

    def pids(self) -> dict[str, int]:
        return {m[0]: int(m[1]) for m in re.findall(r'started (\w+) \(pid (\d+)', self.text())}

    def wait_episodes(self, n: int, timeout: float = 180.0) -> None:
        deadline = time.monotonic() + timeout
        while len(lines(self.run / 'episodes.jsonl')) < n:
            assert self.proc.poll() is None, f'train_sim.sh ended early:\n{self.text()[-3000:]}'
            assert time.monotonic() < deadline, f'fewer than {n} episodes in {timeout} s:\n{self.text()[-3000:]}'
            time.sleep(0.2)

    def log_sizes(self) -> dict[str, int]:
        return {p.name: p.stat().st_size for p in (self.run / 'logs').glob('*.log')}

    def ended(self, timeout: float = STOP_DEADLINE) -> int:
        """Its exit code, once it and every node it started are gone within `timeout`."""
        deadline = time.monotonic() + timeout
        try:
            code = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            pytest.fail(f'train_sim.sh still running {timeout} s after the fault:\n{self.text()[-3000:]}')
        pids = self.pids()
        while not all(gone(p) for p in pids.values()):
            assert time.monotonic() < deadline, f'left behind: {[n for n, p in pids.items() if not gone(p)]}'
            time.sleep(0.1)
        return code

    def close(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait(10)
        for pid in self.pids().values():
            if not gone(pid):
                os.kill(pid, signal.SIGKILL)
        self.out.close()


@pytest.fixture
def training(tmp_path):
    made: list[Training] = []

    def start(*args, run='run', **kw) -> Training:
        t = Training(tmp_path / run, *args, **kw)
        made.append(t)
        return t
    yield start
    for t in made:
        t.close()


def check_recorded(run: Path, at_least: int) -> list[dict]:
    """Every line of the log a record, at least the episodes seen before the fault."""
    records = [json.loads(line) for line in lines(run / 'episodes.jsonl')]
    assert len(records) >= at_least
    return records


def resumes(training, run_name: str, seen: int) -> None:
    """The run goes on from where it stopped: its episodes kept, new ones after them."""
    t = training('--resume', run=run_name, episodes='[300,300]')
    t.wait_episodes(seen + 2)
    assert 'resumed at' in t.text()
    t.proc.send_signal(signal.SIGINT)
    assert t.ended() == 128 + signal.SIGINT


@pytest.mark.parametrize('node', ['sim', 'reward', 'learner'])
def test_kill_9_of_a_node_stops_the_training_at_once_and_keeps_everything(training, node):
    t = training()
    t.wait_episodes(5)
    sizes = t.log_sizes()
    seen = len(lines(t.run / 'episodes.jsonl'))
    t0 = time.monotonic()
    os.kill(t.pids()[node], signal.SIGKILL)
    assert t.ended() == 1
    assert time.monotonic() - t0 < STOP_DEADLINE
    text = t.text()
    assert f'supervisor: {node} ended (killed by SIGKILL)' in text, text[-3000:]
    check_recorded(t.run, seen)
    after = t.log_sizes()
    assert all(after[name] >= size for name, size in sizes.items()), (sizes, after)   # nothing truncated
    if node != 'learner':
        assert 'training stopped' in text   # the learner stopped first and said how to resume
    resumes(training, 'run', seen)


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_to_train_sim_stops_the_learner_first_then_everything(training, sig):
    t = training()
    t.wait_episodes(5)
    seen = len(lines(t.run / 'episodes.jsonl'))
    t.proc.send_signal(sig)
    assert t.ended() == 128 + sig
    text = t.text()
    assert f'{sig.name}: stopping everything, learner first' in text
    assert 'training stopped' in text and f'train_sim.sh --resume {t.run}' in text
    check_recorded(t.run, seen)
    resumes(training, 'run', seen)


@pytest.mark.parametrize('damage', ['random bytes', 'truncated', 'empty'])
def test_a_damaged_checkpoint_is_refused_before_any_node_starts(training, damage):
    t = training(episodes='[300,300]')
    t.wait_episodes(3)
    t.proc.send_signal(signal.SIGINT)
    t.ended()
    checkpoint = t.run / 'checkpoint.pt'
    data = bytearray(checkpoint.read_bytes())
    if damage == 'random bytes':
        data[len(data) // 2:len(data) // 2 + 2000] = os.urandom(2000)
    else:
        data = data[:len(data) // 2] if damage == 'truncated' else bytearray()
    checkpoint.write_bytes(bytes(data))
    sizes = t.log_sizes()
    again = training('--resume', run='run')
    assert again.ended(120) == 2
    assert f'refused: {checkpoint}' in again.text() and 'checkpoint.prev.pt' in again.text()
    assert not again.pids(), 'a node was started for a run that is refused'
    assert t.log_sizes() == sizes


def test_a_garbage_last_log_line_is_set_aside_and_the_run_goes_on(training):
    t = training()
    t.wait_episodes(3)
    t.proc.send_signal(signal.SIGINT)
    t.ended()
    seen = len(lines(t.run / 'episodes.jsonl'))
    with open(t.run / 'episodes.jsonl', 'a') as f:
        f.write('garbage\n')
    resumes(training, 'run', seen)
    assert 'garbage' in (t.run / 'episodes.jsonl.dropped').read_text()
    check_recorded(t.run, seen)


def test_a_refused_rerun_touches_no_log(training):
    t = training()
    t.wait_episodes(2)
    t.proc.send_signal(signal.SIGTERM)
    t.ended()
    sizes = t.log_sizes()
    again = training(run='run')
    assert again.ended(120) == 2
    assert 'already holds a run' in again.text() and not again.pids()
    assert t.log_sizes() == sizes


def test_a_sim_stopped_for_30_s_and_continued_trains_on(training):
    """Within the DDS lease (scripts/fastdds.xml): the episodes during the
    stall fail, the ones after it run."""
    t = training()
    t.wait_episodes(5)
    sim = t.pids()['sim']
    os.kill(sim, signal.SIGSTOP)
    time.sleep(30)
    os.kill(sim, signal.SIGCONT)
    after = len(lines(t.run / 'episodes.jsonl'))
    t.wait_episodes(after + 10, timeout=90)
    recent = [json.loads(line) for line in lines(t.run / 'episodes.jsonl')[-5:]]
    assert all(e['valid'] for e in recent), recent
    t.proc.send_signal(signal.SIGTERM)
    assert t.ended() == 128 + signal.SIGTERM


def test_a_stall_longer_than_the_dds_lease_stops_the_training_with_its_cause(training, tmp_path):
    """Past the lease the link does not come back: the reward node says so and
    the training stops cleanly. Here on Fast DDS's own 20 s lease, so that 30 s
    is past it (the graph's 60 s would make the test long)."""
    profile = tmp_path / 'default_lease.xml'
    lease = '<leaseDuration><sec>60</sec><nanosec>0</nanosec></leaseDuration>'
    text = (SCRIPTS / 'fastdds.xml').read_text()
    assert lease in text
    profile.write_text(text.replace(lease, '<leaseDuration><sec>20</sec><nanosec>0</nanosec></leaseDuration>'))
    t = training(env={'FASTRTPS_DEFAULT_PROFILES_FILE': str(profile)})
    t.wait_episodes(5)
    sim = t.pids()['sim']
    os.kill(sim, signal.SIGSTOP)
    time.sleep(30)
    os.kill(sim, signal.SIGCONT)
    assert t.ended(timeout=120) == 1
    text = t.text()
    assert 'supervisor: reward ended (exit 3)' in text, text[-3000:]
    assert 'cut off' in (t.run / 'logs' / 'reward.log').read_text()
    check_recorded(t.run, 5)


def test_a_second_learner_on_the_graph_is_refused_and_the_first_trains_on(training, tmp_path):
    t = training()
    t.wait_episodes(3)
    second = subprocess.run(['bash', str(SCRIPTS / 'run_node.sh'), 'dlpg_learner', 'learner_node', '--ros-args',
                             '-p', f'run_dir:={tmp_path / "other"}'],
                            capture_output=True, text=True, timeout=STOP_DEADLINE + 30)
    assert second.returncode == 2, second.stderr[-2000:]
    assert 'another learner is on this graph' in second.stderr and str(t.run) in second.stderr
    assert not lines(tmp_path / 'other' / 'episodes.jsonl')      # it sent no episode
    before = len(lines(t.run / 'episodes.jsonl'))
    t.wait_episodes(before + 3)                                   # the first trains on
    t.proc.send_signal(signal.SIGTERM)
    assert t.ended() == 128 + signal.SIGTERM


def test_a_trajectory_1e5_s_long_sent_into_a_training_is_refused_and_it_trains_on(training, ros):
    """Anyone on the graph may ask the reward node for an episode: a goal that
    would tie the robot up for a day is refused at once with the reason, and
    the learner's episodes go on."""
    from snapbot_description import load_joint_table
    from snapbot_interfaces.srv import RunEpisode
    from snapbot_ros.trajectory_server import trajectory_msg
    table = load_joint_table()
    t = training()
    t.wait_episodes(3)
    client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=30)
    home = [table.home.tolist()] * 2
    asked = time.monotonic()
    r = ros.call(client, RunEpisode.Request(context='go_straight', trajectory=trajectory_msg(table.names, [0.0, 1e5], home),
                                            repeats=1, reward_profile='curriculum_1'), timeout=STOP_DEADLINE)
    assert not r.success and 'longer than' in r.message, r.message
    assert time.monotonic() - asked < STOP_DEADLINE
    before = len(lines(t.run / 'episodes.jsonl'))
    t.wait_episodes(before + 3)
    t.proc.send_signal(signal.SIGTERM)
    assert t.ended() == 128 + signal.SIGTERM
