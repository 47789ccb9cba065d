"""The ceiling camera drawn in a process of its own (ROS-free).

mujoco.Renderer holds the GIL while it draws: tens of milliseconds on a CPU
renderer, over 200 ms measured on a loaded 2-core host. In the sim node's
process that stalls every other thread for as long, the servo bus's answers
to the driver among them (replies missed the SDK's timeout). A child
process draws from qpos snapshots instead; the sim node only moves bytes,
and the drawing runs beside the physics on another core.
"""
from __future__ import annotations

import multiprocessing as mp
import signal

import numpy as np

from snapbot_sim.settings import SimConfig


def _serve(config: SimConfig, conn) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent ends it (None, or the pipe closing)
    from snapbot_sim.simulator import SnapbotSim
    sim = SnapbotSim(config)
    try:
        while (qpos := conn.recv()) is not None:
            conn.send_bytes(sim.render_camera(qpos).tobytes())
    except (EOFError, OSError):
        pass
    finally:
        sim.close()


class RenderProcess:
    """render(qpos) -> the (H, W, 3) uint8 RGB image's bytes, drawn in a child process."""

    def __init__(self, config: SimConfig):
        ctx = mp.get_context('spawn')  # never fork a process with ROS threads
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(config, child), name='snapbot-render', daemon=True)
        self._proc.start()
        child.close()

    def render(self, qpos: np.ndarray) -> bytes:
        self._conn.send(np.asarray(qpos, dtype=float))
        return self._conn.recv_bytes()

    def close(self) -> None:
        try:
            self._conn.send(None)
        except (OSError, ValueError):
            pass
        self._proc.join(5.0)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(2.0)
        self._conn.close()
