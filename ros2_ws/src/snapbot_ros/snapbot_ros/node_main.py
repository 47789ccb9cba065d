"""The one main() of every node: the Jazzy start-up and shutdown idiom.

Ctrl-C and SIGTERM end the spin cleanly: the Python-level handlers only
note the signal (rclpy's own handler, which chains to them, shuts the
context down and wakes the executor), so no KeyboardInterrupt lands inside
a pybind11 call - there it surfaced as "Unable to convert call argument" -
and any error raised once a signal has come is the shutdown racing the
spin loop, not a fault. A node's optional shutdown() runs
before it is destroyed (torque off, render thread joined); a configuration
the node refuses in its constructor exits with code 2 and the reason, before
anything has moved; a node that stops itself for a fault sets ``exit_code``
(non-zero) first. ``in_thread`` is how a callback of such a node does
long work without holding its one executor thread.
"""
from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Callable

import rclpy
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.task import Future


async def in_thread(node: Node, work: Callable[[], object], name: str):
    """Run work() in a thread of its own and await its result (or exception):
    from a coroutine callback, so that the node's executor goes on serving
    everything else meanwhile (rclpy runs coroutine callbacks)."""
    done = Future(executor=node.executor)

    def run():
        try:
            done.set_result(work())
        except BaseException as e:  # noqa: BLE001 - raised again in the awaiting callback
            done.set_exception(e)
        executor = node.executor
        if executor is not None:
            executor.wake()   # resume the callback now, not at the next event

    threading.Thread(target=run, name=name, daemon=True).start()
    return await done


def run_node(make_node: Callable[[], Node], threads: int = 1,
             config_errors: tuple[type[Exception], ...] = (ValueError,)) -> None:
    signals: list[int] = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda s, _frame: signals.append(s))
    rclpy.init(args=sys.argv)
    node, code = None, 0
    try:
        node = make_node()
        executor = MultiThreadedExecutor(num_threads=threads) if threads > 1 else SingleThreadedExecutor()
        if not signals:  # one that came before rclpy's handler was in place
            rclpy.spin(node, executor=executor)
    except Exception as e:
        if node is None and isinstance(e, config_errors):
            print(f'{getattr(make_node, "__name__", "node")}: configuration refused: {e}', file=sys.stderr)
            code = 2
        elif not signals and rclpy.ok():
            # Otherwise ExternalShutdownException, RCLError ("context is not
            # valid") or whatever else the shutdown interrupted; so too
            # rclpy.try_shutdown() called by another thread.
            raise
    finally:
        if node is not None:
            code = code or int(getattr(node, 'exit_code', 0))
            shutdown = getattr(node, 'shutdown', None)
            if callable(shutdown):
                shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
    if code:
        sys.exit(code)
