"""The one main() of every node: the Jazzy start-up and shutdown idiom.

Ctrl-C and SIGTERM end the spin cleanly (also when they race the spin
loop's next wait set); a node's optional shutdown() runs
before it is destroyed (torque off, render thread joined); a configuration
the node refuses in its constructor exits with code 2 and the reason, before
anything has moved.
"""
from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import (
    ExternalShutdownException,
    MultiThreadedExecutor,
    SingleThreadedExecutor,
)
from rclpy.node import Node


def run_node(make_node: Callable[[], Node], threads: int = 1,
             config_errors: tuple[type[Exception], ...] = (ValueError,)) -> None:
    rclpy.init(args=sys.argv)
    node, code = None, 0
    try:
        node = make_node()
        executor = MultiThreadedExecutor(num_threads=threads) if threads > 1 else SingleThreadedExecutor()
        rclpy.spin(node, executor=executor)
    except config_errors as e:
        if node is not None:  # raised while running, not a refused configuration
            raise
        print(f'{getattr(make_node, "__name__", "node")}: configuration refused: {e}', file=sys.stderr)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError:
        # A signal or rclpy.try_shutdown() in another thread shut the context
        # down between the spin loop's check and its next wait set: a shutdown.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            shutdown = getattr(node, 'shutdown', None)
            if callable(shutdown):
                shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
    if code:
        sys.exit(code)
