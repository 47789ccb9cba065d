"""run_node's shutdown: a signal ends the spin, never a callback halfway."""
import signal
import sys
import time
from pathlib import Path

from harness.processes import ProcessGroup, bad_exit

SRC = Path(__file__).resolve().parents[2] / 'ros2_ws' / 'src' / 'snapbot_ros'

# A node whose timer callback runs 1.5 s of Python (as a bus write or an
# update would) and then publishes, by when the signal has shut the context.
NODE = f'''
import sys, time
sys.path.insert(0, {str(SRC)!r})
from pathlib import Path
from rclpy.node import Node
from std_msgs.msg import String
from snapbot_ros.node_main import run_node

marks = Path(sys.argv[1])

class Busy(Node):
    def __init__(self):
        super().__init__('busy')
        self.pub = self.create_publisher(String, 'busy', 1)
        self.create_timer(0.01, self.work)

    def work(self):
        marks.joinpath('started').touch()
        t = time.monotonic()
        while time.monotonic() - t < 1.5:
            sum(range(1000))
        marks.joinpath('finished').touch()
        self.pub.publish(String(data='late'))

    def shutdown(self):
        marks.joinpath('shutdown').touch()

run_node(Busy)
'''


def test_a_signal_mid_callback_lets_it_finish_runs_shutdown_and_exits_0(tmp_path):
    for sig in (signal.SIGINT, signal.SIGTERM):
        marks = tmp_path / sig.name
        marks.mkdir()
        group = ProcessGroup(marks)
        p = group.run([sys.executable, '-c', NODE, str(marks)], 'busy')
        deadline = time.monotonic() + 30
        while not (marks / 'started').exists():
            assert p.alive() and time.monotonic() < deadline, p.output()
            time.sleep(0.02)
        time.sleep(0.3)
        p.signal(sig)
        p.proc.wait(20)
        assert p.proc.returncode == 0, p.output()
        assert (marks / 'finished').exists(), f'{sig.name} broke into the callback'
        assert (marks / 'shutdown').exists()
        group.stop_all()
        assert bad_exit(p) is None
