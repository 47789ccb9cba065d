#!/usr/bin/env bash
# Start one node of the workspace, like `ros2 run PKG EXE [ARGS]` on a ROS
# install (where ros2cli is missing, as with the PyPI wheels).
#   scripts/run_node.sh snapbot_sim sim_node --ros-args -p rate:=20.0
# Discovery stays on this host; --network (first) opens it to the subnet, for a
# node on another machine (docs/graph.md, network).
set -euo pipefail
if [[ ${1:-} == --network ]]; then export SNAPBOT_NETWORK=1; shift; fi
if (($# < 2)); then echo "usage: $0 [--network] PACKAGE EXECUTABLE [ARGS...]" >&2; exit 2; fi
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/env.sh"
pkg=$1 exe=$2; shift 2
bin="$ROOT/ros2_ws/install/$pkg/lib/$pkg/$exe"
if [[ ! -x "$bin" ]]; then
  echo "run_node: no executable $exe in package $pkg (built? scripts/setup.sh)" >&2
  ls "$ROOT/ros2_ws/install/$pkg/lib/$pkg" 2>/dev/null | sed 's/^/  available: /' >&2 || true
  exit 2
fi
exec "$bin" "$@"
