#!/usr/bin/env bash
# `ros2 topic pub /snapbot/command std_msgs/String` without ros2cli:
#   scripts/send_command.sh turn_left | go_straight | turn_right
exec "$(dirname "${BASH_SOURCE[0]}")/run_node.sh" dlpg_learner send_command "$@"
