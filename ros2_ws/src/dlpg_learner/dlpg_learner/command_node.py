#!/usr/bin/env python3
"""Send a context command to the learner in deploy mode (`ros2 topic pub` for
machines without ros2cli): scripts/send_command.sh turn_left"""
import argparse
import math
import sys
import time

import rclpy
from rclpy.node import Node
from std_msgs.msg import String

from snapbot_episode.rewards import load_contexts


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('context', choices=load_contexts())
    ap.add_argument('--wait', type=float, default=30.0, help='s to wait for a subscriber')
    ap.add_argument('--result', type=float, default=60.0, metavar='S',
                    help='wait up to S s for the episode it plays (/dlpg/episode) and print it '
                         '(default 60; 0: send and go)')
    args = ap.parse_args()
    rclpy.init()
    node = Node('send_command')
    pub = node.create_publisher(String, '/snapbot/command', 10)
    episodes = []
    if args.result > 0:
        from snapbot_interfaces.msg import EpisodeResult
        node.create_subscription(EpisodeResult, '/dlpg/episode', episodes.append, 10)
    deadline = time.monotonic() + args.wait
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    # The result is published once: be matched with its publisher before asking.
    while args.result > 0 and node.count_publishers('/dlpg/episode') == 0 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    settle = time.monotonic() + (1.0 if args.result > 0 else 0.0)
    while time.monotonic() < settle:
        rclpy.spin_once(node, timeout_sec=0.1)
    if pub.get_subscription_count() == 0:
        print('send_command: nobody listens on /snapbot/command (is learner_node in deploy mode?)',
              file=sys.stderr)
        sys.exit(1)
    pub.publish(String(data=args.context))
    time.sleep(0.5)  # let the reliable sample reach the subscriber before the node goes
    deadline = time.monotonic() + args.result
    while args.result > 0 and not episodes and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    if args.result > 0:
        if not episodes:
            print(f'send_command: no episode on /dlpg/episode within {args.result} s', file=sys.stderr)
            sys.exit(1)
        e = episodes[0]
        if e.outcome == 'invalid':
            print(f'{e.context}: invalid: {e.message}', file=sys.stderr)
            sys.exit(1)
        print(f'{e.context}: {e.outcome}, d_fwd {1000 * e.d_fwd:.0f} mm, turned {math.degrees(e.heading_change):+.0f} deg, '
              f'largest tilt {math.degrees(e.max_tilt):.0f} deg{" (walked out of view)" if e.truncated else ""}')
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
