#!/usr/bin/env bash
# `ros2 topic echo` without ros2cli: scripts/topic_echo.sh /dlpg/reward [--count N]
exec "$(dirname "${BASH_SOURCE[0]}")/run_node.sh" snapbot_ros topic_echo "$@"
