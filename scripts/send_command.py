#!/usr/bin/env python3
"""Send a context command to the learner in deploy mode (`ros2 topic pub` for
machines without ros2cli): scripts/send_command.sh turn_left"""
import argparse
import sys
import time

import rclpy
from rclpy.node import Node
from std_msgs.msg import String

CONTEXTS = ('turn_left', 'go_straight', 'turn_right')


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('context', choices=CONTEXTS)
    ap.add_argument('--wait', type=float, default=30.0, help='s to wait for a subscriber')
    args = ap.parse_args()
    rclpy.init()
    node = Node('send_command')
    pub = node.create_publisher(String, '/snapbot/command', 10)
    deadline = time.monotonic() + args.wait
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    if pub.get_subscription_count() == 0:
        print('send_command: nobody listens on /snapbot/command (is learner_node in deploy mode?)',
              file=sys.stderr)
        sys.exit(1)
    pub.publish(String(data=args.context))
    time.sleep(0.5)  # let the reliable sample reach the subscriber before the node goes
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
