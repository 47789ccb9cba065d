#!/usr/bin/env bash
# `ros2 topic pub /snapbot/command std_msgs/String` without ros2cli:
#   scripts/send_command.sh turn_left | go_straight | turn_right
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/send_command.py" "$@"
