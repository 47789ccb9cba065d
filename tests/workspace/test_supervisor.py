"""The supervisor owns every process of a graph: the main one stops first on a
signal, a process that dies stops the rest at once with its name and log, logs
are appended, and no process outlives it, even when it is killed outright.
Real processes, real signals."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from harness.processes import pid_alive
from snapbot_ros.supervisor import Supervisor, parse

PY = sys.executable
#: A node stand-in: writes its pid, notes the signal that stops it (and when), exits 0 on it.
NODE = '''
import os, signal, sys, time
out = sys.argv[1]
open(out + '.pid', 'w').write(str(os.getpid()))
def stop(signum, _):
    open(out + '.stopped', 'w').write(f'{signal.Signals(signum).name} {time.monotonic()}')
    sys.exit(0)
signal.signal(signal.SIGINT, stop)
signal.signal(signal.SIGTERM, stop)
print('up', flush=True)
while True:
    time.sleep(0.05)
'''
STUBBORN = 'import signal, time\nsignal.signal(signal.SIGTERM, signal.SIG_IGN)\nprint("up", flush=True)\ntime.sleep(600)\n'


def gone(pid: int) -> bool:
    return not pid_alive(pid)


def wait_for(path: Path, timeout: float = 20.0) -> str:
    deadline = time.monotonic() + timeout
    while not path.exists():
        assert time.monotonic() < deadline, f'no {path.name} within {timeout} s'
        time.sleep(0.02)
    time.sleep(0.05)  # written in one go; let it land
    return path.read_text()


def node(tmp_path: Path, name: str) -> list[str]:
    return [PY, '-c', NODE, str(tmp_path / name)]


def test_the_main_process_ending_is_the_normal_end_and_stops_the_rest(tmp_path):
    sup = Supervisor(tmp_path / 'logs', main='learner', out=open(tmp_path / 'out', 'w'))
    sup.start('sim', node(tmp_path, 'sim'))
    sup.start('learner', [PY, '-c', 'import time; time.sleep(1.0); print("done")'])
    assert sup.run() == 0
    assert wait_for(tmp_path / 'sim.stopped').startswith('SIGTERM')
    assert all(gone(p.popen.pid) for p in sup.procs)
    assert 'learner finished' in (tmp_path / 'out').read_text()


def test_a_process_that_dies_stops_everything_the_main_one_first(tmp_path):
    out = tmp_path / 'out'
    sup = Supervisor(tmp_path / 'logs', main='learner', out=open(out, 'w'))
    sup.start('sim', [PY, '-c', 'print("the sim says why", flush=True); import time; time.sleep(0.5); '
                      'import os; os.kill(os.getpid(), 9)'])
    sup.start('reward', node(tmp_path, 'reward'))
    sup.start('learner', node(tmp_path, 'learner'))
    t0 = time.monotonic()
    assert sup.run() == 1
    assert time.monotonic() - t0 < 15
    learner, reward = (wait_for(tmp_path / f'{n}.stopped').split() for n in ('learner', 'reward'))
    assert learner[0] == 'SIGINT' and reward[0] == 'SIGTERM'
    assert float(learner[1]) <= float(reward[1])  # the learner (its checkpoint) first
    text = out.read_text()
    assert 'sim ended (killed by SIGKILL)' in text and 'the sim says why' in text
    assert all(gone(p.popen.pid) for p in sup.procs)


def test_a_refused_configuration_is_exit_2(tmp_path):
    sup = Supervisor(tmp_path / 'logs', main='learner', out=open(tmp_path / 'out', 'w'))
    sup.start('sim', node(tmp_path, 'sim'))
    sup.start('learner', [PY, '-c', 'import sys; print("configuration refused: x"); sys.exit(2)'])
    assert sup.run() == 2


def test_logs_are_appended_per_start_never_truncated(tmp_path):
    for word in ('first', 'second'):
        sup = Supervisor(tmp_path / 'logs', main='main', out=open(tmp_path / 'out', 'w'))
        sup.start('main', [PY, '-c', f'print("{word} run")'])
        assert sup.run() == 0
    log = (tmp_path / 'logs' / 'main.log').read_text().splitlines()
    assert [line for line in log if not line.startswith('---')] == ['first run', 'second run']
    assert sum(line.startswith('--- main started') for line in log) == 2


def test_a_console_process_shows_in_the_terminal_and_in_its_log(tmp_path):
    out = tmp_path / 'out'
    sup = Supervisor(tmp_path / 'logs', main='learner', out=open(out, 'w'))
    sup.start('learner', [PY, '-c', 'print("episode 1 of 2"); print("episode 2 of 2")'], console=True)
    assert sup.run() == 0
    assert 'episode 2 of 2' in out.read_text()
    assert 'episode 2 of 2' in (tmp_path / 'logs' / 'learner.log').read_text()


def test_a_process_that_ignores_sigterm_is_killed_and_so_are_its_children(tmp_path):
    script = tmp_path / 'shell.sh'
    # A shell whose child ignores SIGTERM: the whole group goes, not only the shell.
    script.write_text(f'#!/usr/bin/env bash\n{PY} -c \'{STUBBORN}\' &\necho $! > {tmp_path}/child.pid\nwait\n')
    sup = Supervisor(tmp_path / 'logs', main='learner', stop_timeout=1.0, out=open(tmp_path / 'out', 'w'))
    sup.start('stubborn', ['bash', str(script)])
    sup.start('learner', [PY, '-c', 'import time; time.sleep(1.5)'])
    child = int(wait_for(tmp_path / 'child.pid'))
    assert sup.run() == 0
    deadline = time.monotonic() + 10
    while not gone(child):
        assert time.monotonic() < deadline, 'the shell\'s child outlived the supervisor'
        time.sleep(0.05)


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_to_the_supervisor_stops_the_main_process_first_then_the_rest(tmp_path, sig):
    cmd = [PY, '-m', 'snapbot_ros.supervisor', '--logs', str(tmp_path / 'logs'), '--main', 'learner',
           '--proc', 'sim', *node(tmp_path, 'sim'), '--proc', 'learner', *node(tmp_path, 'learner')]
    sup = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    pids = [int(wait_for(tmp_path / f'{n}.pid')) for n in ('sim', 'learner')]
    sup.send_signal(sig)
    assert sup.wait(30) == 128 + sig
    learner, sim = (wait_for(tmp_path / f'{n}.stopped').split() for n in ('learner', 'sim'))
    assert learner[0] == 'SIGINT' and sim[0] == 'SIGTERM' and float(learner[1]) <= float(sim[1])
    assert all(gone(p) for p in pids)
    assert f'{sig.name}: stopping everything, learner first' in sup.stderr.read()


def test_no_process_outlives_a_supervisor_killed_outright(tmp_path):
    cmd = [PY, '-m', 'snapbot_ros.supervisor', '--logs', str(tmp_path / 'logs'),
           '--proc', 'sim', *node(tmp_path, 'sim'), '--proc', 'reward', *node(tmp_path, 'reward')]
    sup = subprocess.Popen(cmd, stderr=subprocess.DEVNULL)
    pids = [int(wait_for(tmp_path / f'{n}.pid')) for n in ('sim', 'reward')]
    sup.kill()
    sup.wait(10)
    for name in ('sim', 'reward'):  # the parent-death signal
        assert wait_for(tmp_path / f'{name}.stopped', 10).startswith('SIGTERM')
    deadline = time.monotonic() + 10
    while not all(gone(p) for p in pids):
        assert time.monotonic() < deadline
        time.sleep(0.05)


def test_the_command_line_is_checked():
    opts, procs = parse(['--logs', 'L', '--main', 'b', '--console', 'b', '--proc', 'a', 'x', '-p',
                         '--proc', 'b', 'y'])
    assert opts == {'logs': 'L', 'main': 'b', 'console': {'b'}} and procs == [('a', ['x', '-p']), ('b', ['y'])]
    for bad in (['--proc', 'a', 'x'], ['--logs', 'L'], ['--logs', 'L', '--proc', 'a'], ['--bogus', '1']):
        with pytest.raises(SystemExit):
            parse(bad)
