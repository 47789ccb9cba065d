"""One owner for every process of a graph: it starts each one with its log,
stops them all, in order, on a signal or as soon as one ends, and leaves
none behind. ROS-free (processes and signals only).

    python -m snapbot_ros.supervisor --logs DIR [--main NAME] [--console NAME]
        --proc NAME CMD [ARGS...] --proc NAME CMD [ARGS...] ...

- Each process runs detached from the terminal (setsid), so a terminal's Ctrl-C reaches
  only the supervisor, which then stops them in order: the main process
  (the learner: its checkpoint is flushed on SIGINT) first, then the rest
  with SIGTERM, and SIGKILL for whatever is left after `stop_timeout`.
  Linux's parent-death signal stops a child whose supervisor was killed
  outright, so that no node outlives it and trains on into a run.
- Logs are appended to DIR/NAME.log, one header line per start, never
  truncated. A ``console`` process's output also goes to the terminal.
- The graph ends when any process ends. The main process exiting 0 is the
  graph's normal end (exit 0). Any other end is a fault: the supervisor
  names the process, prints its exit status and the end of its log, stops
  the rest and exits 1 (2 if a node refused its configuration, which it
  exits with).
"""
from __future__ import annotations

import ctypes
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

#: Lines of a failed process's log shown when it ends the graph.
TAIL_LINES = 15
#: Exit code of a node that refused its configuration (snapbot_ros.node_main).
REFUSED = 2
_PR_SET_PDEATHSIG = 1
try:  # looked up here, not in the forked child, where a lock held by another thread could hang dlopen
    _prctl = ctypes.CDLL(None, use_errno=True).prctl
except (AttributeError, OSError):  # not Linux: the supervisor's own stop is all there is
    _prctl = None


def _die_with_parent(parent: int) -> None:
    """In the child before exec: SIGTERM when the supervisor dies, even by SIGKILL."""
    if _prctl is not None:
        _prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM))
        if os.getppid() != parent:  # the supervisor died before the prctl
            os.kill(os.getpid(), signal.SIGTERM)


def describe_exit(code: int) -> str:
    """A Popen return code in words: 'exit 1', 'killed by SIGKILL'."""
    if code < 0:
        try:
            return f'killed by {signal.Signals(-code).name}'
        except ValueError:
            return f'killed by signal {-code}'
    return f'exit {code}'


def log_tail(path: Path, lines: int = TAIL_LINES) -> list[str]:
    """The last lines of a log (what a reader needs to see why a node ended)."""
    try:
        with open(path, 'rb') as f:
            f.seek(0, os.SEEK_END)
            f.seek(max(0, f.tell() - 64 * 1024))
            text = f.read().decode(errors='replace')
    except OSError:
        return []
    return text.splitlines()[-lines:]


@dataclass
class Process:
    name: str
    cmd: list[str]
    log: Path
    console: bool = False
    popen: subprocess.Popen | None = None
    copier: threading.Thread | None = field(default=None, repr=False)

    @property
    def alive(self) -> bool:
        return self.popen is not None and self.popen.poll() is None

    def signal_group(self, sig: int) -> None:
        """The whole process group: a shell's children as well as the shell."""
        try:
            os.killpg(self.popen.pid, sig)
        except (ProcessLookupError, PermissionError):
            pass


