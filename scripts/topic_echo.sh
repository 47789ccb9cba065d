#!/usr/bin/env bash
# `ros2 topic echo` without ros2cli: scripts/topic_echo.sh /dlpg/reward [--count N]
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/topic_echo.py" "$@"
