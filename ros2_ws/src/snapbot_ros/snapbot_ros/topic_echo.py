#!/usr/bin/env python3
"""`ros2 topic echo TOPIC` for machines without ros2cli (the PyPI wheels).

    scripts/topic_echo.sh /dlpg/reward
    scripts/topic_echo.sh /dlpg/episode --count 1

The type is looked up in the ROS graph; messages print as YAML-like text.
"""
import argparse
import importlib
import os
import signal
import sys
import time

import rclpy
from rclpy.node import Node


def to_plain(msg):
    """A message as nested dicts and lists (arrays of numbers stay short)."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return {name: to_plain(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or type(msg).__name__ == 'ndarray' or type(msg).__name__ == 'array':
        return [to_plain(v) for v in msg]
    return msg


def dump(value, indent=0) -> str:
    pad = '  ' * indent
    if isinstance(value, dict):
        lines = []
        for k, v in value.items():
            if isinstance(v, dict) and v:
                lines.append(f'{pad}{k}:\n{dump(v, indent + 1)}')
            else:
                lines.append(f'{pad}{k}: {dump(v) if isinstance(v, (dict, list)) else repr(v) if isinstance(v, str) else v}')
        return '\n'.join(lines)
    if isinstance(value, list):
        return '[' + ', '.join(dump(v) if isinstance(v, (dict, list)) else str(v) for v in value) + ']'
    return str(value)


def message_class(type_name: str):
    pkg, kind, name = type_name.split('/')
    return getattr(importlib.import_module(f'{pkg}.{kind}'), name)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('topic')
    ap.add_argument('--count', type=int, default=0, help='stop after this many messages (0: never)')
    ap.add_argument('--wait', type=float, default=30.0, help='s to wait for the topic to appear')
    args = ap.parse_args()
    # Ctrl-C is only noted, before rclpy chains its handler to ours (run_node's
    # reason: a KeyboardInterrupt inside rclpy's pybind11 take is a RuntimeError).
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(True))
    rclpy.init()
    node = None
    try:
        node = Node('topic_echo')
        echo(node, args, stop)
    except Exception:
        if not stop and rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


def echo(node: Node, args, stop: list) -> None:
    deadline = time.monotonic() + args.wait
    types = []
    while not types and not stop and time.monotonic() < deadline:
        types = dict(node.get_topic_names_and_types()).get(args.topic, [])
        rclpy.spin_once(node, timeout_sec=0.1)
    if stop:
        return
    if not types:
        print(f'topic_echo: no publisher of {args.topic} appeared in {args.wait} s on ROS_DOMAIN_ID='
              f"{os.environ.get('ROS_DOMAIN_ID', '0')} (discovery {os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'SUBNET')}): "
              'is the graph up, and on this domain? (export ROS_DOMAIN_ID=N as the graph has it)', file=sys.stderr)
        sys.exit(1)
    seen = 0

    def on_msg(msg):
        nonlocal seen
        print(dump(to_plain(msg)) + '\n---', flush=True)
        seen += 1

    node.create_subscription(message_class(types[0]), args.topic, on_msg, 10)
    while rclpy.ok() and not stop and (args.count == 0 or seen < args.count):
        rclpy.spin_once(node, timeout_sec=0.1)

if __name__ == '__main__':
    main()