class Supervisor:
    def __init__(self, logs: str | Path, main: str | None = None, stop_timeout: float = 10.0,
                 main_timeout: float = 30.0, out: TextIO | None = None):
        self.logs = Path(logs)
        self.logs.mkdir(parents=True, exist_ok=True)
        self.main, self.stop_timeout, self.main_timeout = main, stop_timeout, main_timeout
        self.out = out or sys.stderr
        self.procs: list[Process] = []
        self._signal: int | None = None

    def say(self, text: str) -> None:
        print(f'supervisor: {text}', file=self.out, flush=True)

    def start(self, name: str, cmd: list[str], console: bool = False) -> Process:
        if any(p.name == name for p in self.procs):
            raise ValueError(f'two processes named {name!r}')
        p = Process(name, list(cmd), self.logs / f'{name}.log', console)
        with open(p.log, 'ab') as log:  # appended, never truncated: every start's log is kept
            log.write(f'--- {name} started {time.strftime("%Y-%m-%d %H:%M:%S")}: {shlex.join(cmd)}\n'.encode())
            log.flush()
            parent = os.getpid()
            p.popen = subprocess.Popen(
                cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE if console else log,
                stderr=subprocess.STDOUT, start_new_session=True,
                preexec_fn=lambda: _die_with_parent(parent))
        if console:
            p.copier = threading.Thread(target=self._copy, args=(p,), name=f'copy-{name}', daemon=True)
            p.copier.start()
        self.procs.append(p)
        self.say(f'started {name} (pid {p.popen.pid}, log {p.log})')
        return p

    def _copy(self, p: Process) -> None:
        """A console process's output: to the terminal and to its log, line by line."""
        with open(p.log, 'ab') as log:
            for line in iter(p.popen.stdout.readline, b''):
                log.write(line)
                log.flush()
                self.out.write(line.decode(errors='replace'))
                self.out.flush()

    def _on_signal(self, signum, _frame) -> None:
        self._signal = signum

    def catch_signals(self) -> None:
        """From now on SIGINT, SIGTERM and SIGHUP only mark the stop (before
        the first start: a Ctrl-C while starting stops what has started)."""
        for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            signal.signal(s, self._on_signal)

    def run(self, poll: float = 0.1) -> int:
        """Wait for a signal or for a process to end, then stop everything; the exit code."""
        self.catch_signals()
        try:
            return self._watch(poll)
        finally:
            self.stop()

    def _watch(self, poll: float) -> int:
        while True:
            if self._signal is not None:
                self.say(f'{signal.Signals(self._signal).name}: stopping everything, '
                         f'{self.main or "every process"} first')
                return 128 + self._signal
            for p in self.procs:
                code = p.popen.poll()
                if code is None:
                    continue
                if p.name == self.main and code == 0:
                    self.say(f'{p.name} finished; stopping the rest')
                    return 0
                if p.copier is not None:
                    p.copier.join(2.0)
                self.say(f'{p.name} ended ({describe_exit(code)}): stopping everything. '
                         f'The end of {p.log}:')
                for line in log_tail(p.log):
                    print(f'    {line}', file=self.out)
                self.out.flush()
                return REFUSED if code == REFUSED else 1
            time.sleep(poll)

    def stop(self) -> None:
        """The main process first (SIGINT: it saves its state), then the rest
        (SIGTERM), then SIGKILL for any process or child still there."""
        main = [p for p in self.procs if p.name == self.main]
        rest = [p for p in self.procs if p.name != self.main]
        for group, sig, timeout in ((main, signal.SIGINT, self.main_timeout), (rest, signal.SIGTERM, self.stop_timeout)):
            for p in group:
                if p.alive:
                    p.signal_group(sig)
            deadline = time.monotonic() + timeout
            for p in group:
                try:
                    p.popen.wait(max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    self.say(f'{p.name} did not stop within {timeout:g} s of {sig.name}: killed')
        for p in self.procs:
            p.signal_group(signal.SIGKILL)  # what is left of each group, the leader's children too
            if p.popen.poll() is None:
                p.popen.wait()
            if p.copier is not None:
                p.copier.join(2.0)


def parse(argv: list[str]) -> tuple[dict, list[tuple[str, list[str]]]]:
    """--logs DIR [--main NAME] [--console NAME]... --proc NAME CMD... (repeated)."""
    opts: dict = {'logs': None, 'main': None, 'console': set()}
    procs: list[tuple[str, list[str]]] = []
    i = 0
    while i < len(argv) and argv[i] != '--proc':
        key = argv[i]
        if key not in ('--logs', '--main', '--console') or i + 1 >= len(argv):
            raise SystemExit(f'supervisor: unknown or incomplete option {key!r}; '
                             'usage: --logs DIR [--main NAME] [--console NAME] --proc NAME CMD ...')
        if key == '--console':
            opts['console'].add(argv[i + 1])
        else:
            opts[key[2:]] = argv[i + 1]
        i += 2
    while i < len(argv):
        j = i + 1
        while j < len(argv) and argv[j] != '--proc':
            j += 1
        if j - i < 3:
            raise SystemExit(f'supervisor: --proc needs a NAME and a command, got {argv[i:j]}')
        procs.append((argv[i + 1], argv[i + 2:j]))
        i = j
    if not opts['logs'] or not procs:
        raise SystemExit('supervisor: --logs DIR and at least one --proc NAME CMD are needed')
    return opts, procs


def main(argv: list[str] | None = None) -> int:
    opts, procs = parse(sys.argv[1:] if argv is None else argv)
    sup = Supervisor(opts['logs'], opts['main'])
    sup.catch_signals()
    try:
        for name, cmd in procs:
            sup.start(name, cmd, console=name in opts['console'])
    except OSError as e:
        sup.say(f'could not start: {e}')
        sup.stop()
        return 1
    return sup.run()


if __name__ == '__main__':
    sys.exit(main())
