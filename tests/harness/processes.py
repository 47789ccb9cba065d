"""Nodes as processes: start, watch, stop by PID (whole process group)."""
from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
INSTALL = ROOT / 'ros2_ws' / 'install'
#: The graph's configurations (snapbot_bringup config/), as start_graph.sh gives them.
GRAPHS = ROOT / 'ros2_ws' / 'src' / 'snapbot_bringup' / 'config'


def pid_alive(pid: int) -> bool:
    """Whether a process runs (a zombie does not: it answers kill(0), but runs nothing)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        return Path(f'/proc/{pid}/stat').read_text().split()[2] != 'Z'
    except FileNotFoundError:
        return False


def graph_config(*names: str) -> list[str]:
    """`--ros-args --params-file` of these graph files: a test's node starts in
    the configuration start_graph.sh gives it (a test's own -p come after)."""
    return ['--ros-args', *(a for n in names for a in ('--params-file', str(GRAPHS / n)))]


def ros_args(params: dict | None = None, remap: dict | None = None,
             node_name: str | None = None) -> list[str]:
    """`--ros-args -p k:=v -r from:=to` for a parameter and remapping dict."""
    args = []
    for k, v in (params or {}).items():
        if isinstance(v, bool):
            v = 'true' if v else 'false'
        elif isinstance(v, (list, tuple)):
            v = '[' + ','.join(repr(x) if isinstance(x, str) else str(x) for x in v) + ']'
        args += ['-p', f'{k}:={v}']
    for a, b in (remap or {}).items():
        args += ['-r', f'{a}:={b}']
    if node_name:
        args += ['-r', f'__node:={node_name}']
    return ['--ros-args', *args] if args else []


class NodeProcess:
    """One started process; output goes to a log file for failure reports."""

    def __init__(self, name: str, cmd: list[str], log_dir: Path, env: dict | None = None,
                 expect_exit: bool = False):
        self.name = name
        self.expect_exit = expect_exit  # a one-shot command: exit code 0 is no failure
        self.cmd = cmd
        self.log_path = log_dir / f'{name}.log'
        self._log = open(self.log_path, 'wb')
        self.proc = subprocess.Popen(
            cmd, stdout=self._log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            env={**os.environ, **(env or {})}, start_new_session=True)
        self.returncode: int | None = None
        self.stopped_by: int | None = None   # the signal that ended it at stop(), if stop() had to
        self.expected_codes: set[int] = set()   # exits a test asked for (a refused configuration)

    @property
    def pid(self) -> int:
        return self.proc.pid

    def alive(self) -> bool:
        return self.proc.poll() is None

    def output(self, tail: int | None = 4000) -> str:
        """The last `tail` characters of the log (None: all of it)."""
        if not self._log.closed:
            self._log.flush()
        text = self.log_path.read_text(errors='replace')
        return text if tail is None else text[-tail:]

    def signal(self, sig: int) -> None:
        """Signal the whole process group (the node and anything it spawned)."""
        try:
            os.killpg(self.proc.pid, sig)
        except ProcessLookupError:
            pass

    def stop(self, timeout: float = 10.0) -> int:
        """SIGINT (a clean ROS shutdown), then SIGTERM, then SIGKILL."""
        if self.alive():
            for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
                self.signal(sig)
                self.stopped_by = sig
                try:
                    self.proc.wait(wait)
                    break
                except subprocess.TimeoutExpired:
                    continue
        # Children that outlived their parent are stopped too, and waited for.
        self.signal(signal.SIGKILL)
        self.returncode = self.proc.wait(5)
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline:
            try:
                os.killpg(self.proc.pid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.01)
        self._log.close()
        return self.returncode


CLEAN_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def bad_exit(p: NodeProcess) -> str | None:
    """Why a process's end counts as a failure, or None.

    Clean: exit 0; an exit code a test declared (`expected_codes`, or a
    one-shot command's 0); or, when stop() ended it, death by that SIGINT or
    SIGTERM (a process that does not handle them). A crash, a traceback at
    shutdown or a process that needed SIGKILL is not.
    """
    code = p.returncode
    if code == 0 or code in p.expected_codes:
        return None
    if p.stopped_by in CLEAN_SIGNALS and code in (-p.stopped_by, 128 + p.stopped_by):
        return None
    if p.stopped_by == signal.SIGKILL:
        return f'{p.name} (pid {p.pid}) did not stop on SIGINT or SIGTERM: killed'
    how = f'after {signal.Signals(p.stopped_by).name}' if p.stopped_by else 'on its own'
    return f'{p.name} (pid {p.pid}) exited {how} with {code}'


class ProcessGroup:
    """The processes of one test; `launch` starts a workspace executable."""

    def __init__(self, log_dir: Path):
        self.log_dir = log_dir
        self.procs: list[NodeProcess] = []

    def launch(self, package: str, executable: str, params: dict | None = None,
               remap: dict | None = None, args: list[str] | None = None,
               name: str | None = None, env: dict | None = None) -> NodeProcess:
        exe = INSTALL / package / 'lib' / package / executable
        if not exe.exists():
            raise FileNotFoundError(f'{exe} not built: add the entry point and run scripts/setup.sh')
        return self.run([str(exe), *(args or []), *ros_args(params, remap)],
                        name or executable, env)

    def run(self, cmd: list[str], name: str, env: dict | None = None,
            expect_exit: bool = False) -> NodeProcess:
        unique = name if all(p.name != name for p in self.procs) else f'{name}-{len(self.procs)}'
        p = NodeProcess(unique, cmd, self.log_dir, env, expect_exit)
        self.procs.append(p)
        return p

    def check_alive(self) -> None:
        """Raise with the log of any process that has died."""
        for p in self.procs:
            if not p.alive() and p.returncode is None:
                p.returncode = p.proc.poll()
                if p.expect_exit and p.returncode == 0:
                    continue
                raise RuntimeError(
                    f'{p.name} (pid {p.pid}) exited with {p.returncode}:\n{p.output()}')

    def log_tails(self, tail: int = 1500) -> str:
        """The end of every process's log, for a wait that timed out."""
        return '\n'.join(f'--- {p.name} (pid {p.pid}) ---\n{p.output(tail)}' for p in self.procs)

    def count_in_logs(self, text: str) -> int:
        """How often `text` was logged so far by all processes of the group."""
        return sum(p.output(None).count(text) for p in self.procs)

    def stop_all(self) -> dict[str, int]:
        return {p.name: p.stop() for p in reversed(self.procs)}

    def bad_exits(self) -> list[str]:
        """After stop_all: every process that ended badly, with the tail of its log."""
        return [f'{why}:\n{p.output()}' for p in self.procs if (why := bad_exit(p))]
